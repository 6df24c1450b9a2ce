"""doc/architecture.md names every module of the package, one line each, and no other."""

from pathlib import Path
import re

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / 'baxter_constrained_ctrl'
DOC = ROOT / 'doc' / 'architecture.md'
LINE = re.compile(r'^- `([\w/]+\.py)` — \S', re.M)
HEADING = re.compile(r'^### `(\w+)/` — \S', re.M)


def modules() -> set[str]:
    """Return every module of the package as a path under it, subpackages' __init__ aside."""
    found = set()
    for path in PACKAGE.rglob('*.py'):
        rel = path.relative_to(PACKAGE).as_posix()
        if '__pycache__' in rel or (path.name == '__init__.py' and path.parent != PACKAGE):
            continue
        found.add(rel)
    return found


def test_every_module_has_a_line_and_every_line_a_module():
    text = DOC.read_text()
    named = LINE.findall(text)
    assert len(named) == len(set(named)), 'a module is named twice in doc/architecture.md'
    missing = sorted(modules() - set(named))
    stale = sorted(set(named) - modules())
    assert not missing, ('modules without a line in doc/architecture.md (add "- `path` — '
                         'what it is" under its subpackage): ' + ', '.join(missing))
    assert not stale, 'doc/architecture.md names modules that do not exist: ' + ', '.join(stale)


def test_every_subpackage_has_a_heading_and_its_modules_sit_under_it():
    text = DOC.read_text()
    subpackages = {p.parent.name for p in PACKAGE.glob('*/__init__.py')}
    assert set(HEADING.findall(text)) == subpackages | {'baxter_constrained_ctrl'}
    for section in re.split(r'^### ', text, flags=re.M)[1:]:
        heading = section.split('`')[1]
        for module in LINE.findall(section):
            where = '' if heading == 'baxter_constrained_ctrl/' else heading
            assert Path(module).parent.as_posix() == (where.rstrip('/') or '.'), (
                f'{module} listed under {heading}')
