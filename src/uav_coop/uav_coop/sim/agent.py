"""One UAV's mind: its own belief, its view of the team, its planner.

An agent knows only the scenario's public information, its own readings, and the team
reports it actually received: never the truth, never another agent's memory. With perfect
communication every agent's belief equals the shared belief of the in-process runner (the
belief's updates commute), so the distributed mission equals the shared one step for step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from uav_coop.protocol import team_message_size
from uav_coop.scenario import PublicInfo
from uav_coop.search.kinematics import Cell
from uav_coop.search.maps import SearchBelief
from uav_coop.search.planners import Plan, TeamView, VehicleState, create_planner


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
    return team_message_size(len(report.sensed), len(report.plan))


@dataclass
class ReceptionStats:
    """Per-teammate reception as the receiver sees it (gaps found by sequence number)."""

    received: int = 0
    duplicates: int = 0
    gaps: int = 0  # messages missing between consecutive received sequence numbers
    last_seq: int = -1
    last_step: int = -1

    def to_dict(self) -> dict[str, Any]:
        return {
            "received": self.received,
            "duplicates": self.duplicates,
            "gaps": self.gaps,
            "last_step": self.last_step,
        }


@dataclass
class Agent:
    """One UAV. Call per step: :meth:`observe` (own reading; returns the report to radio),
    :meth:`receive` for each teammate report that got through, then :meth:`decide`."""

    public: PublicInfo
    vehicle_id: int
    planner_name: str = "mppp"
    planner_options: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        pub = self.public
        if not 0 <= self.vehicle_id < len(pub.vehicles):
            raise ValueError(f"uav_id {self.vehicle_id} is not in the scenario's team of {len(pub.vehicles)}")
        self.planner = create_planner(self.planner_name, pub, **self.planner_options)
        self.belief = SearchBelief(pub.peaks, pub.width, pub.height)
        # Teammates' last known states: at first, their public start states.
        self.team: dict[int, VehicleState] = {
            i: VehicleState(i, v.start, v.heading) for i, v in enumerate(pub.vehicles)
        }
        self.reception: dict[int, ReceptionStats] = {
            i: ReceptionStats() for i in range(len(pub.vehicles)) if i != self.vehicle_id
        }
        self.seq = 0
        self.step = -1
        self.last_plan: Plan | None = None
        self._unsent: list[tuple[Cell, int | None]] = []

    @property
    def state(self) -> VehicleState:
        return self.team[self.vehicle_id]

    def observe(self, step: int, cell: Cell, heading: int, found_peak: int | None) -> TeamReport:
        """Own pose and reading at ``step`` (seed 001 eq. 4–5); returns the team report."""
        self.step = step
        self.team[self.vehicle_id] = VehicleState(self.vehicle_id, cell, heading)
        self.belief.sense(cell, found_peak)
        self._unsent.append((cell, found_peak))
        plan = self.last_plan
        report = TeamReport(
            sender=self.vehicle_id,
            seq=self.seq,
            step=step,
            cell=cell,
            heading=heading,
            sensed=tuple(self._unsent),
            goal=None if plan is None else plan.goal,
            plan=() if plan is None else plan.trajectory,
        )
        self.seq += 1
        self._unsent = []
        return report

    def receive(self, report: TeamReport) -> bool:
        """A teammate's report that got through. Returns ``False`` for a duplicate (same or
        older sequence number), which changes nothing."""
        if report.sender == self.vehicle_id or report.sender not in self.reception:
            raise ValueError(f"UAV {self.vehicle_id} got a report from unknown sender {report.sender}")
        stats = self.reception[report.sender]
        if report.seq <= stats.last_seq:
            stats.duplicates += 1
            return False
        stats.gaps += report.seq - stats.last_seq - 1
        stats.last_seq = report.seq
        stats.received += 1
        if report.step >= stats.last_step:
            stats.last_step = report.step
            self.team[report.sender] = VehicleState(report.sender, report.cell, report.heading)
        for cell, found in report.sensed:
            self.belief.sense(cell, found)
        return True

    def decide(self) -> Plan:
        """Plan the team on this agent's own belief and view (the sequential PPP/MPPP
        negotiation played out locally) and keep this UAV's part."""
        vehicles = tuple(self.team[i] for i in sorted(self.team))
        own = self.planner.plan_for(TeamView(self.step, self.belief, vehicles), self.vehicle_id)
        self.last_plan = own
        return own
