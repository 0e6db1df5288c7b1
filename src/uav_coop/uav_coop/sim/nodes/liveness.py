"""When a UAV or the station decides that its world is gone (DESIGN.md §7: a node started by
hand does not outlive its world).

The evidence comes from two places, each fed in with the time it was seen: the liveliness of
the world's heartbeat writer (a lease its middleware keeps) and the graph (does any node still
write the heartbeat topic?). A lapse alone is no proof of death: a loaded machine can starve a
process past its liveliness lease for a moment (seen in CI: four test workers on two cores,
every node of a mission in one process, all of them lapsed at once while the world ran, and
left). So the world is gone only once it has looked dead for ``grace_s`` seconds, after it
was seen once; a node that never saw a world waits for one, however long.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class WorldLiveness:
    """Pure bookkeeping, no clock: every call passes ``now`` (steady seconds).

    ``lively`` is the heartbeat's liveliness as last reported (a middleware that reports
    nothing leaves it true: the graph alone decides there); ``writers`` the number of
    heartbeat writers at the last look at the graph."""

    grace_s: float
    seen: bool = False
    lively: bool = True
    writers: int = 0
    dead_since: float | None = None
    gone: bool = False

    def __post_init__(self) -> None:
        if not self.grace_s >= 0 or self.grace_s == float("inf"):
            raise ValueError(f"grace_s must be a finite number >= 0, got {self.grace_s}")

    @property
    def looks_alive(self) -> bool:
        return self.lively and self.writers > 0

    def liveliness(self, now: float, alive_count: int) -> bool:
        """The heartbeat's liveliness changed: ``alive_count`` writers are alive now."""
        self.lively = alive_count > 0
        if self.lively:
            self.writers = max(self.writers, alive_count)
        return self.check(now)

    def graph(self, now: float, writers: int) -> bool:
        """A look at the graph: ``writers`` nodes write the heartbeat topic."""
        self.writers = writers
        return self.check(now)

    def check(self, now: float) -> bool:
        """True (and ever after) once a seen world has looked dead for ``grace_s``, counted
        from the first look that found it so: a node starved past the lease learns of the
        lapse late, and its world still gets the whole grace from then on."""
        if self.gone:
            return True
        if self.looks_alive:
            self.seen, self.dead_since = True, None
            return False
        if not self.seen:
            return False
        if self.dead_since is None:
            self.dead_since = now
        self.gone = now - self.dead_since >= self.grace_s
        return self.gone
