"""
The live loop's supervisor: its mode, the faults that hold it, when it starts and resumes.

One rule for every halt. While tracking, any fault that zeroes the command (stale or
invalid input, a singular pose, a non-finite command) *pauses* the task: its clock stops.
When the fault has cleared, within ``resume_timeout`` of the pause and with the arm within
``path_tolerance`` of where the task stood, it resumes on the same path; otherwise the
loop halts (idle) with the reason held as a fault until an explicit start. A task that
pauses again in the period that resumed it (a pose that stays singular: the input is
fine, the command is not) goes on with the same pause, so that it too ends in a halt
after ``resume_timeout``. The robot
disabled or e-stopped, or another node commanding the arm, stops a run at once (idle, its
fault reported while it lasts) and only an explicit start resumes, whatever
``autostart`` says. ``autostart`` starts the first run
only: no task restarts from its beginning by itself.
"""

from __future__ import annotations

from typing import Sequence

from .faults import Fault, FaultName, Mode


class Supervisor:
    """Mode and held faults of one loop (times on the loop's clock [s])."""

    def __init__(self, autostart: bool, resume_timeout_s: float) -> None:
        self.autostart = autostart
        self.resume_timeout_s = resume_timeout_s
        self.mode = Mode.IDLE
        self.armed = autostart             # autostart may start the first run
        self.robot_fault: Fault | None = None
        self.commander_fault: Fault | None = None
        self.latched: Fault | None = None  # why it halted; held until an explicit start
        self.paused_s: float | None = None     # when the current pause began
        self.pause_reason: Fault | None = None     # the fault that began it, if known
        self._resumed: tuple[float, float] | None = None   # last resume: (at, pause began)
        self.paused_total_s = 0.0          # how long the run's task clock stood still
        self.sources_fault: Fault | None = None    # more than one joint-state publisher
        self._source: tuple[str, bytes] | None = None   # the one, by name and endpoint id

    def set_robot_ready(self, ready: bool, reason: str = '') -> None:
        """Say whether the robot may be commanded (its enable state); ``reason`` why not."""
        self.robot_fault = None if ready else Fault(FaultName.ROBOT_DISABLED,
                                                    reason or 'not ready')

    def set_other_commanders(self, nodes: Sequence[str]) -> None:
        """Name the nodes publishing on this loop's command topic when it is not alone."""
        self.commander_fault = Fault(
            FaultName.OTHER_COMMANDER, f'another node publishes on the command topic: '
            f'{", ".join(nodes)}; one controller per arm') if nodes else None

    def set_joint_state_publishers(self, publishers: Sequence[tuple[str, bytes]]) -> None:
        """
        Name the publishers of the joint states: ``(node, endpoint id)`` each.

        Two or more: fault ``multiple_joint_state_publishers`` naming them (a pause of a
        run, cleared when one remains). One that is not the one before while a run is on:
        the run halts until an explicit start (another robot, or another stand-in).
        """
        names = sorted(name for name, _ in publishers)
        self.sources_fault = Fault(
            FaultName.MULTIPLE_JOINT_STATE_PUBLISHERS, f'{len(publishers)} nodes publish the '
            f'joint states: {", ".join(names)}; exactly one robot per controller'
        ) if len(publishers) > 1 else None
        if len(publishers) != 1:
            return
        source = publishers[0]
        if self._source is not None and source[1] != self._source[1] and \
                self.mode in (Mode.TRACKING, Mode.PAUSED):
            self.halt(Fault(FaultName.MULTIPLE_JOINT_STATE_PUBLISHERS, (
                f"the joint states' sender changed from {self._source[0]} to {source[0]}: "
                'the run stopped; call ~/start')))
        self._source = source

    def start_refusal(self) -> str:
        """Return why tracking may not start now, or ''."""
        if self.robot_fault is not None:
            return f'robot not ready: {self.robot_fault.message}'
        if self.commander_fault is not None:
            return f'cannot start: {self.commander_fault.message}'
        if self.sources_fault is not None:
            return f'cannot start: {self.sources_fault.message}'
        return ''

    def review(self, input_fault: Fault | None, stale_fault: Fault | None,
               now_s: float) -> list[Fault]:
        """
        Return this period's faults before any command, changing the mode they force.

        A held fault (robot not ready, another commander) halts a run at once; a fault of
        the input pauses it; a pause longer than ``resume_timeout`` halts it.
        """
        faults = [f for f in (input_fault, self.sources_fault, self.robot_fault,
                              self.commander_fault, stale_fault) if f is not None]
        held = self.robot_fault or self.commander_fault
        if held is not None and self.mode in (Mode.TRACKING, Mode.PAUSED):
            self.stop()                               # idle; the fault says why meanwhile
        elif faults and self.mode == Mode.TRACKING:
            self.pause(now_s)
        if self.mode == Mode.PAUSED and now_s - self.paused_s > self.resume_timeout_s:
            why = faults[0] if faults else self.pause_reason
            why = why or Fault(FaultName.STALE_INPUT, 'halted')
            self.halt(Fault(why.name, f'paused for more than resume_timeout '
                                      f'{self.resume_timeout_s:g} s ({why.message}); the task '
                                      'does not resume by itself: call ~/start'))
        if self.latched is not None and self.latched.name not in {f.name for f in faults}:
            faults.append(self.latched)               # the cause, while it is not there
        return faults

    def may_autostart(self, faults: Sequence[Fault]) -> bool:
        """Whether this period starts the first run by itself (armed, idle, nothing wrong)."""
        return self.mode == Mode.IDLE and self.armed and not faults

    def started(self) -> None:
        """Begin a run: tracking; an explicit start clears what was held."""
        self.mode = Mode.TRACKING
        self.armed = False
        self.latched = None
        self.paused_s = None
        self.paused_total_s = 0.0
        self._resumed = None

    def pause(self, now_s: float, why: Fault | None = None) -> None:
        """
        Stop the task's clock at ``now_s`` (a halt while tracking), ``why`` if known.

        In the period that resumed the last pause, that pause goes on: its clock, its
        start (for ``resume_timeout``) and its reason, unless ``why`` names another.
        """
        if self.mode != Mode.TRACKING:
            return
        self.mode = Mode.PAUSED
        if self._resumed is not None and self._resumed[0] == now_s:
            self.paused_total_s -= now_s - self._resumed[1]
            self.paused_s = self._resumed[1]
        else:
            self.paused_s = now_s
            self.pause_reason = None
        if why is not None:
            self.pause_reason = why

    def resume(self, now_s: float) -> None:
        """Run the task's clock again from where it stood."""
        self._resumed = (now_s, self.paused_s)
        self.paused_total_s += now_s - self.paused_s
        self.paused_s = None
        self.mode = Mode.TRACKING

    def halt(self, why: Fault) -> None:
        """Idle with ``why`` held until an explicit start."""
        self.mode = Mode.IDLE
        self.armed = False
        self.paused_s = None
        self.latched = why

    def stop(self) -> None:
        """Idle until an explicit start (``~/stop``: nothing is held)."""
        self.mode = Mode.IDLE
        self.armed = False
        self.paused_s = None
        self.latched = None


__all__ = ['Supervisor']
