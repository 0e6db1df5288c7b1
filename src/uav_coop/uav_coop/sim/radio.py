"""What goes over the radio: the messages' core types, their sizes on the wire, and the
headers the mission engine reads of them.

The engine (:mod:`uav_coop.sim.mission`) relays payloads it does not open: the core types
below in process, the ROS messages themselves in the world node. With each payload its
driver hands it a *header*, the few facts the engine decides by (sender, sequence number,
step, what sizes it on the wire, what it tells the receiver). One header type per kind of
message; each knows its size, so the channel models charge the same bytes whichever
transport built the header.

Cells are 0-based inside the core (the messages carry the paper's 1-based cells).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Generic, Protocol, TypeVar

from uav_coop import protocol
from uav_coop.planning.dubins import Pose
from uav_coop.planning.pareto import ParetoSolution
from uav_coop.planning.risk import FloatGrid, HostileArea, hazard_grid
from uav_coop.search.kinematics import Cell

# --- search phase -----------------------------------------------------------------------------


@dataclass(frozen=True)
class TeamReport:
    """What a UAV radios at step ``step`` (the core twin of ``uav_coop_msgs/TeamMessage``).

    ``sensed`` holds the cells sensed since the sender's previous report, with the reading
    (the found target's peak index, or ``None``). ``goal``/``plan`` announce the sender's
    last plan (``None``/empty before its first). Cells are 0-based.
    """

    sender: int
    seq: int
    step: int
    cell: Cell
    heading: int
    sensed: tuple[tuple[Cell, int | None], ...]
    goal: Cell | None = None
    plan: tuple[Cell, ...] = ()


def report_size(report: TeamReport) -> int:
    """Bytes the report takes on the radio: its ``TeamMessage``'s serialized size
    (:func:`uav_coop.protocol.team_message_size`)."""
    return protocol.team_message_size(len(report.sensed), len(report.plan))


class Heard(Protocol):
    """What the ground repeater reads of a report: a :class:`TeamReport` in process, the
    ``TeamMessage`` itself in the ROS ground node (repeated as received)."""

    @property
    def sender(self) -> int: ...
    @property
    def seq(self) -> int: ...
    @property
    def step(self) -> int: ...


R = TypeVar("R", bound=Heard)


@dataclass(frozen=True)
class GroundReport(Generic[R]):
    """What the ground station radios at step ``step`` (the core twin of
    ``uav_coop_msgs/GroundReport``): the UAV reports it heard since its previous
    transmission, in the order it heard them. ``sender`` is the station's id (the team
    size); ``cell`` is 0-based."""

    sender: int
    seq: int
    step: int
    cell: Cell
    relayed: tuple[R, ...] = ()


def ground_report_bytes(report: GroundReport[TeamReport]) -> int:
    """Bytes the report takes on the radio (:func:`uav_coop.protocol.ground_report_size`)."""
    return protocol.ground_report_size([(len(r.sensed), len(r.plan)) for r in report.relayed])


@dataclass
class ReceptionStats:
    """Per-sender reception as the receiver sees it, from sequence numbers alone: a
    repeated seq is a duplicate; a seq below the highest seen arrived out of order (a
    delayed message, still news); ``gaps`` counts the seqs below the highest never received
    (so far: a late arrival fills one)."""

    received: int = 0
    duplicates: int = 0
    reordered: int = 0
    max_seq: int = -1
    last_step: int = -1  # sent step of the newest report received
    seen: set[int] = field(default_factory=set)

    @property
    def gaps(self) -> int:
        return self.max_seq + 1 - self.received

    def record(self, seq: int, step: int) -> bool:
        """Count a message with sequence number ``seq`` sent at ``step``; ``False`` for a
        duplicate. ``last_step`` only moves forward: a late message never rolls it back."""
        if seq in self.seen:
            self.duplicates += 1
            return False
        self.seen.add(seq)
        self.received += 1
        if seq < self.max_seq:
            self.reordered += 1  # late, but news
        self.max_seq = max(self.max_seq, seq)
        self.last_step = max(self.last_step, step)
        return True

    def to_dict(self) -> dict[str, Any]:
        return {
            "received": self.received,
            "duplicates": self.duplicates,
            "reordered": self.reordered,
            "gaps": self.gaps,
            "last_step": self.last_step,
        }


# --- transit phase ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Threat:
    """A pop-up threat as a UAV senses and reports it: hazard ``intensity`` (1/cell) at
    ``centre`` (cells, 0-based) falling with ``radius`` (cells), as a hostile area."""

    centre: tuple[float, float]
    intensity: float
    radius: float

    def grid(self, width: int, height: int) -> FloatGrid:
        """Its hazard on the grid, shape (width, height)."""
        return hazard_grid(width, height, [HostileArea(self.centre, self.intensity, self.radius)])


@dataclass(frozen=True)
class TransitReport:
    """What a UAV radios every transit step: its pose at the start of the step (cells,
    radians), whether it has arrived, and the pop-up threat it knows of. seq = step."""

    sender: int
    step: int
    pose: Pose
    arrived: bool
    threat: Threat | None


@dataclass(frozen=True)
class PlanUpdate:
    """A plan of the transit's reference paths after a pop-up threat: revision n, each flying
    UAV's new reference path (cells, 0-based, from the cell its planner last knew it in to its
    goal) and the threats the plan avoids.

    ``broadcast``: news every UAV has at once, with no radio (a mission without a ground
    station: the pop-up threat is known to all when it is detected, and every reference is
    replanned from the true poses); otherwise the ground station's plan, radioed in every
    packet over the lossy links."""

    revision: int
    paths: dict[int, tuple[Cell, ...]]
    threats: tuple[Threat, ...]
    solution: ParetoSolution | None  # the planner's output (None: rebuilt from a message)
    planned_step: int
    broadcast: bool = False


def transit_report_size(report: TransitReport) -> int:
    return protocol.transit_report_size(report.threat is not None)


def plan_shape(update: PlanUpdate) -> protocol.PlanShape:
    """What sizes the plan's radio packet: UAVs in it, their paths' cells, threats."""
    return protocol.PlanShape(len(update.paths), sum(len(p) for p in update.paths.values()), len(update.threats))


def plan_update_size(update: PlanUpdate | None) -> int:
    if update is None:
        return protocol.ground_report_size([])
    return protocol.ground_report_size([], plan_shape(update))


# --- headers: what the engine reads of a payload ----------------------------------------------


@dataclass(frozen=True)
class ReportHeader:
    """A UAV's search-phase report (``TeamMessage``): ``sensed`` are the cells it reports
    sensed (what a receiver learns of the map), ``n_plan`` the cells of its announced plan."""

    sender: int
    seq: int
    step: int
    sensed: tuple[Cell, ...]
    n_plan: int

    @property
    def size_bytes(self) -> int:
        return protocol.team_message_size(len(self.sensed), self.n_plan)


@dataclass(frozen=True)
class TransitHeader:
    """A UAV's transit report (``TransitReport``); seq = step."""

    sender: int
    step: int
    knows_threat: bool

    @property
    def seq(self) -> int:
        return self.step

    @property
    def size_bytes(self) -> int:
        return protocol.transit_report_size(self.knows_threat)


@dataclass(frozen=True)
class PlanRecord:
    """What the mission's record keeps of a plan the station radioed: the paths (0-based
    cells) of ``uav_ids``, in that order, and when and how fast it was planned."""

    revision: int
    planned_step: int
    planning_ms: float
    uav_ids: tuple[int, ...]
    paths: tuple[tuple[Cell, ...], ...]
    n_threats: int

    @property
    def shape(self) -> protocol.PlanShape:
        return protocol.PlanShape(len(self.uav_ids), sum(len(p) for p in self.paths), self.n_threats)


@dataclass(frozen=True)
class GroundHeader:
    """The ground station's report for step ``step`` (``GroundReport``): the UAV reports it
    repeats (search) or the plan it radios (transit; ``None`` before it has one)."""

    seq: int
    step: int
    relayed: tuple[ReportHeader, ...] = ()
    plan: PlanRecord | None = None

    @property
    def size_bytes(self) -> int:
        return protocol.ground_report_size(
            [(len(r.sensed), r.n_plan) for r in self.relayed], None if self.plan is None else self.plan.shape
        )


Header = ReportHeader | TransitHeader | GroundHeader


def report_header(report: TeamReport) -> ReportHeader:
    return ReportHeader(report.sender, report.seq, report.step, tuple(c for c, _ in report.sensed), len(report.plan))


def ground_header(report: GroundReport[TeamReport]) -> GroundHeader:
    return GroundHeader(report.seq, report.step, tuple(report_header(r) for r in report.relayed))


def transit_header(report: TransitReport) -> TransitHeader:
    return TransitHeader(report.sender, report.step, report.threat is not None)


def plan_record(update: PlanUpdate, planning_ms: float) -> PlanRecord:
    ids = tuple(sorted(update.paths))
    return PlanRecord(
        update.revision,
        update.planned_step,
        planning_ms,
        ids,
        tuple(tuple(update.paths[k]) for k in ids),
        len(update.threats),
    )
