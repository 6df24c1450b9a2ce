"""A study's progress on stderr: done / failed of the total, runs per second, time left."""

from __future__ import annotations

import sys
import time
from typing import TextIO

from .runner import RunResult


class Progress:
    """
    Count finished runs; show a bar on a terminal, a line per tenth of the runs elsewhere.

    ``already`` runs were finished before (a resumed study): they count as done but not
    in the rate.
    """

    total: int
    already: int
    done: int
    failed: int

    def __init__(self, total: int, already: int = 0, stream: TextIO | None = None,
                 label: str = 'study') -> None:
        self.total, self.already, self.label = total, already, label
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.done = self.failed = 0
        self.started = time.monotonic()
        self._shown = 0.0
        self._step = max(1, (total - already) // 10)

    def start(self) -> None:
        """Start the clock of the rate (when the engine is up)."""
        self.started = time.monotonic()

    def __call__(self, result: RunResult) -> None:
        """Count ``result``; redraw at most 5 times a second (or print every tenth)."""
        self.done += 1
        self.failed += result.error is not None
        finished = self.already + self.done == self.total
        now = time.monotonic()
        if self.tty:
            if finished or now - self._shown >= 0.2:
                self._shown = now
                self.stream.write('\r' + self.line(now) + ('\n' if finished else ''))
        elif finished or self.done % self._step == 0:
            self.stream.write(self.line(now) + '\n')
        self.stream.flush()

    def line(self, now: float | None = None) -> str:
        """Return the progress text: bar, counts, rate and estimated time left."""
        elapsed = max((now or time.monotonic()) - self.started, 1e-9)
        rate = self.done / elapsed
        count = self.already + self.done
        left = self.total - count
        eta = f'{left / rate:.0f} s' if rate > 0 else '?'
        width = 24
        filled = int(width * count / max(self.total, 1))
        return (f'{self.label} [{"#" * filled}{"." * (width - filled)}] {count}/{self.total} '
                f'done, {self.failed} failed, {rate:.2f} runs/s, ETA {eta}')
