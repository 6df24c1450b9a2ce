"""
Real-time scheduling of a control thread, as ros2_control and MoveIt Servo set it up.

`apply_realtime` gives the calling thread ``SCHED_FIFO`` at ``thread_priority`` (0: off,
the normal scheduler), locks the process's memory (``mlockall(MCL_CURRENT |
MCL_FUTURE)``: no page is ever paged out or faulted in again) and binds the thread to
``cpu_affinity`` (``'0,2-3'``; empty: any CPU), and with ``poll_idle`` keeps idle CPUs
polling (`poll_idle_cpus`). It never raises: what the operating system refused comes
back as text, for the node to log once and run on without it.

The machine's floor, which ``bench --node`` runs after the nodes, is `floor`. Only the
standard library is imported here, so that the floor, run by its path, loads nothing else.
"""

from __future__ import annotations

import ctypes
import os
import struct
import sys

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
            raise ValueError(f'bad CPU range {part[:40]!r}')
        cpus.update(range(lo, hi + 1))
    return sorted(cpus)


def set_cpu_affinity(cpus: str) -> str:
    """Bind the calling thread to the CPUs listed (``'0,2-3'``; '': any); return why not, or ''."""
    try:
        chosen = parse_cpus(cpus)
        if chosen:
            os.sched_setaffinity(0, chosen)
    except (OSError, ValueError, AttributeError) as exc:
        return f'CPU affinity {cpus[:40]!r} refused ({_reason(exc)})'
    return ''


CPU_DMA_LATENCY = '/dev/cpu_dma_latency'
"""The kernel's PM QoS request for CPU wake-up latency (held while the file is open)."""
_held_latency: list = []


def poll_idle_cpus() -> str:
    """
    Ask for zero CPU wake-up latency for the rest of the process; return why not, or ''.

    Writes 0 to `CPU_DMA_LATENCY` and keeps it open (cyclictest does the same): an idle
    CPU then polls instead of halting, so that on a virtual machine the host does not
    give the halted core to other work between two periods (and a period does not begin
    on cold caches). For every CPU of the machine: their idle time is spent polling.
    """
    if _held_latency:
        return ''
    try:
        request = open(CPU_DMA_LATENCY, 'wb', buffering=0)
        request.write(struct.pack('i', 0))
    except OSError as exc:
        return f'{CPU_DMA_LATENCY} refused ({_reason(exc)})'
    _held_latency.append(request)
    return ''


def apply_realtime(thread_priority: int, lock: bool, cpu_affinity: str = '', *,
                   poll_idle: bool = False) -> list[str]:
    """
    Apply the options to the calling thread; return what was refused (empty: all).

    Memory is locked first, so that the pages the real-time thread touches are resident
    before it may preempt anything; ``poll_idle`` is `poll_idle_cpus`.
    """
    refused = [lock_memory() if lock else '', set_cpu_affinity(cpu_affinity),
               set_thread_priority(thread_priority), poll_idle_cpus() if poll_idle else '']
    return [why for why in refused if why]


def refusal_warning(refused: list[str]) -> str:
    """Return the one warning a node logs when real-time options were refused."""
    return ('real-time scheduling not fully available, running on without it: '
            + '; '.join(refused) + f'. {GRANT_HINT}; thread_priority: 0 and '
            'lock_memory: false switch it off')


def _reason(exc: BaseException) -> str:
    return getattr(exc, 'strerror', None) or str(exc) or type(exc).__name__


__all__ = ['apply_realtime', 'CPU_DMA_LATENCY', 'GRANT_HINT', 'lock_memory', 'parse_cpus',
           'poll_idle_cpus', 'reduce_timer_slack', 'refusal_warning', 'set_cpu_affinity',
           'set_thread_priority']
