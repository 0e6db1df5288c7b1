"""The world's side of the mission engine (:class:`uav_coop.sim.mission.Mission`), without I/O.

It decides when a step begins, when its radio is relayed and when it ends: at once when
every live UAV (and the station, when due) has answered, or when the step's deadline has
passed; with a pace, never sooner than ``pace_s`` after the step began. Before the first
step it waits for the team to connect, up to ``startup_timeout_s``. Time is what the driver
says it is (``now``, seconds on any monotonic clock: the wall's in ROS, a virtual one in a
test); the driver calls :meth:`WorldProtocol.tick` once :attr:`WorldProtocol.wake_at` has come.

Who is lost, and why, is said aloud: a log line, :attr:`WorldProtocol.lost_why`, and the
summary at the end.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Generic

from uav_coop import protocol
from uav_coop.sim.mission import Deliveries, Mission, P, Stage, StepStart
from uav_coop.sim.nodes.effects import INFO, WARNING, Effects
from uav_coop.sim.radio import GroundHeader, ReportHeader, TransitHeader


class Wait(Enum):
    """What the world waits for (the engine's stage says the rest)."""

    CONNECT = "waiting for the team to connect"
    PACE = "pacing"
    STEP = "in a step"
    DONE = "done"


@dataclass(frozen=True)
class WorldTiming:
    """The world's clocks (seconds): each phase of a step waits ``step_deadline_s`` for late
    answers; a step lasts at least ``pace_s``; the team has ``startup_timeout_s`` to connect."""

    step_deadline_s: float = 2.0
    startup_timeout_s: float = 60.0
    pace_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("step_deadline_s", "startup_timeout_s", "pace_s"):
            value = getattr(self, name)
            if not value >= 0 or value == float("inf"):
                raise ValueError(f"{name} must be a finite number >= 0, got {value}")


@dataclass(frozen=True)
class Relayed(Generic[P]):
    """One receiver's delivery of a step: its payloads in the relay's order, and the
    transit's broadcast news (UAVs only)."""

    step: int
    phase: str
    receiver: int
    payloads: list[P]
    news: Any = None


@dataclass
class WorldEffects(Effects):
    """:class:`Effects`, and what the world's node shows: the step that began, the relay
    done, and whether the mission ended."""

    began: list[StepStart] = field(default_factory=list)
    relayed: list[Deliveries[Any]] = field(default_factory=list)
    advanced: int = 0
    finished: bool = False


class WorldProtocol(Generic[P]):
    """``mission``'s world. ``step_by_step``: after each step it waits for :meth:`tick`
    (the in-process driver's pause between steps), as with a pace."""

    def __init__(self, mission: Mission[P], timing: WorldTiming, now: float, *, step_by_step: bool = False) -> None:
        self.mission = mission
        self.timing = timing
        self.step_by_step = step_by_step
        self.wait = Wait.CONNECT
        self.deadline = now + timing.startup_timeout_s
        self.step_started = now
        self._said: set[str] = set()  # the lost nodes the log has named
        self._ready: set[int] = set()
        self._station_ready = False

    @property
    def wake_at(self) -> float | None:
        """When :meth:`tick` has something to do (``None``: never again)."""
        return None if self.wait is Wait.DONE else self.deadline

    @property
    def done(self) -> bool:
        return self.wait is Wait.DONE

    # --- events ------------------------------------------------------------------------------
    def connect(
        self, now: float, ready: Iterable[int], station_ready: bool, recorder_ready: bool = True
    ) -> WorldEffects:
        """The team as its node sees it now: the UAVs whose endpoints are matched, whether
        the station's are, whether a recorder hears every writer (a recorded mission waits
        for it, up to the start-up deadline)."""
        out: WorldEffects = WorldEffects()
        if self.wait is not Wait.CONNECT:
            return out
        m = self.mission
        ready = self._ready = set(ready)
        self._station_ready = station_ready
        station = m.ground_id is not None
        station_ready = station_ready or not station
        if not recorder_ready and now <= self.deadline:
            return out
        if not ((len(ready) == m.n and station_ready) or now > self.deadline):
            return out
        never = f"did not connect within {self.timing.startup_timeout_s:g} s"
        for uav in sorted(set(range(m.n)) - ready):
            m.mark_lost(uav, never)
        if not station_ready:
            m.mark_station_lost(never)
        self._say_lost(out)
        said = "" if not station else f" and the ground station{'' if station_ready else ' not'}"
        out.say(INFO, f"{len(ready)} of {m.n} UAVs{said} connected; starting")
        self._begin_step(now, out)
        return out

    def tick(self, now: float) -> WorldEffects:
        """The time is ``now``: a pace that has come starts the next step; a passed deadline
        relays what came, or ends the step without the late."""
        out: WorldEffects = WorldEffects()
        m = self.mission
        if self.wait is Wait.CONNECT and now > self.deadline:  # as the team was last seen
            return self.connect(now, self._ready, self._station_ready)
        if self.wait is Wait.PACE and now >= self.deadline:
            self._begin_step(now, out)
        elif self.wait is Wait.STEP and now > self.deadline:
            if m.stage is Stage.RADIO:
                self._relay(now, out)
            elif m.stage is Stage.COMMAND:
                self._advance(now, out)
        return out

    def radio(self, now: float, uav: int, payload: P, header: ReportHeader | TransitHeader) -> WorldEffects:
        """UAV ``uav``'s radio message (checked by its node; bound to the topic it came on)."""
        out: WorldEffects = WorldEffects()
        self.mission.offer_radio(uav, payload, header)
        self._relay_if_complete(now, out)
        return out

    def ground(self, now: float, payload: P, header: GroundHeader, phase: str | None) -> WorldEffects:
        """The station's report (for this step or the next), sent in ``phase``."""
        out: WorldEffects = WorldEffects()
        self.mission.offer_ground(payload, header, phase)
        self._relay_if_complete(now, out)
        return out

    def command(
        self, now: float, uav: int, step: int, control: float, revision: int = 0, phase: str | None = None
    ) -> WorldEffects:
        out: WorldEffects = WorldEffects()
        m = self.mission
        m.command(uav, step, control, revision, phase)
        if self.wait is Wait.STEP and m.commands_complete:
            self._advance(now, out)
        return out

    # --- the step cycle ------------------------------------------------------------------------
    @property
    def lost_why(self) -> dict[str, str]:
        """Why each lost node is lost, in the order lost (:attr:`Mission.lost_why`)."""
        return self.mission.lost_why

    def _say_lost(self, out: WorldEffects) -> None:
        for who, why in self.mission.lost_why.items():
            if who not in self._said:
                self._said.add(who)
                out.say(WARNING, f"{who} {why}: lost")

    def _begin_step(self, now: float, out: WorldEffects) -> None:
        m = self.mission
        phase_before = m.phase
        self.step_started = now
        start = m.begin_step()
        for obs in (*start.farewells, *start.observations):
            out.send(protocol.observation_topic(obs.uav), obs)
        out.began.append(start)
        if phase_before != m.phase and m.transit_record is not None:
            self._say_lost(out)
            out.say(INFO, f"{m.transit_result().summary()}; search begins")
        if m.done:
            self.wait = Wait.DONE
            out.finished = True
            out.say(INFO, self.summary())
            return
        self.wait = Wait.STEP
        self.deadline = now + self.timing.step_deadline_s

    def _relay_if_complete(self, now: float, out: WorldEffects) -> None:
        if self.wait is Wait.STEP and self.mission.radio_complete:
            self._relay(now, out)

    def _relay(self, now: float, out: WorldEffects) -> None:
        m = self.mission
        got = m.relay()
        self._say_lost(out)
        out.relayed.append(got)
        for uav, payloads in got.to_uav.items():  # one per live UAV, even an empty one: it closes the step
            out.send(protocol.radio_in_topic(uav), Relayed(got.step, got.phase, uav, payloads, got.news))
        if got.to_station is not None and m.ground_id is not None:
            out.send(protocol.GROUND_RADIO_IN_TOPIC, Relayed(got.step, got.phase, m.ground_id, got.to_station))
        self.deadline = now + self.timing.step_deadline_s

    def _advance(self, now: float, out: WorldEffects) -> None:
        m = self.mission
        m.advance()
        out.advanced += 1
        self._say_lost(out)
        if self.timing.pace_s > 0 or self.step_by_step:  # the tick starts the next step when its time has come
            self.wait = Wait.PACE
            self.deadline = max(self.step_started + self.timing.pace_s, now)
        else:
            self._begin_step(now, out)

    def summary(self) -> str:
        """The mission's end in one line: targets, credits, the lost UAVs and station, and why."""
        m = self.mission
        found = f"{len(m.world.found_step)}/{len(m.search_scenario.truth.targets)} targets"
        lost = sorted(m.lost) or "none"
        line = f"mission over at step {m.world.step}: {found}, credits {m.world.credits}, lost UAVs {lost}"
        if m.ground_id is not None:
            line += f", ground station {'lost' if m.station_lost else 'up'}"
        if self.lost_why:
            line += " (" + "; ".join(f"{who}: {why}" for who, why in self.lost_why.items()) + ")"
        return line
