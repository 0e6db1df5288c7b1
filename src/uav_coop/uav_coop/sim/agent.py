"""One UAV's mind: its own belief, its view of the team, its planner.

An agent knows only the scenario's public information, its own readings, and the team
reports it actually received: never the truth, never another agent's memory. With perfect
communication every agent's belief equals the shared belief of the in-process runner (the
belief's updates commute), so the distributed mission equals the shared one step for step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from uav_coop.comms.markov import FuzzyMarkovPredictor, IntervalStates, UpdateTimePredictor
from uav_coop.estimation.teammates import TeammateEstimator, TeammateModel
from uav_coop.model import PublicInfo
from uav_coop.search.kinematics import Cell
from uav_coop.search.maps import SearchBelief
from uav_coop.search.planner_api import SharedNegotiation
from uav_coop.search.planners import Plan, TeamView, VehicleState, create_planner
from uav_coop.sim.radio import GroundReport, ReceptionStats, TeamReport


@dataclass(frozen=True)
class TeammateView:
    """What one UAV knows and predicts of one teammate (or of the ground station's link,
    ``policy == "ground"``) at its current step (for inspection)."""

    teammate: int
    policy: str
    last_update_step: int  # -1: never heard
    last_report_step: int
    predicted_state: int
    predicted_interval: float
    markov_order: int
    state_probabilities: tuple[float, ...]
    planned: VehicleState  # where this UAV plans it now
    reception: ReceptionStats


@dataclass
class Agent:
    """One UAV. Call per step: :meth:`observe` (own reading; returns the report to radio),
    :meth:`receive` for each teammate report that got through, then :meth:`decide`."""

    public: PublicInfo
    vehicle_id: int
    planner_name: str = "mppp"
    planner_options: dict[str, Any] = field(default_factory=dict)
    teammates: TeammateModel = field(default_factory=TeammateModel)
    #: Radio redundancy: each report repeats this UAV's readings of its last ``resend_window``
    #: steps (0: only those since its previous report), so a loss burst shorter than the
    #: window costs no readings. Larger messages: bandwidth and path-loss models charge them.
    resend_window: int = 0
    #: The ground station's cell, if the scenario has one (radio id: the team size). Its
    #: repeats reach this UAV through :meth:`receive_ground`.
    ground_cell: Cell | None = None
    #: In process only (``LocalTeam``): the team's negotiations, shared by agents whose views
    #: are equal. ``None``: this agent plans alone, as a UAV node does.
    negotiation: SharedNegotiation | None = None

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
        states = IntervalStates(self.teammates.thresholds)
        self.predictors: dict[int, UpdateTimePredictor] = {
            i: UpdateTimePredictor(FuzzyMarkovPredictor(states, self.teammates.max_order, self.teammates.order))
            for i in self.reception
        }
        # The ground link has its own reception and update-time predictor (seed 000: one per
        # link); its news is the station's transmission, whatever it repeats.
        self.ground_id: int | None = None if self.ground_cell is None else len(pub.vehicles)
        self.ground_reception = ReceptionStats()
        self.ground_predictor = UpdateTimePredictor(
            FuzzyMarkovPredictor(states, self.teammates.max_order, self.teammates.order)
        )
        self.estimators: dict[int, TeammateEstimator] = {}
        if self.teammates.policy == "olfo":
            self.estimators = {
                i: TeammateEstimator(
                    pub.vehicles[i].start, pub.vehicles[i].heading, pub.width, pub.height, self.teammates.estimator
                )
                for i in self.reception
            }
        self.seq = 0
        self.step = -1
        self.last_plan: Plan | None = None
        if self.resend_window < 0:
            raise ValueError(f"resend_window must be at least 0, got {self.resend_window}")
        self._unsent: list[tuple[Cell, int | None]] = []
        self._recent: list[tuple[Cell, int | None]] = []  # the last resend_window readings

    @property
    def state(self) -> VehicleState:
        return self.team[self.vehicle_id]

    def observe(self, step: int, cell: Cell, heading: int, found_peak: int | None) -> TeamReport:
        """Own pose and reading at ``step`` (seed 001 eq. 4–5); returns the team report."""
        self.step = step
        self.team[self.vehicle_id] = VehicleState(self.vehicle_id, cell, heading)
        self.belief.sense(cell, found_peak)
        self._unsent.append((cell, found_peak))
        if self.resend_window:
            self._recent = [*self._recent, (cell, found_peak)][-self.resend_window :]
        plan = self.last_plan
        report = TeamReport(
            sender=self.vehicle_id,
            seq=self.seq,
            step=step,
            cell=cell,
            heading=heading,
            sensed=tuple(self._unsent if self.resend_window == 0 else self._recent),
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
        newest = report.step >= stats.last_step  # a late report never rolls the teammate back
        if not stats.record(report.seq, report.step):
            return False
        if newest:
            self.team[report.sender] = VehicleState(report.sender, report.cell, report.heading)
        for cell, found in report.sensed:
            self.belief.sense(cell, found)
        self._heard(report)
        return True

    def receive_ground(self, report: GroundReport[TeamReport]) -> int:
        """A ground station transmission that got through: each teammate report it repeats
        is received as if direct (a copy already heard directly counts as a duplicate; this
        UAV's own reports are skipped). Returns how many repeats were news."""
        if self.ground_id is None or report.sender != self.ground_id:
            raise ValueError(f"UAV {self.vehicle_id} got a ground report from unknown sender {report.sender}")
        if not self.ground_reception.record(report.seq, report.step):
            return 0
        self.ground_predictor.heard(self.step)
        return sum(1 for r in report.relayed if r.sender != self.vehicle_id and self.receive(r))

    def _heard(self, report: TeamReport) -> None:
        self.predictors[report.sender].heard(self.step)  # news arrived now, whatever its age
        if report.sender in self.estimators:
            self.estimators[report.sender].update(report.step, report.cell, report.heading, report.plan)

    def planning_view(self) -> TeamView:
        """The team and belief this UAV plans on at its current step: the last received
        states (naive), or with stale teammates predicted (OLFO, :class:`TeammateModel`)."""
        vehicles = []
        predicted_sites: list[Cell] = []
        for i in sorted(self.team):
            stats = self.reception.get(i)
            if stats is None or i not in self.estimators or stats.last_step >= self.step:
                vehicles.append(self.team[i])
                continue
            estimator = self.estimators[i]
            cell, heading = estimator.predict(self.step)
            vehicles.append(VehicleState(i, cell, heading))
            if self.teammates.predicted_sites:
                # Cells it covers from its last report until the next update is due (eq. 16's
                # worst case), as far as its announced plan (and a short extrapolation) reach.
                last = max(stats.last_step, 0)
                due = last + math.ceil(self.predictors[i].horizon(self.step))
                reach = last + len(estimator.plan) + estimator.max_extrapolation
                predicted_sites += estimator.path(last + 1, min(max(self.step, due), reach))
        belief = self.belief
        if predicted_sites:
            belief = self.belief.copy()
            belief.assume_visited(predicted_sites)
        return TeamView(self.step, belief, tuple(vehicles))

    def teammate_views(self) -> list[TeammateView]:
        view = {v.vehicle_id: v for v in self.planning_view().vehicles}
        out = []
        for i, stats in sorted(self.reception.items()):
            predictor = self.predictors[i]
            prediction = predictor.predictor.predict()
            out.append(
                TeammateView(
                    teammate=i,
                    policy=self.teammates.policy,
                    last_update_step=-1 if predictor.last_update is None else predictor.last_update,
                    last_report_step=stats.last_step,
                    predicted_state=prediction.state,
                    predicted_interval=prediction.horizon,
                    markov_order=prediction.order,
                    state_probabilities=prediction.probabilities,
                    planned=view[i],
                    reception=stats,
                )
            )
        if self.ground_id is not None and self.ground_cell is not None:
            prediction = self.ground_predictor.predictor.predict()
            last = self.ground_predictor.last_update
            out.append(
                TeammateView(
                    teammate=self.ground_id,
                    policy="ground",
                    last_update_step=-1 if last is None else last,
                    last_report_step=self.ground_reception.last_step,
                    predicted_state=prediction.state,
                    predicted_interval=prediction.horizon,
                    markov_order=prediction.order,
                    state_probabilities=prediction.probabilities,
                    planned=VehicleState(self.ground_id, self.ground_cell, 0),
                    reception=self.ground_reception,
                )
            )
        return out

    def decide(self) -> Plan:
        """Plan the team on this agent's own belief and view (the sequential PPP/MPPP
        negotiation played out locally) and keep this UAV's part."""
        view = self.planning_view()
        if self.negotiation is None:
            own = self.planner.plan_for(view, self.vehicle_id)
        else:
            own = self.negotiation.plan_for(self.planner, view, self.vehicle_id)
        self.last_plan = own
        return own
