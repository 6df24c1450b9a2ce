"""
A transport with latency and jitter: messages arrive late, never out of order.

The stand-ins deliver their joint states, and take the controller's commands, through
one of these: a message sent at ``t`` arrives at ``max(t + latency_s + u jitter_s,
previous arrival)``, ``u`` uniform in [0, 1) from the given generator (drawn only when
``jitter_s > 0``, so a run without jitter draws nothing), as one ordered link does.
"""

from __future__ import annotations

from collections import deque
import math
from typing import Any

import numpy as np

from ..errors import InvalidParameter, shown


class Delivery:
    """Messages in flight, in the order sent; each with its arrival time [s]."""

    latency_s: float
    jitter_s: float

    def __init__(self, latency_s: float, jitter_s: float, rng: np.random.Generator) -> None:
        for name, value in (('latency_s', latency_s), ('jitter_s', jitter_s)):
            if not (math.isfinite(value) and value >= 0.0):
                raise InvalidParameter(f'delivery {name} must be a number >= 0 [s], '
                                       f'got {shown(value)}')
        self.latency_s, self.jitter_s, self._rng = float(latency_s), float(jitter_s), rng
        self._in_flight: deque[tuple[float, Any]] = deque()
        self._last_arrival_s = -math.inf

    def send(self, message: Any, now_s: float) -> float:
        """Send ``message`` at ``now_s`` [s]; return when it arrives [s] (after the last)."""
        delay = self.latency_s
        if self.jitter_s > 0.0:
            delay += self.jitter_s * self._rng.random()
        arrival = max(self._last_arrival_s, now_s + delay)
        self._last_arrival_s = arrival
        self._in_flight.append((arrival, message))
        return arrival

    @property
    def next_arrival_s(self) -> float:
        """Return when the next message arrives [s] (inf if none is in flight)."""
        return self._in_flight[0][0] if self._in_flight else math.inf

    def pop(self) -> tuple[float, Any]:
        """Return the next message as ``(arrival_s, message)`` and take it off the link."""
        return self._in_flight.popleft()

    def arrived(self, now_s: float) -> list[tuple[float, Any]]:
        """Return, in order, every ``(arrival_s, message)`` arrived by ``now_s`` [s]."""
        out = []
        while self._in_flight and self._in_flight[0][0] <= now_s:
            out.append(self._in_flight.popleft())
        return out

    def clear(self) -> None:
        """Drop every message in flight (a robot disabled meanwhile never executes them)."""
        self._in_flight.clear()

    def __len__(self) -> int:
        return len(self._in_flight)
