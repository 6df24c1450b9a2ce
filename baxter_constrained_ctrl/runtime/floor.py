"""
The machine's floor: a bare loop sleeping to absolute deadlines, and a fixed computation.

Run as a script (by its path, so that it imports nothing but the standard library and
`realtime` beside it) it sleeps to absolute deadlines at ``--rate`` for ``--duration`` s,
in the scheduling class it is given, and prints as JSON how late it woke
(`deadline_floor`). ``bench --node`` runs it after the nodes, alone, so a lateness figure of the
controller can be read against what this machine does for a loop that does nothing.
With ``--work-ms`` it also does, each period, a fixed computation of about that many
milliseconds (`FixedWork`, calibrated at its start) and prints how long each one took:
on a virtual machine the same computation is stretched at times (the host runs other
guests' work on the same core; the guest sees its thread running, with no context
switch), and a step time of the controller means nothing without that figure either.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
import sys
import time
from typing import Callable

if __package__:
    from .realtime import apply_realtime, reduce_timer_slack
else:                                  # run by its path: its sibling, nothing of the package
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from realtime import apply_realtime, reduce_timer_slack


class FixedWork:
    """
    The same computation every call: ``repeats`` passes of a sum over 256 floats.

    Plain Python on a list (interpreter, floats, a 2 KiB working set), so a call costs
    what it cost at calibration unless the machine itself slows it down. `calibrated`
    picks ``repeats`` for a target duration from the median of 200 passes, timed after
    200 untimed ones (the first passes of a fresh process run slower).
    """

    CALIBRATION_PASSES = 200

    def __init__(self, repeats: int) -> None:
        self.repeats = max(int(repeats), 1)
        self._data = [float(i % 97) for i in range(256)]

    def _pass(self) -> float:
        total = 0.0
        for x in self._data:
            total += x * 1.0001
        return total

    def __call__(self) -> None:
        """Do the computation once."""
        for _ in range(self.repeats):
            self._pass()

    @classmethod
    def calibrated(cls, work_s: float,
                   clock: Callable[[], float] = time.perf_counter) -> 'FixedWork':
        """Return the work that takes about ``work_s`` [s] here, now (median of passes)."""
        one = cls(1)
        cls(cls.CALIBRATION_PASSES)()
        took = []
        for _ in range(cls.CALIBRATION_PASSES):
            started = clock()
            one()
            took.append(clock() - started)
        took.sort()
        return cls(round(work_s / max(took[len(took) // 2], 1e-9)))


def deadline_floor(rate_hz: float, duration_s: float,
                   clock: Callable[[], float] = time.monotonic,
                   sleep: Callable[[float], None] = time.sleep,
                   work: Callable[[], None] | None = None) -> dict:
    """
    Sleep to absolute deadlines at ``rate_hz`` for ``duration_s``; return how late it woke.

    The schedule is the controller's (`nodes.periodic.spin_periodic`): a wake-up more
    than one period late skips to the next period on the grid. Returns the lateness of
    every period [ms] and the number skipped (together: ``duration_s * rate_hz`` slots);
    with ``work`` (e.g. `FixedWork`), called once after each wake-up, also how long each
    call took, ``work_ms`` [ms] (``clock`` around it).
    """
    period = 1.0 / rate_hz
    slots = max(round(duration_s * rate_hz), 1)
    reduce_timer_slack()
    start = clock() + period
    lateness_ms: list[float] = []
    work_ms: list[float] = []
    skipped = 0
    k = 0                             # the slot of the grid this wake-up is for
    while k < slots:
        scheduled = start + k * period
        remaining = scheduled - clock()
        if remaining > 0.0:
            sleep(remaining)
        woke = clock()
        missed = min(max(math.floor((woke - scheduled) / period), 0), slots - 1 - k)
        skipped += missed
        k += missed
        lateness_ms.append((woke - start - k * period) * 1e3)
        if work is not None:
            work()
            work_ms.append((clock() - woke) * 1e3)
        k += 1
    result = {'rate_hz': rate_hz, 'duration_s': duration_s, 'lateness_ms': lateness_ms,
              'skipped': skipped}
    if work is not None:
        result['work_ms'] = work_ms
    return result


def main(argv: list[str] | None = None) -> int:
    """Run `deadline_floor` in the scheduling class asked for; print its result as JSON."""
    parser = argparse.ArgumentParser(description='the machine floor: a bare deadline sleeper')
    parser.add_argument('--rate', type=float, required=True, help='[Hz]')
    parser.add_argument('--duration', type=float, required=True, help='[s]')
    parser.add_argument('--thread-priority', type=int, default=0, help='SCHED_FIFO, 0: off')
    parser.add_argument('--lock-memory', action='store_true', help='mlockall')
    parser.add_argument('--cpu-affinity', default='', help="e.g. '1' or '0,2-3'")
    parser.add_argument('--poll-idle', action='store_true', help='/dev/cpu_dma_latency 0')
    parser.add_argument('--work-ms', type=float, default=0.0,
                        help='a fixed computation of about this many ms each period, timed')
    args = parser.parse_args(argv)
    refused = apply_realtime(args.thread_priority, args.lock_memory, args.cpu_affinity,
                             poll_idle=args.poll_idle)
    work = FixedWork.calibrated(args.work_ms * 1e-3) if args.work_ms > 0.0 else None
    result = deadline_floor(args.rate, args.duration, work=work)
    result['refused'] = refused
    if work is not None:
        result['work_target_ms'] = args.work_ms
    json.dump(result, sys.stdout)
    return 0


__all__ = ['deadline_floor', 'FixedWork', 'main']


if __name__ == '__main__':
    sys.exit(main())
