r"""
Keys from a terminal in raw mode, and what ``baxter_ctrl teleop`` does with each.

`raw_terminal` puts a TTY in raw mode (output still turns ``\n`` into a new line) and
restores it on exit, whatever ends the block. `decode` turns the bytes read into key names
(arrows and page up/down by their ANSI escape sequences, normal and application cursor
mode). `TeleopState` is the velocity they set: an arrow or page key sets the velocity
along its axis at the current speed (and zero along the others); it holds until space or
another key, since a terminal reports key presses but never key releases.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, field
import termios
import tty
from typing import Iterator

import numpy as np

SEQUENCES = {b'\x1b[A': 'up', b'\x1bOA': 'up', b'\x1b[B': 'down', b'\x1bOB': 'down',
             b'\x1b[C': 'right', b'\x1bOC': 'right', b'\x1b[D': 'left', b'\x1bOD': 'left',
             b'\x1b[5~': 'page_up', b'\x1b[6~': 'page_down'}
"""The escape sequences of the keys teleop reads."""
CHARACTERS = {b' ': 'space', b'+': 'faster', b'=': 'faster', b'-': 'slower', b'q': 'quit',
              b'Q': 'quit', b'\x03': 'quit', b'\x04': 'quit'}
"""The single-byte keys (Ctrl-C and Ctrl-D quit: raw mode reads them as bytes)."""
AXES = {'up': (0, 1.0), 'down': (0, -1.0), 'left': (1, 1.0), 'right': (1, -1.0),
        'page_up': (2, 1.0), 'page_down': (2, -1.0)}
"""Key -> (axis of the base frame, sign): up/down +-x, left/right +-y, page up/down +-z."""
MAPPING = ('keys: Up/Down +x/-x (forward/back), Left/Right +y/-y, PageUp/PageDown +z/-z, '
           '+/- speed, space stop, q quit; a key holds until space or another key')
"""What teleop prints of the keys."""


def decode(data: bytes) -> tuple[list[str], bytes]:
    """Return the key names in ``data`` and its unfinished tail (an escape sequence cut)."""
    keys: list[str] = []
    i = 0
    while i < len(data):
        if data[i:i + 1] == b'\x1b':
            match = next((s for s in SEQUENCES if data.startswith(s, i)), None)
            if match is not None:
                keys.append(SEQUENCES[match])
                i += len(match)
                continue
            if any(s.startswith(data[i:]) for s in SEQUENCES):
                return keys, data[i:]        # the rest of the sequence is still coming
            i = _after_escape(data, i)      # the sequence of another key: skipped
            continue
        name = CHARACTERS.get(data[i:i + 1])
        if name is not None:
            keys.append(name)
        i += 1
    return keys, b''


def _after_escape(data: bytes, i: int) -> int:
    """Return where the escape sequence at ``data[i]`` ends (ESC [ or O, then a final byte)."""
    if data[i + 1:i + 2] not in (b'[', b'O'):
        return i + 1
    j = i + 2
    while j < len(data) and not 0x40 <= data[j] <= 0x7e:
        j += 1
    return j + 1


@dataclass
class TeleopState:
    """The velocity the keys set [m/s], base frame, and the speed of a key [m/s]."""

    speed_m_s: float
    step_m_s: float
    max_speed_m_s: float
    velocity_m_s: np.ndarray = field(default_factory=lambda: np.zeros(3))
    done: bool = False                 # quit was pressed

    def press(self, key: str) -> None:
        """Apply one key (`decode`'s names)."""
        if key in AXES:
            axis, sign = AXES[key]
            self.velocity_m_s = np.zeros(3)
            self.velocity_m_s[axis] = sign * self.speed_m_s
        elif key == 'space':
            self.velocity_m_s = np.zeros(3)
        elif key in ('faster', 'slower'):
            step = self.step_m_s if key == 'faster' else -self.step_m_s
            speed = min(max(self.speed_m_s + step, self.step_m_s), self.max_speed_m_s)
            self.velocity_m_s = self.velocity_m_s * (speed / self.speed_m_s)
            self.speed_m_s = speed
        elif key == 'quit':
            self.velocity_m_s = np.zeros(3)
            self.done = True

    def status(self) -> str:
        """Return the status line: the velocity sent and the speed of a key [m/s]."""
        v = self.velocity_m_s
        return (f'velocity x {v[0]:+.3f} y {v[1]:+.3f} z {v[2]:+.3f} m/s   '
                f'speed {self.speed_m_s:.3f} m/s')


@contextmanager
def raw_terminal(fd: int) -> Iterator[None]:
    r"""Put the terminal ``fd`` in raw mode (``\n`` still a new line); restore it on exit."""
    saved = termios.tcgetattr(fd)
    try:
        tty.setraw(fd)
        mode = termios.tcgetattr(fd)
        mode[1] |= termios.OPOST | termios.ONLCR        # oflag: prints stay readable
        termios.tcsetattr(fd, termios.TCSANOW, mode)
        yield
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)


__all__ = ['AXES', 'decode', 'MAPPING', 'raw_terminal', 'TeleopState']
