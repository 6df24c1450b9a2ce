"""Where the constraint sits in the base frame: `ConstraintAnchor.placed`, `plane_rows`."""

from baxter_constrained_ctrl.errors import InvalidConstraint, InvalidParameter
from baxter_constrained_ctrl.model.chain_constraint import ConstraintAnchor, plane_rows
from baxter_constrained_ctrl.params import load_config
import numpy as np
import pytest

LINE = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]


@pytest.mark.parametrize('H, H_B', [
    ([[0.0, 1.0, 0.0]], [[0.0, 0.0, 1.0]]),
    ([[0.0, 1.0, 0.0]], [[0.6, -0.8, 0.0]]),
    ([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], [[0.0, 1.0, 0.0], [0.6, 0.0, 0.8]]),
    (np.eye(3), np.eye(3)[[1, 0, 2]]),              # a point, of the other handedness
])
def test_placed_rotation_maps_the_rows_in_c_onto_the_rows_in_b(H, H_B):
    anchor = ConstraintAnchor.placed(H, [0.1, 0.2, 0.3], H_B)
    R = anchor.R_C0
    assert R @ R.T == pytest.approx(np.eye(3), abs=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert np.asarray(H) @ R.T == pytest.approx(anchor.H_B, abs=1e-12)
    # the same rows up to the sign of a point's last row
    assert np.abs(anchor.H_B) == pytest.approx(np.abs(np.asarray(H_B, dtype=float)))
    assert anchor.distance_m(np.array([0.1, 0.2, 0.3]) + 0.01 * anchor.H_B[0]) == \
        pytest.approx(0.01)


def test_plane_rows_are_scaled_to_unit_length():
    assert plane_rows([0.0, 0.0, 2.0], 1, 'rows') == pytest.approx(np.array([[0.0, 0.0, 1.0]]))
    assert plane_rows([3.0, 4.0, 0.0, 0.0, 0.0, -0.5], 2, 'rows') == pytest.approx(
        np.array([[0.6, 0.8, 0.0], [0.0, 0.0, -1.0]]))


@pytest.mark.parametrize('values, message', [
    ([0.0, 1.0], 'rows must be 3m = 3 numbers (1 row of 3, as constraint_normals), got 2'),
    ([0.0, 0.0, 0.0], 'rows: row 0 has zero length'),
    ([0.0, 1.0, np.inf], 'rows has a non-finite entry'),
])
def test_plane_rows_refuse_what_is_not_a_plane(values, message):
    with pytest.raises(InvalidConstraint) as raised:
        plane_rows(values, 1, 'rows')
    assert str(raised.value) == message


@pytest.mark.parametrize('values, message', [
    ({'constraint_plane_point': [0.5, 0.0, 0.0]},
     'constraint_plane_point is given but constraint_plane_normals is empty: give both'),
    ({'constraint_plane_normals': [0.0, 0.0, 1.0]},
     'constraint_plane_normals is given but constraint_plane_point is empty: give both'),
    ({'constraint_plane_point': [0.5, 0.0], 'constraint_plane_normals': [0.0, 0.0, 1.0]},
     'constraint_plane_point must have 3 entries (x, y, z [m]), got 2'),
    ({'constraint_plane_point': [0.5, 0.0, float('nan')],
      'constraint_plane_normals': [0.0, 0.0, 1.0]},
     'constraint_plane_point must be finite, got nan'),
    ({'constraint_plane_point': [0.5, 0.0, 0.0], 'constraint_plane_normals': LINE},
     'constraint_plane_normals must be 3m = 3 numbers (1 row of 3, as constraint_normals), '
     'got 6'),
    ({'constraint_plane_point': [0.5, 0.0, 0.0], 'constraint_plane_normals': [0.0, 0.0, 0.0]},
     'constraint_plane_normals: row 0 has zero length'),
    ({'constraint_normals': LINE, 'constraint_plane_point': [0.5, 0.0, 0.0],
      'constraint_plane_normals': [1.0, 1.0, 0.0, 0.0, 1.0, 0.0]},
     'constraint_plane_normals: the rows, each of unit length, must be orthogonal, but '
     '|H_B H_B^T - I| = 0.707 (at most 1e-06)'),
    ({'constraint_tolerance': 0.0}, 'constraint_tolerance must be > 0, got 0.0'),
])
def test_a_plane_of_the_wrong_shape_is_refused_with_the_reason(values, message):
    with pytest.raises(InvalidParameter) as raised:
        load_config(None, values)
    assert message in str(raised.value)


def test_a_line_is_given_by_two_rows_as_constraint_normals():
    config = load_config(None, {'constraint_normals': LINE,
                                'constraint_plane_point': [0.5, 0.0, 0.0],
                                'constraint_plane_normals': [0.0, 2.0, 0.0, 0.0, 0.0, 1.0]})
    assert config.constraint_plane_normals == [0.0, 2.0, 0.0, 0.0, 0.0, 1.0]
