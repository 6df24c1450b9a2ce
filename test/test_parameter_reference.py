"""params/reference.py: doc/parameters.md is the schema of both nodes, and current."""

from pathlib import Path

from baxter_constrained_ctrl.params import CONTROLLER_PARAMETERS, MOCK_PARAMETERS
from baxter_constrained_ctrl.params.reference import allowed, COMMAND, reference, ros_type
from baxter_constrained_ctrl.params.schema import ParameterSpec

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / 'doc' / 'parameters.md'


def test_doc_parameters_md_is_current():
    assert DOC.is_file(), f'doc/parameters.md is missing; write it with: {COMMAND}'
    assert DOC.read_text() == reference(), (
        f'doc/parameters.md is out of date with the parameter schema; regenerate it with: '
        f'{COMMAND}')


def test_every_parameter_of_both_nodes_has_a_row():
    text = reference()
    controller, mock = text.split('\n## mock_baxter\n')
    for specs, section in ((CONTROLLER_PARAMETERS, controller), (MOCK_PARAMETERS, mock)):
        for spec in specs:
            assert f'| `{spec.name}` | {ros_type(spec.default)} |' in section, spec.name


def test_types_ranges_and_choices_are_written_as_declared():
    assert [ros_type(v) for v in (True, 3, 0.5, 'a', ['a'], [0.0, 1.0])] == [
        'bool', 'integer', 'double', 'string', 'string_array', 'double_array']
    assert allowed(ParameterSpec('x', 1.0, 'd', lo=0.0, hi=2.0, positive=True)) == '(0.0, 2.0]'
    assert allowed(ParameterSpec('x', 1, 'd', lo=1, hi=6)) == '[1, 6]'
    assert allowed(ParameterSpec('x', 'a', 'd', choices=('a', 'b'))) == '`a` \\| `b`'
    assert allowed(ParameterSpec('x', [0.0] * 3, 'd', lo=-1.0, hi=1.0, length=3)) == (
        '[-1.0, 1.0] each, 3 entries')
    row = next(line for line in reference().splitlines() if line.startswith('| `alpha` |'))
    assert row.split(' | ')[1:5] == ['double', '`0.5`', '[0.0, 1.0]', 'yes']
