"""The lock-step mission engine: one object owns a whole mission, both phases (the transit,
then the search), the truth, the radio relay, the ground station's wiring, the lost-UAV
rules and the result. Every driver moves messages in and out of it and decides nothing the
engine decides: the in-process runner (:mod:`uav_coop.sim.runner`), the ROS world node,
the benches and the tests. Parity between the in-process and the ROS run is then a property
of the design: both feed the same engine the same messages.

One step ``k`` of the current phase::

    start = mission.begin_step()          # observations for the live UAVs (and farewells)
    mission.offer_radio(uav, payload, header)      # each UAV's radio message for k
    mission.offer_ground(payload, header)          # the station's report (for k or k + 1)
    got = mission.relay()                 # what the channel models deliver, per receiver
    mission.command(uav, control, revision)        # each UAV's control for k
    mission.advance()                     # apply the controls; the next step (or phase)

``relay()`` and ``advance()`` may be called before every UAV has answered (a driver's
deadline passed): the missing ones count as missed, and a UAV (or the station) that misses
``max_missed`` steps in a row is lost. The engine relays payloads it never opens; the
driver gives it a header per payload (:mod:`uav_coop.sim.radio`). Every ``offer_*`` and
``command`` returns ``None`` when taken, or the reason it was refused (counted, never
applied): a wrong step or phase, a sender that is not live, a second answer, a bad value.

The ground station: with a scenario ``ground:`` section it is radio node ``N`` (the team
size), a repeater in the search and the replanning station in the transit. Without one, the
transit's pop-up news is a *broadcast*: when the threat is first detected the engine
replans every reference from the true poses and hands the plan to every UAV in that step's
delivery (``Deliveries.news``), no radio involved.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Any, Generic, TypeVar

import numpy as np

from uav_coop.model import Scenario, to_paper
from uav_coop.planning.dubins import Pose
from uav_coop.planning.foraging import ForagingConfig
from uav_coop.planning.pareto import ParetoConfig, ParetoSolution
from uav_coop.search.kinematics import Cell
from uav_coop.search.planners import VehicleState
from uav_coop.sim.radio import (
    GroundHeader,
    Header,
    PlanRecord,
    PlanUpdate,
    ReceptionStats,
    ReportHeader,
    Threat,
    TransitHeader,
)
from uav_coop.sim.relay import LinkCounts, Relay
from uav_coop.sim.results import (
    Knowledge,
    MissionResult,
    build_result,
    divergence_from_terms,
    divergence_summary,
    relay_summary,
)
from uav_coop.sim.transit.planning import known_hazard, offline_plan, plan_from, transit_foraging, wire_pose
from uav_coop.sim.transit.result import TransitResult, transit_result
from uav_coop.sim.transit.world import TransitWorld
from uav_coop.sim.world import World

P = TypeVar("P")

TRANSIT = "transit"
SEARCH = "search"


#: The station's name in :attr:`Mission.lost_why`.
STATION = "the ground station"


class Stage(Enum):
    IDLE = "between steps"
    RADIO = "collecting radio"
    COMMAND = "collecting commands"
    DONE = "done"


@dataclass(frozen=True)
class SearchObservation:
    """What the world tells UAV ``uav`` at the start of search step ``step``: its cell and
    heading (45° units) after the last move and its sensor reading there (seed 001 eq. 4).
    ``over``: the mission is over for it (the last observation it gets)."""

    uav: int
    step: int
    cell: Cell
    heading: int
    found_peak: int | None
    over: bool = False


@dataclass(frozen=True)
class TransitObservation:
    """What the world tells UAV ``uav`` at the start of transit step ``step``: its pose (as
    the wire carries it, :func:`uav_coop.sim.transit.planning.wire_pose`), whether it has arrived,
    and its threat sensor. ``over``: it is out of the mission (the last it gets)."""

    uav: int
    step: int
    pose: Pose
    arrived: bool
    threat: Threat | None
    over: bool = False


Observation = SearchObservation | TransitObservation


@dataclass(frozen=True)
class StepStart:
    """The start of a step: the observations for the live UAVs (every one of them ``over``
    when the mission ends with this step) and ``farewells``: the last observation of each UAV
    that left the mission since the previous step (lost, or it did not reach its ingress)."""

    phase: str
    step: int
    observations: tuple[Observation, ...]
    farewells: tuple[Observation, ...]
    over: bool


@dataclass(frozen=True)
class Deliveries(Generic[P]):
    """What the relay delivered in one step: for every live UAV (an empty list too: it closes
    the step's radio), for the station (``None``: no station, or it is lost) in the order
    heard, and the transit's broadcast news (a mission without a station). ``headers`` holds,
    for each receiver (the station under its id), the radio headers of what it got, in the
    same order (who sent each message, and its seq)."""

    phase: str
    step: int
    to_uav: dict[int, list[P]]
    to_station: list[P] | None
    news: PlanUpdate | None
    headers: dict[int, list[ReportHeader | TransitHeader | GroundHeader]] = field(default_factory=dict)


class Mission(Generic[P]):
    """One mission of ``scenario`` (see the module docstring for the step cycle).

    ``planner``/``teammates`` are recorded in the result (the UAVs' planner and teammate
    policy; default: the scenario's). ``transit``: fly the scenario's transit phase first (if
    it has one); ``search``: search after it. ``radio=False``: the team exchanges nothing
    (one shared belief, perfect communication): no relay, and the result has no
    ``messages`` or ``beliefs``. ``starts`` (search only) places UAVs where an earlier
    ingress left them (``None``: out of the mission). ``foraging``/``pareto`` override the
    transit's configuration.
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        planner: str | None = None,
        teammates: str | None = None,
        transit: bool = True,
        search: bool = True,
        radio: bool = True,
        max_missed: int = 3,
        starts: Mapping[int, tuple[Cell, int] | None] | None = None,
        foraging: ForagingConfig | None = None,
        pareto: ParetoConfig | None = None,
        with_bounds: bool = True,
        distributions: list[np.ndarray] | None = None,
    ) -> None:
        if max_missed < 1:
            raise ValueError(f"max_missed must be at least 1, got {max_missed}")
        fly_transit = transit and scenario.transit is not None
        if not fly_transit and not search:
            raise ValueError("a mission needs a phase: search, or a scenario with a transit: section")
        if not radio and (fly_transit or not scenario.comms.perfect or scenario.ground is not None):
            raise ValueError("radio=False (a shared belief) needs perfect links, no ground station and no transit")
        self.scenario = scenario
        self.planner = (planner or scenario.planner).lower()
        self.teammates = teammates or scenario.teammates.policy
        self.radio = radio
        self.max_missed = max_missed
        self.with_bounds = with_bounds
        self.distributions = distributions
        self.n = len(scenario.public.vehicles)
        ground = scenario.ground
        self.ground_id: int | None = None if ground is None else self.n
        self.ground_cell: Cell | None = None if ground is None else ground.cell
        self.pareto = pareto or ParetoConfig()
        self._search_on = search

        # The search's world exists from the start: it holds who is lost.
        if fly_transit:
            self.search_scenario = search_scenario(scenario)
        else:
            self.search_scenario = scenario
        pub = self.search_scenario.public
        self.world = World(pub, scenario.truth)
        self.trajectories: list[list[list[int]]] = [[] for _ in range(self.n)]

        self.transit_world: TransitWorld | None = None
        self.transit_record: TransitResult | None = None
        if fly_transit:
            spec = scenario.transit
            assert spec is not None
            self.transit_world = TransitWorld(scenario, foraging or transit_foraging(spec))
            t0 = time.perf_counter()
            self.offline: ParetoSolution | None = offline_plan(scenario, self.pareto)
            self.offline_plan_s = time.perf_counter() - t0
            self._known = known_hazard(scenario)
            self.phase = TRANSIT
        else:
            self.offline = None
            self.offline_plan_s = 0.0
            self.phase = SEARCH
            _place(self.world, starts)
        self.adopted: list[int | None] = [None] * self.n
        self.plan_record: PlanRecord | None = None  # the first plan the station radioed
        self.news: PlanUpdate | None = None  # the transit's broadcast replan (no station)
        self._news_ms = 0.0

        self.stage = Stage.IDLE
        #: Why each lost node is lost ("UAV 2", "the ground station" -> why), in the order lost.
        self.lost_why: dict[str, str] = {}
        self.refused: Counter[tuple[str, str]] = Counter()  # (radio | command, why) -> count
        self.station_lost = False
        self._missed = dict.fromkeys(range(self.n), 0)
        self._station_missed = 0
        self._told: set[int] = set()  # UAVs that got their farewell
        self._radios: dict[int, tuple[P, Header]] = {}
        self._ground: dict[int, tuple[P, GroundHeader]] = {}
        self._answered: set[int] = set()
        self._commands: dict[int, int | float] = {}
        self._step_t0 = 0.0
        self._phase_wall: dict[str, list[float]] = {TRANSIT: [], SEARCH: []}
        self._phase_cpu: dict[str, list[float]] = {TRANSIT: [], SEARCH: []}
        # Each phase's first step start and last step end: the elapsed time, pauses included
        # (a driver that paces the mission waits between steps; the step walls leave that out).
        self._phase_span: dict[str, list[float]] = {TRANSIT: [], SEARCH: []}
        self._cpu0 = 0.0
        self._result: MissionResult | None = None
        self._start_phase()

    # --- state --------------------------------------------------------------------------------
    @property
    def done(self) -> bool:
        return self.stage is Stage.DONE

    @property
    def step(self) -> int:
        """The current phase's step (the transit counts from 1, the search from 0)."""
        if self.phase == TRANSIT and self.transit_world is not None:
            return self.transit_world.step
        return self.world.step

    @property
    def clock_step(self) -> int:
        """Steps since take-off (the simulated clock): the search's step 0 comes after the
        transit's steps."""
        offset = 0 if self.transit_world is None or self.phase == TRANSIT else self.transit_world.step
        return offset + self.step

    @property
    def live(self) -> set[int]:
        return set(range(self.n)) - self.world.lost

    @property
    def lost(self) -> set[int]:
        return set(self.world.lost)

    def missed_in_a_row(self, uav: int) -> int:
        """The deadlines UAV ``uav`` has missed in a row so far (``max_missed`` of them: lost)."""
        return self._missed[uav]

    @property
    def late_radio(self) -> int:
        """Radio messages refused so far (any reason)."""
        return sum(n for (what, _), n in self.refused.items() if what == "radio")

    @property
    def late_commands(self) -> int:
        """Commands refused so far (any reason)."""
        return sum(n for (what, _), n in self.refused.items() if what == "command")

    @property
    def station_due(self) -> bool:
        """Whether this step's radio waits for the station's report: from each phase's second
        step on (at a phase's first step it has heard nothing of the phase yet)."""
        first = 1 if self.phase == TRANSIT else 0
        return self.ground_id is not None and not self.station_lost and self.step > first

    @property
    def radio_complete(self) -> bool:
        return (
            self.stage is Stage.RADIO
            and self.live <= set(self._radios)
            and (not self.station_due or self.step in self._ground)
        )

    @property
    def commands_complete(self) -> bool:
        return self.stage is Stage.COMMAND and self.live <= set(self._commands)

    def positions(self) -> dict[int, Cell]:
        """Every radio node's cell now, for the range models (the station's too)."""
        if self.phase == TRANSIT and self.transit_world is not None:
            positions = self.transit_world.positions()
        else:
            positions = {vid: state.cell for vid, state in self.world.states.items()}
        if self.ground_id is not None and self.ground_cell is not None:
            positions[self.ground_id] = self.ground_cell
        return positions

    def mark_lost(self, uav: int, why: str = "taken out of the mission") -> None:
        """Take a UAV out of the mission (it never connected, or stopped answering): it
        neither moves nor senses from now on, and gets one farewell observation. ``why`` is
        kept in :attr:`lost_why`."""
        if not 0 <= uav < self.n:
            raise ValueError(f"no UAV {uav} in a team of {self.n}")
        if uav not in self.world.lost:
            self.lost_why.setdefault(f"UAV {uav}", why)
        self.world.mark_lost(uav)
        if self.phase == TRANSIT and self.transit_world is not None:
            self.transit_world.mark_lost(uav)

    def link_counts(self) -> dict[tuple[int, int], LinkCounts]:
        """The current phase's per-link counts, (sender, receiver) -> counts (for live stats)."""
        return self._relay.counts

    def totals(self) -> dict[str, int]:
        """The current phase's message totals so far (sent, delivered, dropped by reason)."""
        return self._relay.totals()

    def mark_station_lost(self, why: str = "taken out of the mission") -> None:
        if not self.station_lost:
            self.lost_why.setdefault(STATION, why)
        self.station_lost = True

    # --- the step cycle -----------------------------------------------------------------------
    def begin_step(self) -> StepStart:
        """Sense and observe: the step's observations (the mission may end here)."""
        self._expect(Stage.IDLE, "begin_step")
        tw = self.transit_world
        if self.phase == TRANSIT and tw is not None and tw.done:
            farewells = self._end_transit()
            if not self._search_on:
                self.stage = Stage.DONE
                return StepStart(TRANSIT, tw.step, (), farewells, True)
            return self._begin_search_step(farewells)
        if self.phase == TRANSIT:
            return self._begin_transit_step()
        return self._begin_search_step(())

    def offer_radio(self, sender: int, payload: P, header: ReportHeader | TransitHeader) -> str | None:
        """UAV ``sender``'s radio message for this step."""
        want = TransitHeader if self.phase == TRANSIT else ReportHeader
        if not isinstance(header, want):
            return self._refuse_radio("wrong phase")
        if self.stage is not Stage.RADIO or header.step != self.step:
            return self._refuse_radio("not this step")
        if header.sender != sender:
            return self._refuse_radio("claims another UAV's id")
        if sender not in self.live:
            return self._refuse_radio("not a live UAV")
        if sender in self._radios:
            return self._refuse_radio("a second message")
        tw = self.transit_world
        # Nobody can know of the pop-up before some UAV has sensed it, and the world knows when.
        if (
            isinstance(header, TransitHeader)
            and header.knows_threat
            and tw is not None
            and (tw.detected_step is None or header.step < tw.detected_step)
        ):
            return self._refuse_radio("knows of a threat nobody has detected")
        self._radios[sender] = (payload, header)
        if isinstance(header, TransitHeader) and self.transit_world is not None:
            self.transit_world.radioed(sender, header.step, header.knows_threat)
        return None

    def offer_ground(self, payload: P, header: GroundHeader, phase: str | None = None) -> str | None:
        """The station's report for this step or the next (it answers a step's delivery with
        its report for the next one, often before the step is over). ``phase``: the phase it
        was sent in (default: the current one); one for the previous phase is dropped."""
        if phase is not None and phase != self.phase:
            return "previous phase"  # its answer to the transit's last delivery: not late
        if self.ground_id is None or self.station_lost or self.stage is Stage.DONE:
            return self._refuse_radio("no station")
        if (self.phase == TRANSIT and header.relayed) or (self.phase == SEARCH and header.plan is not None):
            return self._refuse_radio("wrong phase")
        if not self.step <= header.step <= self.step + 1:
            return self._refuse_radio("not this step")
        if header.step == self.step and self.stage is Stage.COMMAND:
            return self._refuse_radio("not this step")  # that step's radio phase is over
        # Between steps (IDLE: a paced world waits) the step is the next one, not yet begun:
        # the station's report for it is on time.
        if header.step in self._ground:
            return self._refuse_radio("a second message")
        self._ground[header.step] = (payload, header)
        return None

    def relay(self) -> Deliveries[P]:
        """Offer the step's radio to the channel models and collect what is due. Called when
        :attr:`radio_complete` or when the driver's deadline passed."""
        self._expect(Stage.RADIO, "relay")
        k = self.step
        positions = self.positions()
        if self.station_due:
            if k in self._ground:
                self._station_missed = 0
            else:
                self._station_missed += 1
                if self._station_missed >= self.max_missed:
                    self.mark_station_lost(f"missed {self.max_missed} deadlines in a row at {self.phase} step {k}")
        gone = set(self.world.lost)
        if self.ground_id is not None and self.station_lost:
            gone.add(self.ground_id)
        lost = frozenset(gone)
        relay = self._relay
        for sender in sorted(self._radios):
            payload, header = self._radios[sender]
            relay.offer(sender, k, positions, relay.nodes, (payload, header), lost, header.size_bytes, header.seq)
        beacon = self._ground.pop(k, None)
        if beacon is not None and self.ground_id is not None and not self.station_lost:
            payload, gheader = beacon
            # In the transit the station radios only once it has a plan (its first packet).
            if self.phase == SEARCH or gheader.plan is not None:
                relay.offer(
                    self.ground_id,
                    k,
                    positions,
                    range(self.n),
                    (payload, gheader),
                    lost,
                    gheader.size_bytes,
                    gheader.seq,
                )
                self._station_sent += 1
                self._station_repeated += len(gheader.relayed)
                if gheader.plan is not None and self.plan_record is None:
                    self.plan_record = gheader.plan
        delivered = relay.collect(k, lost)
        to_uav: dict[int, list[P]] = {}
        headers: dict[int, list[Any]] = {}
        for uav in sorted(self.live):
            got = delivered.get(uav, [])
            to_uav[uav] = [p for p, _ in got]
            headers[uav] = [h for _, h in got]
            if self._knowledge is not None:
                self._learn(uav, [h for _, h in got])
        to_station: list[P] | None = None
        if self.ground_id is not None and not self.station_lost:
            heard = delivered.get(self.ground_id, [])
            to_station = [p for p, _ in heard]
            headers[self.ground_id] = [h for _, h in heard]
            if self.phase == SEARCH:
                for _, h in heard:
                    if isinstance(h, ReportHeader):
                        self._station_heard[h.sender].record(h.seq, h.step)
        if self._knowledge is not None:
            self._divergence.append(self._knowledge.terms())  # the means at the end: off the step's path
        news = self.news if self.news is not None and self.news.planned_step == k else None
        self._answered = set(self._radios)
        self._commands = {}
        self.stage = Stage.COMMAND
        return Deliveries(self.phase, k, to_uav, to_station, news, headers)

    def command(self, uav: int, step: int, control: float, revision: int = 0, phase: str | None = None) -> str | None:
        """UAV ``uav``'s control for step ``step`` (this one): its wanted heading (45° units,
        0..7) in the search, its turn (rad, finite) in the transit, with the plan revision it
        flies. ``phase``: the phase it was sent in (default: the current one)."""
        if phase is not None and phase != self.phase:
            return self._refuse_command("wrong phase")
        if self.stage is not Stage.COMMAND or step != self.step:
            return self._refuse_command("not this step")
        if uav not in self.live:
            return self._refuse_command("not a live UAV")
        if uav in self._commands:
            return self._refuse_command("a second command")
        if self.phase == TRANSIT:
            turn = float(control)
            if not math.isfinite(turn):
                return self._refuse_command("turn not finite")
            self._commands[uav] = turn
            if revision > 0 and self.adopted[uav] is None:
                self.adopted[uav] = self.step  # it took the station's plan in this step's radio
        else:
            if not (math.isfinite(control) and control == int(control) and 0 <= control < 8):
                return self._refuse_command("heading not in 0..7")
            self._commands[uav] = int(control)
        return None

    def advance(self) -> None:
        """Apply the controls and move time on. Called when :attr:`commands_complete` or when
        the driver's deadline passed; UAVs without a radio message and a command this step
        missed it."""
        self._expect(Stage.COMMAND, "advance")
        for uav in sorted(self.live):
            if uav in self._commands and uav in self._answered:
                self._missed[uav] = 0
                continue
            self._missed[uav] += 1
            if self._missed[uav] >= self.max_missed:
                self.mark_lost(uav, f"missed {self.max_missed} deadlines in a row at {self.phase} step {self.step}")
        if self.phase == TRANSIT and self.transit_world is not None:
            self.transit_world.advance({i: float(c) for i, c in self._commands.items()})
        else:
            self.world.advance({i: int(c) for i, c in self._commands.items()})
            _record_states(self.world, self.trajectories)
        now = time.perf_counter()
        self._phase_wall[self.phase].append(now - self._step_t0)
        span = self._phase_span[self.phase]
        span[:] = [span[0] if span else self._step_t0, now]
        self.stage = Stage.IDLE

    # --- results ------------------------------------------------------------------------------
    def transit_result(self) -> TransitResult:
        """The transit's record (once the transit is over)."""
        if self.transit_record is None:
            raise RuntimeError("the transit is not over")
        return self.transit_record

    def result(self) -> MissionResult:
        """The mission's result (``results.json``), once :attr:`done`."""
        if not self.done or not self._search_on:
            raise RuntimeError(
                "the mission is not over" if not self.done else "a transit-only mission: see transit_result"
            )
        if self._result is not None:
            return self._result
        self._result = self._build_result()
        return self._result

    def partial_result(self, reason: str) -> MissionResult:
        """What a mission stopped before its end leaves (``results.json`` with ``partial``):
        the search as far as its last completed step (``steps`` is that step, not k_max), the
        transit's record if the transit was over, and ``partial`` saying why, in which phase
        and at which step. Called between steps, as a node's shutdown is."""
        if not self._search_on:
            raise RuntimeError("a transit-only mission: see transit_result")
        result = self._build_result()
        if self.phase == SEARCH:
            result.steps = self.world.step
        else:
            result.steps = 0
        result.partial = {"reason": reason, "phase": self.phase, "step": self.step}
        return result

    def _build_result(self) -> MissionResult:
        messages: dict[str, Any] | None = None
        if self.radio:
            messages = {
                **relay_summary(self._relay, self.world.step),
                "late_commands": self.late_commands,
                "late_radio": self.late_radio,
                "lost_uavs": sorted(self.world.lost),
            }
            if self.ground_id is not None and self.ground_cell is not None:
                cell = self.ground_cell
                messages["ground"] = {
                    "id": self.ground_id,
                    "cell": [cell[0] + 1, cell[1] + 1],
                    "transmissions": self._station_sent,
                    "repeated": self._station_repeated,
                    "heard": {str(i): s.to_dict() for i, s in sorted(self._station_heard.items())},
                    "lost": self.station_lost,
                }
        result = build_result(
            self.search_scenario,
            self.planner,
            self.world,
            self.trajectories,
            self.with_bounds,
            self.distributions,
            messages,
        )
        result.timing = self._timing(SEARCH)
        result.teammates = self.teammates
        if self._knowledge is not None:
            result.beliefs = divergence_summary([divergence_from_terms(t) for t in self._divergence])
        if self.transit_record is not None:
            result.transit = self.transit_record.to_dict()
        return result

    # --- internals ----------------------------------------------------------------------------
    def _expect(self, stage: Stage, what: str) -> None:
        if self.stage is not stage:
            raise RuntimeError(f"{what}() while {self.stage.value} (expected: {stage.value})")

    def refuse(self, what: str, why: str) -> str:
        """Count a message refused before it reached the engine (``what``: radio or command),
        as the engine counts its own refusals; returns ``why``."""
        if what not in ("radio", "command"):
            raise ValueError(f"what must be radio or command, got {what!r}")
        self.refused[(what, why)] += 1
        return why

    def _refuse_radio(self, why: str) -> str:
        return self.refuse("radio", why)

    def _refuse_command(self, why: str) -> str:
        return self.refuse("command", why)

    def _start_phase(self) -> None:
        """A fresh relay, station counters and knowledge for the phase that begins."""
        ground = self.scenario.ground
        self._relay: Relay[tuple[P, Header]] = Relay(
            self.scenario.comms, self.scenario.seed, self.n, None if ground is None else ground.comms
        )
        self._ground = {}
        self._station_missed = 0
        self._station_sent = 0
        self._station_repeated = 0
        self._station_heard = {i: ReceptionStats() for i in range(self.n)}
        self._knowledge: Knowledge | None = None
        self._divergence: list[tuple[list[float], list[float]]] = []
        if self.phase == SEARCH:
            if self.radio:
                self._knowledge = Knowledge(self.n)
            _record_states(self.world, self.trajectories)

    def _learn(self, uav: int, headers: list[Header]) -> None:
        """What UAV ``uav`` knows of the map: its own cells and every cell a report delivered
        to it (directly or repeated by the station) says was sensed."""
        known = self._knowledge
        assert known is not None
        for h in headers:
            reports = h.relayed if isinstance(h, GroundHeader) else (h,)
            for r in reports:
                if isinstance(r, ReportHeader) and r.sender != uav:
                    for cell in r.sensed:
                        known.learn(uav, cell)

    def _start_clock(self) -> None:
        self._step_t0 = time.perf_counter()
        if self.step == (1 if self.phase == TRANSIT else 0):
            self._cpu0 = time.process_time()

    def _farewell_lost(self) -> tuple[Observation, ...]:
        """A farewell for each UAV lost since the last step (missed its deadlines)."""
        out: list[Observation] = []
        for uav in sorted(self.world.lost - self._told):
            self._told.add(uav)
            if self.phase == TRANSIT and self.transit_world is not None:
                pose = self.transit_world.poses[uav]
                out.append(TransitObservation(uav, self.step, wire_pose(pose), False, None, over=True))
            else:
                s = self.world.states[uav]
                out.append(SearchObservation(uav, self.step, s.cell, s.heading, None, over=True))
        return tuple(out)

    def _begin_transit_step(self) -> StepStart:
        tw = self.transit_world
        assert tw is not None
        self._start_clock()
        farewells = self._farewell_lost()
        k = tw.step
        sensed = tw.sense()
        if self.ground_id is None and tw.detected_step == k and self.news is None:
            self._broadcast_replan(k, sensed)
        observations = tuple(
            TransitObservation(i, k, wire_pose(tw.poses[i]), tw.arrived[i], sensed[i]) for i in sorted(self.live)
        )
        self._radios = {}
        self.stage = Stage.RADIO
        return StepStart(TRANSIT, k, observations, farewells, False)

    def _broadcast_replan(self, k: int, sensed: list[Threat | None]) -> None:
        """No station: the pop-up news is everybody's at once, and every reference is replanned
        from the true poses of the UAVs still flying."""
        tw = self.transit_world
        assert tw is not None and tw.detected_by is not None
        threat = sensed[tw.detected_by]
        assert threat is not None
        poses = {i: (p.x, p.y) for i, p in enumerate(tw.poses) if not tw.arrived[i]}
        t0 = time.perf_counter()
        solution = plan_from(poses, self._known + threat.grid(*self._known.shape), self.scenario, self.pareto)
        self._news_ms = 1e3 * (time.perf_counter() - t0)
        paths = dict(zip(sorted(poses), solution.paths, strict=True))
        self.news = PlanUpdate(1, paths, (threat,), solution, k, broadcast=True)
        self.adopted = [k] * self.n

    def _begin_search_step(self, farewells: tuple[Observation, ...]) -> StepStart:
        self._start_clock()
        farewells = farewells + self._farewell_lost()
        k = self.world.step
        readings = {r.vehicle_id: r for r in self.world.sense()}
        pub = self.search_scenario.public
        over = self.world.all_found or k >= pub.k_max or not self.live
        observations = []
        for i in sorted(self.live):
            state, reading = self.world.states[i], readings.get(i)
            found = None if reading is None else reading.found_peak
            observations.append(SearchObservation(i, k, state.cell, state.heading, found, over))
            if self._knowledge is not None and not over:
                self._knowledge.learn(i, state.cell)
        self._radios = {}
        if over:
            self._phase_cpu[SEARCH].append(time.process_time() - self._cpu0)
            self.stage = Stage.DONE
        elif not self.radio:  # a shared belief exchanges nothing: straight to the commands
            self.stage, self._answered, self._commands = Stage.COMMAND, set(self.live), {}
        else:
            self.stage = Stage.RADIO
        return StepStart(SEARCH, k, tuple(observations), farewells, over)

    def _end_transit(self) -> tuple[Observation, ...]:
        """The transit is over: its record; the UAVs at their ingress points (one that did not
        arrive is out: its farewell); the search's phase begins with a fresh relay."""
        tw = self.transit_world
        assert tw is not None and self.offline is not None
        self._phase_cpu[TRANSIT].append(time.process_time() - self._cpu0)
        record = self.plan_record
        if record is not None:
            replanned: list[tuple[Cell, ...]] | None = list(record.paths)
            replan_ms, planned_step = record.planning_ms, record.planned_step
        elif self.news is not None and self.news.solution is not None:
            replanned, replan_ms, planned_step = list(self.news.solution.paths), self._news_ms, None
        else:
            replanned, replan_ms, planned_step = None, 0.0, None
        self.transit_record = transit_result(
            tw,
            self.offline,
            replanned,
            list(self.adopted),
            planned_step,
            self.teammates,
            {k: int(v) for k, v in self._relay.totals().items()},
            {"offline_plan_s": round(self.offline_plan_s, 4), "replan_ms": round(replan_ms, 3)},
        )
        self.transit_record.timing.update(self._timing(TRANSIT))
        farewells = []
        before = set(self.world.lost)
        _place(self.world, {k: tw.search_start(k) for k in range(tw.n)})
        for uav in sorted(self.world.lost - before):
            self.lost_why.setdefault(f"UAV {uav}", f"did not reach its ingress point by transit step {tw.step}")
            self._told.add(uav)
            farewells.append(TransitObservation(uav, tw.step, wire_pose(tw.poses[uav]), False, None, over=True))
        self._told |= before
        self.phase = SEARCH
        if self._search_on:
            self._start_phase()
        return tuple(farewells)

    def _timing(self, phase: str) -> dict[str, float]:
        walls = self._phase_wall[phase]
        wall = sum(walls)
        cpu = sum(self._phase_cpu[phase])
        span = self._phase_span[phase]
        return {
            "wall_s": round(wall, 3),
            "elapsed_s": round(span[1] - span[0], 3) if span else 0.0,
            "steps": len(walls),
            "steps_per_s": round(len(walls) / wall, 2) if wall > 0 else 0.0,
            "cpu_ms_per_step": round(1e3 * cpu / max(len(walls), 1), 3),
        }


def _place(world: World, starts: Mapping[int, tuple[Cell, int] | None] | None) -> None:
    """Put the vehicles where an ingress left them (``None``: out of the mission)."""
    for vid, start in (starts or {}).items():
        if start is None:
            world.mark_lost(vid)
        else:
            world.states[vid] = VehicleState(vid, start[0], start[1])


def _record_states(world: World, trajectories: list[list[list[int]]]) -> None:
    """Append every vehicle's current ``[x, y, heading_deg]`` (paper coordinates)."""
    for vid, state in world.states.items():
        trajectories[vid].append([*to_paper(state.cell), state.heading * 45])


def search_scenario(scenario: Scenario) -> Scenario:
    """The search phase of an ingress mission: the public starts are the transit goals
    (the ingress points), with the scenario's headings; no transit section. What the UAVs
    may know of each other before the search is that: their first reports tell the rest."""
    spec = scenario.transit
    if spec is None:
        raise ValueError(f"scenario {scenario.name} has no transit: section")
    pub = scenario.public
    vehicles = tuple(replace(v, start=goal) for v, goal in zip(pub.vehicles, spec.goals, strict=True))
    return replace(scenario, public=replace(pub, vehicles=vehicles), transit=None)
