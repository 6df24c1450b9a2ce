"""params/waypoints.py: waypoint files read once, by the package's file rules, bounded."""

from baxter_constrained_ctrl.errors import InvalidParameter
from baxter_constrained_ctrl.params import load_config, MAX_WAYPOINTS, read_waypoints
from baxter_constrained_ctrl.runtime.control_loop import ControlLoop, Mode
from baxter_constrained_ctrl.trajectory import Waypoints
from helpers import THETA0
import numpy as np
import pytest

P0 = np.array([0.8, -0.5, 0.4])


def path_of(file):
    table = read_waypoints(file)
    return Waypoints(P0, table.times_s, table.offsets_m)


def test_waypoints_read_from_csv_and_yaml(tmp_path):
    csv = tmp_path / 'w.csv'
    csv.write_text('t,x,y,z\n0,0,0,0\n2,0.02,0,0\n')
    yml = tmp_path / 'w.yaml'
    yml.write_text('waypoints:\n  - {t: 0, position: [0, 0, 0]}\n'
                   '  - {t: 2, position: [0.02, 0, 0]}\n')
    for path in (csv, yml):
        np.testing.assert_allclose(path_of(path).sample(1.0).position_m, P0 + [0.01, 0, 0])


def test_a_csv_with_a_byte_order_mark_keeps_its_first_row(tmp_path):
    # as spreadsheets save "CSV UTF-8": without a header, the first row is a waypoint
    csv = tmp_path / 'w.csv'
    csv.write_bytes(b'\xef\xbb\xbf0,0,0,0\n1,0.01,0,0\n2,0.02,0,0\n')
    table = read_waypoints(csv)
    np.testing.assert_array_equal(table.times_s, [0.0, 1.0, 2.0])


def test_unreadable_waypoint_files_are_refused(tmp_path):
    with pytest.raises(InvalidParameter, match='cannot read waypoints file'):
        read_waypoints(tmp_path / 'none.csv')
    bad = tmp_path / 'bad.csv'
    bad.write_text('0,0,0\n1,1\n')
    with pytest.raises(InvalidParameter, match='rows of t, x, y, z'):
        read_waypoints(bad)


@pytest.mark.parametrize('name, data, message', [
    ('w.csv', b'0,0,0,0\n1,0.01,0,0 # \xe9\n', 'waypoints file {path} is not a text file of '
     'waypoints (rows of t, x, y, z): byte 0xe9 at line 2, column 14 (byte 21) is not UTF-8'),
    ('w.yaml', b'- &r [0, 0, 0, 0]\n- *r\n', '{path}: line 2, column 3: an alias (*r) is not '
     'accepted: write the value out'),
    ('w.yaml', b'{t: 0, t: 1}\n', "{path}: line 1, column 8: the key 't' is given twice"),
    ('w.yaml', b'- {t: 0}\n', 'a waypoint must be [t, x, y, z] or {t: ..., position: [x, y, '
     "z]}; one has no 'position'"),
    ('w.csv', b'0,0,0,0\n' * (MAX_WAYPOINTS + 1), '{path} holds 100001 waypoints; a waypoints '
     'file holds at most 100000 rows'),
    ('w.csv', b'#' * (9 << 20), 'waypoints file {path} is 9.0 MiB; a waypoints file holds at '
     'most 100000 rows, in at most 8 MiB'),
], ids=['not utf-8', 'a yaml alias', 'a key twice', 'no position', 'too many rows',
        'too large'])
def test_a_waypoints_file_is_refused_with_the_reason(tmp_path, name, data, message):
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(InvalidParameter) as refused:
        read_waypoints(path)
    assert message.replace('{path}', str(path)) in str(refused.value)
    assert len(str(refused.value)) < 400


def test_the_loop_reads_its_waypoints_file_once_at_construction(tmp_path, monkeypatch):
    # a start happens in a control period: it moves the path, it never reads the file
    rows = np.column_stack([np.linspace(0.0, 20.0, 20_001), np.zeros((20_001, 3))])
    rows[1:, 1] = 0.01
    file = tmp_path / 'w.csv'
    np.savetxt(file, rows, delimiter=',')
    loop = ControlLoop(load_config(None, {'controller': 'closed_form', 'autostart': False,
                                          'trajectory': 'waypoints',
                                          'waypoints_file': str(file)}))
    file.unlink()                                  # the file is gone: a start does not mind
    from baxter_constrained_ctrl import factory
    monkeypatch.setattr(factory, 'read_waypoints', lambda *_: pytest.fail('read at start'))
    loop.on_joint_state(loop.joints, THETA0, 0, 0.0)
    assert loop.start(0.0) == ''
    assert loop.mode is Mode.TRACKING and loop.trajectory.duration_s == 20.0


def test_the_loop_refuses_a_waypoints_file_of_too_many_rows_when_it_is_built(tmp_path):
    file = tmp_path / 'w.csv'
    file.write_text('0,0,0,0\n' + ''.join(f'{i * 1e-3:.3f},0.001,0,0\n'
                                          for i in range(1, MAX_WAYPOINTS + 1)))
    with pytest.raises(InvalidParameter, match=f'{file} holds 100001 waypoints; a waypoints '
                       'file holds at most 100000 rows'):
        ControlLoop(load_config(None, {'trajectory': 'waypoints', 'waypoints_file': str(file)}))
