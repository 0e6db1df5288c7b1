"""A seeded scheduler that carries the protocol objects' messages on a virtual clock.

The in-process runner (:func:`uav_coop.sim.runner.fly`) uses it with no delay: every message
arrives at once, in the order sent (the lock-step). With :class:`Chaos` it is the test
scheduler of deterministic simulation testing (DESIGN.md §7): each message takes a seeded
random delay (so topics overtake one another; one topic keeps its order, as a reliable DDS
writer does for its reader), a node may pause and resume (what reached it meanwhile waits)
or fall silent from a step on (an outage), and the world's deadline and pace timers fire on
the virtual clock. Same seed, same schedule: a failing one replays from its seed.
"""

from __future__ import annotations

import heapq
import math
import random
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

from uav_coop.sim.nodes.effects import Effects
from uav_coop.sim.nodes.world import Wait, WorldEffects, WorldProtocol


@dataclass(frozen=True)
class Pause:
    """Node ``node`` (``uav0``, ``ground``) handles nothing from virtual second ``start_s``
    for ``seconds``; what reaches it meanwhile waits, in order."""

    node: str
    start_s: float
    seconds: float


@dataclass(frozen=True)
class Outage:
    """Node ``node`` stops when the first message of ``phase`` step ``step`` or later reaches
    it (a UAV's observation, the station's delivery) and comes back ``seconds`` later with all
    that reached it meanwhile (``inf``: never: it is gone)."""

    node: str
    phase: str
    step: int
    seconds: float = math.inf


@dataclass(frozen=True)
class Chaos:
    """A schedule: the seed of its draws, each message's delay (uniform in
    ``[0, max_delay_s]``), the pauses and the outages."""

    seed: int = 0
    max_delay_s: float = 0.0
    pauses: tuple[Pause, ...] = ()
    outages: tuple[Outage, ...] = ()

    def __post_init__(self) -> None:
        if not 0 <= self.max_delay_s < math.inf:
            raise ValueError(f"max_delay_s must be finite and >= 0, got {self.max_delay_s}")


class Team(Protocol):
    """The nodes other than the world, as the scheduler reaches them."""

    def node_of(self, topic: str) -> str | None:
        """Which node reads ``topic`` (``world``, ``uavN``, ``ground``); ``None``: only a viewer
        (nothing here carries it)."""

    def handle(self, world: WorldProtocol[Any], node: str, topic: str, payload: Any, now: float) -> Effects:
        """Hand ``payload`` (sent on ``topic``) to ``node``; what it sends back."""

    def step_of(self, topic: str, payload: Any) -> tuple[str, int] | None:
        """The ``(phase, step)`` a message to a node belongs to, if it starts one (for outages)."""

    def world_effects(self, out: WorldEffects) -> None:
        """What the world did on its own timer (a step begun, a relay or a step ended late)."""


@dataclass(order=True)
class _Event:
    at: float
    seq: int
    node: str = field(compare=False)
    topic: str = field(compare=False)
    payload: Any = field(compare=False)


class Scheduler:
    """Carries ``world``'s and ``team``'s messages. ``between_steps()``, if given, is asked
    before the world starts each step after the first: ``True`` stops the run there."""

    def __init__(self, world: WorldProtocol[Any], team: Team, chaos: Chaos | None = None) -> None:
        self.world = world
        self.team = team
        self.chaos = chaos or Chaos()
        self.rng = random.Random(self.chaos.seed)
        self.now = 0.0
        self._queue: list[_Event] = []
        self._seq = 0
        self._link_free: dict[str, float] = {}
        self._down: dict[str, float] = {}  # node -> back at (an outage begun)
        self._outages = {o.node: o for o in self.chaos.outages}
        self.handled = 0

    def post(self, effects: Effects) -> None:
        for send in effects.sends:
            node = self.team.node_of(send.topic)
            if node is None:  # a display topic (curves, plans): no node here reads it
                continue
            delay = self.rng.uniform(0.0, self.chaos.max_delay_s) if self.chaos.max_delay_s else 0.0
            # One topic keeps its order (a reliable writer to its reader); topics do not.
            at = max(self.now + delay, self._link_free.get(send.topic, 0.0))
            self._link_free[send.topic] = at
            self._push(at, node, send.topic, send.payload)

    def _push(self, at: float, node: str, topic: str, payload: Any) -> None:
        self._seq += 1
        heapq.heappush(self._queue, _Event(at, self._seq, node, topic, payload))

    def _held_until(self, node: str, topic: str, payload: Any) -> float | None:
        """When a node that is not handling now can take this message (``inf``: never)."""
        for p in self.chaos.pauses:
            if p.node == node and p.start_s <= self.now < p.start_s + p.seconds:
                return p.start_s + p.seconds
        back = self._down.get(node)
        if back is None and node in self._outages:
            outage = self._outages[node]
            at = self.team.step_of(topic, payload)
            if at is not None and at[0] == outage.phase and at[1] >= outage.step:
                back = self._down[node] = self.now + outage.seconds
        if back is not None and self.now < back:
            return back
        return None

    def run(self, effects: WorldEffects, between_steps: Callable[[], bool] | None = None) -> None:
        """Carry ``effects`` (the world's first) and all that follows, to the mission's end."""
        self.team.world_effects(effects)
        self.post(effects)
        world = self.world
        while True:
            wake = world.wake_at
            if self._queue and (wake is None or self._queue[0].at <= wake):
                event = heapq.heappop(self._queue)
                self.now = max(self.now, event.at)
                if event.node == "world" and world.done:
                    continue  # its result is written: what comes late changes nothing
                held = self._held_until(event.node, event.topic, event.payload)
                if held is not None:
                    if held < math.inf:
                        self._push(held, event.node, event.topic, event.payload)
                    continue
                self.handled += 1
                self.post(self.team.handle(world, event.node, event.topic, event.payload, self.now))
            elif wake is not None:
                if world.wait is Wait.PACE and between_steps is not None and between_steps():
                    return
                # A deadline passes strictly after its instant; a pace comes at it.
                self.now = max(self.now, wake if world.wait is Wait.PACE else math.nextafter(wake, math.inf))
                out = world.tick(self.now)
                self.team.world_effects(out)
                self.post(out)
            else:
                return
