"""When a UAV or the station decides that its world is gone (DESIGN.md §7: a node started by
hand does not outlive its world).

The only evidence is the world's heartbeat (``protocol.WORLD_ALIVE_TOPIC``, every
``protocol.HEARTBEAT_PERIOD_S``), authenticated by the node before it gets here, and fresh:
each one taken must be later than the last by ``(started_ns, sequence)``, so a replayed
heartbeat is no news. Neither the graph nor a DDS liveliness lease counts: anyone on the
domain can write the topic, with any lease.

A late heartbeat is no proof of death either: a loaded machine can starve a process for a
few seconds (seen in CI: four test workers on two cores, every node of a mission in one
process, all of them lapsed together while the world ran). So the world is gone only once
its heartbeat has been overdue (``overdue_s``) at every look for ``grace_s`` seconds, counted
from the first look that found it so: a node starved itself learns late, and its world still
gets the whole grace. A node that never heard its world waits for it, however long.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class WorldLiveness:
    """Pure bookkeeping, no clock: every call passes ``now`` (steady seconds).

    ``grace_s``: how long the heartbeat may stay overdue; ``overdue_s``: how old the newest
    heartbeat may be before it is overdue (a few heartbeat periods)."""

    grace_s: float
    overdue_s: float
    newest: tuple[int, int] | None = None
    heard_at: float | None = None
    overdue_since: float | None = None
    gone: bool = False
    stale: int = 0

    def __post_init__(self) -> None:
        for name in ("grace_s", "overdue_s"):
            value = getattr(self, name)
            if not value >= 0 or value == float("inf"):
                raise ValueError(f"{name} must be a finite number >= 0, got {value}")

    def heartbeat(self, now: float, started_ns: int, sequence: int) -> bool:
        """An authentic heartbeat arrived: taken (True) if later than every one before it;
        a replay, or one of an older world, is counted in ``stale`` and changes nothing."""
        key = (started_ns, sequence)
        if self.newest is not None and key <= self.newest:
            self.stale += 1
            return False
        self.newest, self.heard_at, self.overdue_since = key, now, None
        return True

    def check(self, now: float) -> bool:
        """True (and ever after) once a heard world's heartbeat has been overdue at every
        look for ``grace_s``, from the first look that found it overdue."""
        if self.gone or self.heard_at is None:
            return self.gone
        if now - self.heard_at <= self.overdue_s:
            self.overdue_since = None
            return False
        if self.overdue_since is None:
            self.overdue_since = now
        self.gone = now - self.overdue_since >= self.grace_s
        return self.gone
