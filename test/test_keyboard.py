"""Keys decoded from a terminal's bytes, and the velocity they set (`nodes.keyboard`)."""

from baxter_constrained_ctrl.nodes.keyboard import decode, TeleopState
import numpy as np
import pytest


@pytest.mark.parametrize('data, keys, rest', [
    (b'\x1b[A\x1b[B\x1b[C\x1b[D', ['up', 'down', 'right', 'left'], b''),
    (b'\x1bOA\x1bOD', ['up', 'left'], b''),                    # application cursor mode
    (b'\x1b[5~\x1b[6~', ['page_up', 'page_down'], b''),
    (b' +=-qQ\x03\x04',
     ['space', 'faster', 'faster', 'slower', 'quit', 'quit', 'quit', 'quit'], b''),
    (b'\x1b[1;5Ax\x1b[A', ['up'], b''),                         # Ctrl-Up and 'x' skipped
    (b'\x1b[A\x1b[', ['up'], b'\x1b['),                         # a sequence cut in two
    (b'\x1b[6', [], b'\x1b[6'),
])
def test_decode(data, keys, rest):
    assert decode(data) == (keys, rest)


def test_a_sequence_cut_in_two_is_read_whole():
    keys, rest = decode(b'\x1b[')
    assert decode(rest + b'5~') == (['page_up'], b'')


def test_a_key_sets_its_axis_alone_and_holds_until_space():
    state = TeleopState(0.02, 0.01, 0.05)
    state.press('up')
    np.testing.assert_array_equal(state.velocity_m_s, [0.02, 0.0, 0.0])
    state.press('page_down')
    np.testing.assert_array_equal(state.velocity_m_s, [0.0, 0.0, -0.02])
    state.press('faster')
    np.testing.assert_allclose(state.velocity_m_s, [0.0, 0.0, -0.03])
    state.press('space')
    np.testing.assert_array_equal(state.velocity_m_s, [0.0, 0.0, 0.0])
    assert not state.done and 'speed 0.030 m/s' in state.status()


def test_the_speed_stays_between_one_step_and_the_largest():
    state = TeleopState(0.02, 0.01, 0.05)
    for _ in range(10):
        state.press('faster')
    assert state.speed_m_s == pytest.approx(0.05)
    for _ in range(10):
        state.press('slower')
    assert state.speed_m_s == pytest.approx(0.01)


def test_quit_stops_first():
    state = TeleopState(0.02, 0.01, 0.05)
    state.press('left')
    state.press('quit')
    assert state.done and not state.velocity_m_s.any()
