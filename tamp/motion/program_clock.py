"""The clock of an exported program: when each of its motions starts.

A motion starts when everything listed before it has ended, or, marked ``concurrent_with`` a
motion of the other group, that motion's start plus its ``offset_s``; a group runs one motion at
a time. The run checker (which also says whether the group is free then), the re-timing hand-off
and the bag writer (in integer nanoseconds, with the gripper's time) share this one clock.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class ProgramClock:
    """Start of every motion placed so far, when each group is free again, and when all have ended."""

    start_at: dict[int, float] = field(default_factory=dict)  # event index -> its start
    free_at: dict[str, float] = field(default_factory=lambda: {"arm": 0, "base": 0})
    now: float = 0  # when everything placed so far has ended

    def start(self, concurrent_with: int | None = None, offset: float = 0) -> float:
        """Where the next event starts: now, or ``offset`` after the start of ``concurrent_with``."""
        return self.now if concurrent_with is None else self.start_at[concurrent_with] + offset

    def run(self, index: int, group: str, start: float, duration: float) -> None:
        """Place event ``index`` of ``group`` at ``start`` for ``duration``."""
        self.start_at[index] = start
        self.free_at[group] = start + duration
        self.now = max(self.now, self.free_at[group])

    def wait(self, index: int, duration: float) -> None:
        """Event ``index`` that holds every group (a gripper command) from now for ``duration``."""
        self.start_at[index] = self.now
        self.now += duration
