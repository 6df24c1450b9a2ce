"""
Real-time scheduling of a control thread, as ros2_control and MoveIt Servo set it up.

`apply_realtime` gives the calling thread ``SCHED_FIFO`` at ``thread_priority`` (0: off,
the normal scheduler), locks the process's memory (``mlockall(MCL_CURRENT |
MCL_FUTURE)``: no page is ever paged out or faulted in again) and binds the thread to
``cpu_affinity`` (``'0,2-3'``; empty: any CPU). It never raises: what the operating
system refused comes back as text, for the node to log once and run on without it.

Run as a script (by its path, so that it imports nothing but the standard library) it is
the machine's *floor*: a bare loop sleeping to absolute deadlines at ``--rate`` for
``--duration`` s, in the scheduling class it is given, printing as JSON how late it woke
(`deadline_floor`). ``bench --node`` runs it beside the nodes, so a lateness figure of the
controller can be read against what this machine does for a loop that does nothing.
With ``--work-ms`` it also does, each period, a fixed computation of about that many
milliseconds (`FixedWork`, calibrated at its start) and prints how long each one took:
on a virtual machine the same computation is stretched at times (the host runs other
guests' work on the same core; the guest sees its thread running, with no context
switch), and a step time of the controller means nothing without that figure either.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import math
import os
import sys
import time
from typing import Callable

PR_SET_TIMERSLACK = 29
TIMER_SLACK_NS = 1000
"""Linux adds up to 50 us of slack to every sleep by default; 1 us here."""
MCL_CURRENT, MCL_FUTURE = 1, 2
GRANT_HINT = ('Grant it with limits.conf (@realtime - rtprio 99, @realtime - memlock '
              'unlimited) or docker run --cap-add=sys_nice --ulimit rtprio=99 '
              '--ulimit memlock=-1 (README, "Real-time scheduling")')


def reduce_timer_slack() -> bool:
    """Ask Linux for a 1 us timer slack for this thread; return whether it took effect."""
    if not sys.platform.startswith('linux'):
        return False
    try:
        return ctypes.CDLL(None).prctl(PR_SET_TIMERSLACK, TIMER_SLACK_NS, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def set_thread_priority(priority: int) -> str:
    """Put the calling thread under SCHED_FIFO at ``priority`` (1-99); return why not, or ''."""
    if priority <= 0:
        return ''
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(priority)))
    except (OSError, AttributeError) as exc:
        return f'SCHED_FIFO priority {priority} refused ({_reason(exc)})'
    return ''


def lock_memory() -> str:
    """Lock every present and future page of the process in RAM; return why not, or ''."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.mlockall(MCL_CURRENT | MCL_FUTURE) != 0:
            return f'mlockall refused ({os.strerror(ctypes.get_errno())})'
    except (OSError, AttributeError) as exc:
        return f'mlockall unavailable ({_reason(exc)})'
    return ''


def parse_cpus(text: str) -> list[int]:
    """Return the CPUs of a list such as ``'1'`` or ``'0,2-3'`` (empty: []); raise ValueError."""
    cpus: set[int] = set()
    for part in filter(None, (p.strip() for p in text.split(','))):
        first, _, last = part.partition('-')
        lo, hi = int(first), int(last or first)
        if lo < 0 or hi < lo:
            raise ValueError(f'bad CPU range {part!r}')
        cpus.update(range(lo, hi + 1))
    return sorted(cpus)


def set_cpu_affinity(cpus: str) -> str:
    """Bind the calling thread to the CPUs listed (``'0,2-3'``; '': any); return why not, or ''."""
    try:
        chosen = parse_cpus(cpus)
        if chosen:
            os.sched_setaffinity(0, chosen)
    except (OSError, ValueError, AttributeError) as exc:
        return f'CPU affinity {cpus!r} refused ({_reason(exc)})'
    return ''


def apply_realtime(thread_priority: int, lock: bool, cpu_affinity: str = '') -> list[str]:
    """
    Apply the three options to the calling thread; return what was refused (empty: all).

    Memory is locked first, so that the pages the real-time thread touches are resident
    before it may preempt anything.
    """
    refused = [lock_memory() if lock else '', set_cpu_affinity(cpu_affinity),
               set_thread_priority(thread_priority)]
    return [why for why in refused if why]


def refusal_warning(refused: list[str]) -> str:
    """Return the one warning a node logs when real-time options were refused."""
    return ('real-time scheduling not fully available, running on without it: '
            + '; '.join(refused) + f'. {GRANT_HINT}; thread_priority: 0 and '
            'lock_memory: false switch it off')


def _reason(exc: BaseException) -> str:
    return getattr(exc, 'strerror', None) or str(exc) or type(exc).__name__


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
    parser.add_argument('--work-ms', type=float, default=0.0,
                        help='a fixed computation of about this many ms each period, timed')
    args = parser.parse_args(argv)
    refused = apply_realtime(args.thread_priority, args.lock_memory, args.cpu_affinity)
    work = FixedWork.calibrated(args.work_ms * 1e-3) if args.work_ms > 0.0 else None
    result = deadline_floor(args.rate, args.duration, work=work)
    result['refused'] = refused
    if work is not None:
        result['work_target_ms'] = args.work_ms
    json.dump(result, sys.stdout)
    return 0


if __name__ == '__main__':
    sys.exit(main())
