"""
The live loop's supervisor: its mode, the faults that hold it, and when it may start.

Tracking stops (idle) while the robot is not ready or another node commands the arm, and
resumes only by an explicit start; it pauses to idle on stale input, and autostart (while
armed) starts it again once nothing holds it.
"""

from __future__ import annotations

from typing import Sequence

from .faults import Fault, FaultName, Mode


class Supervisor:
    """Mode and held faults of one loop; ``autostart`` arms the first automatic start."""

    def __init__(self, autostart: bool) -> None:
        self.autostart = autostart
        self.mode = Mode.IDLE
        self.armed = autostart             # autostart may (re)start tracking
        self.robot_fault: Fault | None = None
        self.commander_fault: Fault | None = None

    def set_robot_ready(self, ready: bool, reason: str = '') -> None:
        """Say whether the robot may be commanded (its enable state); ``reason`` why not."""
        self.robot_fault = None if ready else Fault(FaultName.ROBOT_DISABLED,
                                                    reason or 'not ready')

    def set_other_commanders(self, nodes: Sequence[str]) -> None:
        """Name the nodes publishing on this loop's command topic when it is not alone."""
        self.commander_fault = Fault(
            FaultName.OTHER_COMMANDER, f'another node publishes on the command topic: '
            f'{", ".join(nodes)}; one controller per arm') if nodes else None

    def start_refusal(self) -> str:
        """Return why tracking may not start now, or ''."""
        if self.robot_fault is not None:
            return f'robot not ready: {self.robot_fault.message}'
        if self.commander_fault is not None:
            return f'cannot start: {self.commander_fault.message}'
        return ''

    def review(self, input_fault: Fault | None, stale_fault: Fault | None) -> list[Fault]:
        """
        Return this period's faults before any command, changing the mode they force.

        A held fault (robot not ready, another commander) stops tracking: only an
        explicit start resumes it. Stale input pauses it to idle, for autostart.
        """
        faults = [input_fault] if input_fault is not None else []
        for held in (self.robot_fault, self.commander_fault):
            if held is not None:
                faults.append(held)
                if self.mode == Mode.TRACKING:
                    self.stop()
        if stale_fault is not None:
            faults.append(stale_fault)
            if self.mode == Mode.TRACKING:
                self.mode = Mode.IDLE
        return faults

    def may_autostart(self, faults: Sequence[Fault]) -> bool:
        """Whether this period starts tracking by itself (armed, idle, nothing wrong)."""
        return self.mode == Mode.IDLE and self.armed and not faults

    def started(self) -> None:
        """Tracking has started; with autostart, a stale-input pause restarts it."""
        self.mode = Mode.TRACKING
        self.armed = self.autostart

    def stop(self) -> None:
        """Idle until an explicit start (autostart does not restart a stopped loop)."""
        self.mode = Mode.IDLE
        self.armed = False


__all__ = ['Supervisor']
