"""The ground station's protocol, without I/O.

Repeater (scenario ``ground:``): on the world's delivery for search step k (the UAV reports
its uplinks let through) it answers at once with its report for step k + 1, which repeats
them. Transit planner (``transit:`` with ``ground:``): on its delivery for transit step k it
takes the UAVs' transit reports in the order heard (the first one of a pop-up threat
replans) and answers with its packet for step k + 1, carrying the newest plan. A repeat of
a step it answered changes nothing.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from uav_coop import protocol
from uav_coop.model import Scenario
from uav_coop.planning.pareto import ParetoConfig
from uav_coop.search.kinematics import Cell
from uav_coop.sim.ground import GroundStation
from uav_coop.sim.mission import SEARCH, TRANSIT
from uav_coop.sim.nodes.effects import INFO, Effects
from uav_coop.sim.radio import GroundHeader, PlanUpdate, TeamReport, TransitReport, plan_record
from uav_coop.sim.transit.station import TransitStation


@dataclass(frozen=True)
class StationDelivery:
    """A ``RadioDelivery`` as the station reads it: the UAV reports of the search (as its
    node got them: it repeats them as received) or the transit reports of the transit."""

    step: int
    phase: str
    receiver: int
    reports: tuple[Any, ...] = ()
    transit_reports: tuple[TransitReport, ...] = ()


@dataclass(frozen=True)
class TransitPacket:
    """What the station radios in the transit at step ``step`` (its seq is the step: one
    packet per step): its cell and the newest plan, if it has replanned."""

    sender: int
    step: int
    cell: Cell
    plan: PlanUpdate | None
    planning_ms: float

    @property
    def header(self) -> GroundHeader:
        record = None if self.plan is None else plan_record(self.plan, self.planning_ms)
        return GroundHeader(self.step, self.step, plan=record)


@dataclass(frozen=True)
class Replan:
    """A replan around a reported threat (published on the reference plan topic)."""

    update: PlanUpdate
    planning_ms: float


def station_delivery_for(step: int, phase: str, receiver: int, payloads: Sequence[Any]) -> StationDelivery:
    """The :class:`StationDelivery` of the core payloads the relay handed the station."""
    if phase == TRANSIT:
        return StationDelivery(
            step, phase, receiver, transit_reports=tuple(p for p in payloads if isinstance(p, TransitReport))
        )
    return StationDelivery(step, phase, receiver, reports=tuple(p for p in payloads if isinstance(p, TeamReport)))


class StationProtocol:
    """The station ``station_id`` at ``cell``: ``repeater`` repeats in the search (``None``:
    the scenario has no ``ground:``); ``planner`` replans the transit (``None``: no
    transit, or no station radio in it); ``max_step`` bounds the steps it accepts."""

    def __init__(
        self,
        station_id: int,
        cell: Cell,
        repeater: GroundStation[Any] | None,
        planner: TransitStation | None,
        *,
        ingress: bool,
        max_step: int,
    ) -> None:
        self.station_id = station_id
        self.cell = cell
        self.repeater = repeater
        self.planner = planner
        self.max_step = max_step
        self.phase = TRANSIT if ingress else SEARCH
        self.last_step = -1
        self.plan: PlanUpdate | None = None
        self.planning_ms = 0.0

    def delivery(self, d: StationDelivery) -> Effects:
        out = Effects()
        if d.receiver != self.station_id or not 0 <= d.step <= self.max_step:
            out.refuse(protocol.GROUND_RADIO_IN_TOPIC, f"RadioDelivery: receiver {d.receiver}, step {d.step}")
            return out
        if d.phase == TRANSIT:
            if self.phase == TRANSIT and self.planner is not None:
                self._transit_delivery(d, out)
            return out
        if self.repeater is None:
            return out
        if self.phase != SEARCH:  # the ingress is over: the repeater's turn
            self.phase = SEARCH
            self.last_step = -1
        if d.step <= self.last_step:
            return out  # a repeat
        self.last_step = d.step
        for report in d.reports:
            self.repeater.receive(report)
        out.send(protocol.GROUND_RADIO_OUT_TOPIC, self.repeater.transmit(d.step + 1))
        return out

    def summary(self) -> str:
        """What it did, for the log at the mission's end."""
        if self.repeater is None:
            return "no repeater"
        heard = sum(s.received for s in self.repeater.reception.values())
        return f"heard {heard} UAV reports, repeated {self.repeater.repeated}"

    def _transit_delivery(self, d: StationDelivery, out: Effects) -> None:
        planner = self.planner
        assert planner is not None
        if d.step <= self.last_step:
            return  # a repeat
        self.last_step = d.step
        for report in d.transit_reports:  # in the order heard: the first threat report replans
            update = planner.receive(report, d.step)
            if update is not None:
                self.plan, self.planning_ms = update, planner.replan_ms
                out.send(protocol.REFERENCE_PLAN_TOPIC, Replan(update, planner.replan_ms))
                threat = update.threats[0]
                out.say(
                    INFO,
                    f"step {update.planned_step}: pop-up threat reported at ({threat.centre[0] + 1:g}, "
                    f"{threat.centre[1] + 1:g}); replanned {len(update.paths)} UAVs in {planner.replan_ms:.1f} ms "
                    f"(revision {update.revision}), radioing it in every packet",
                )
        nxt = d.step + 1
        out.send(
            protocol.GROUND_RADIO_OUT_TOPIC, TransitPacket(self.station_id, nxt, self.cell, self.plan, self.planning_ms)
        )


def station_for(
    scenario: Scenario, max_step: int, transit: bool | None = None, pareto: ParetoConfig | None = None
) -> StationProtocol | None:
    """The station of ``scenario`` (``None``: it has no ``ground:``): its repeater, and its
    transit replanner (with ``pareto``) when the transit is flown (``transit``; default:
    whenever the scenario has a ``transit:``)."""
    ground = scenario.ground
    if ground is None:
        return None
    ingress = scenario.transit is not None if transit is None else transit
    n = len(scenario.public.vehicles)
    station_id = protocol.ground_id(n)
    repeater: GroundStation[Any] = GroundStation(station_id, ground.cell, n, ground.repeat)
    planner = TransitStation(scenario, pareto or ParetoConfig()) if ingress else None
    return StationProtocol(station_id, ground.cell, repeater, planner, ingress=ingress, max_step=max_step)
