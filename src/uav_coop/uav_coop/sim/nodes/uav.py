"""UAV N's protocol (:mod:`uav_coop.protocol`, steps 1–4), without I/O.

Per step k it takes its Observation (it senses and radios a report), then its RadioDelivery
for k (it applies what the channel let through, in the relay's order, plans once and sends
its command). Topics are not ordered against each other, so a delivery may come before its
own step's observation: it is held (at most :data:`MAX_EARLY`) and taken right after that
observation. Anything further ahead, a repeat, another UAV's message, or a delivery holding
this UAV's own report is refused (counted by its node) and changes nothing.

An ingress mission (``transit:``) flies the transit phase first (the phase switch happens on
the first search observation); its UAV starts once it has its reference path (revision 0 of
the station's plan, :meth:`UavProtocol.reference_plan`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from uav_coop import protocol
from uav_coop.search.kinematics import Cell
from uav_coop.search.planners import Plan
from uav_coop.sim.agent import Agent
from uav_coop.sim.mission import SEARCH, TRANSIT, SearchObservation, TransitObservation
from uav_coop.sim.nodes.effects import INFO, WARNING, Effects
from uav_coop.sim.radio import GroundReport, PlanUpdate, TeamReport, TransitReport
from uav_coop.sim.transit.agent import TransitAgent

#: Deliveries held for a step whose observation has not come yet: one is the protocol's most.
MAX_EARLY = 4
PHASES = (SEARCH, TRANSIT)


@dataclass(frozen=True)
class UavDelivery:
    """A ``RadioDelivery`` as UAV ``receiver`` reads it (its node has converted and checked
    every part): the teammates' reports and the station's in the search, the teammates'
    transit reports, the broadcast replan (``news``, no station) and the station's plans in
    the transit."""

    step: int
    phase: str
    receiver: int
    reports: tuple[TeamReport, ...] = ()
    grounds: tuple[GroundReport[TeamReport], ...] = ()
    transit_reports: tuple[TransitReport, ...] = ()
    news: tuple[PlanUpdate, ...] = ()
    plans: tuple[PlanUpdate, ...] = ()


@dataclass(frozen=True)
class SearchCommand:
    """UAV ``uav``'s control for search step ``step``: its plan (the wanted heading first)."""

    uav: int
    step: int
    plan: Plan


@dataclass(frozen=True)
class TransitCommand:
    """UAV ``uav``'s control for transit step ``step``: its turn (rad) and the plan revision
    it flies."""

    uav: int
    step: int
    turn: float
    revision: int


def delivery_for(
    step: int, phase: str, receiver: int, payloads: Sequence[Any], news: PlanUpdate | None = None
) -> UavDelivery:
    """The :class:`UavDelivery` of the core payloads the relay handed ``receiver`` (in process)."""
    return UavDelivery(
        step,
        phase,
        receiver,
        reports=tuple(p for p in payloads if isinstance(p, TeamReport)),
        grounds=tuple(p for p in payloads if isinstance(p, GroundReport)),
        transit_reports=tuple(p for p in payloads if isinstance(p, TransitReport)),
        news=() if news is None else (news,),
        plans=tuple(p for p in payloads if isinstance(p, PlanUpdate)),
    )


class UavProtocol:
    """One UAV: ``agent`` searches; ``transit(path)``, if given, builds the agent that flies
    the transit on the reference path it is given (an ingress mission); ``transit_agent``
    is that agent already built (the in-process team, whose paths are known at once)."""

    def __init__(
        self,
        uav_id: int,
        agent: Agent,
        transit: Callable[[tuple[Cell, ...]], TransitAgent] | None = None,
        transit_agent: TransitAgent | None = None,
    ) -> None:
        self.uav_id = uav_id
        self.agent = agent
        self._make_transit = transit
        self.transit_agent = transit_agent
        ingress = transit is not None or transit_agent is not None
        self.phase = TRANSIT if ingress else SEARCH
        self.current_step = -1
        self.planned_step = -1
        self.early: list[UavDelivery] = []
        self.finished = False
        self.observation_topic = protocol.observation_topic(uav_id)
        self.radio_in_topic = protocol.radio_in_topic(uav_id)
        self.radio_out_topic = protocol.radio_out_topic(uav_id)
        self.transit_out_topic = protocol.transit_out_topic(uav_id)
        self.command_topic = protocol.command_topic(uav_id)
        self.curve_topic = protocol.reference_curve_topic(uav_id)

    @property
    def revision(self) -> int:
        """The revision of the transit plan it flies (0: the offline plan, or no transit)."""
        return 0 if self.transit_agent is None else self.transit_agent.revision

    # --- events -----------------------------------------------------------------------------
    def reference_plan(self, update: PlanUpdate) -> Effects:
        """The station's plan before take-off (revision 0; a later one comes over the radio)."""
        out = Effects()
        if self.transit_agent is not None or update.revision != 0 or self._make_transit is None:
            return out
        path = update.paths.get(self.uav_id)
        if path is None:
            out.refuse(protocol.REFERENCE_PLAN_TOPIC, f"ReferencePlan: no path for UAV {self.uav_id}")
            return out
        self.transit_agent = self._make_transit(path)
        out.send(self.curve_topic, self.transit_agent.flyer.reference.points)
        out.say(INFO, f"reference path loaded ({len(path)} cells); ready for take-off")
        return out

    def observation(self, obs: SearchObservation | TransitObservation) -> Effects:
        out = Effects()
        if obs.uav != self.uav_id:
            out.refuse(self.observation_topic, f"Observation.uav_id: {obs.uav} on UAV {self.uav_id}'s topic")
            return out
        if isinstance(obs, TransitObservation):
            return self._transit_observation(obs, out)
        if self.phase != SEARCH:  # the ingress is over: the search begins
            self.phase = SEARCH
            self.current_step = -1
            self.planned_step = -1
            self.early = [d for d in self.early if d.phase == SEARCH]
        if obs.over:
            self.finished = True
            return out
        if obs.step <= self.current_step:
            return out  # a repeat
        self.current_step = obs.step
        out.send(self.radio_out_topic, self.agent.observe(obs.step, obs.cell, obs.heading, obs.found_peak))
        return self._take_early(out)

    def delivery(self, d: UavDelivery) -> Effects:
        out = Effects()
        self._deliver(d, out)
        return out

    # --- internals -----------------------------------------------------------------------------
    def _transit_observation(self, obs: TransitObservation, out: Effects) -> Effects:
        if obs.over:
            out.say(WARNING, f"did not reach the ingress point by step {obs.step}: out of the mission")
            self.finished = True
            return out
        if self.transit_agent is None or self.phase != TRANSIT or obs.step <= self.current_step:
            return out  # a repeat (or a search UAV: no transit agent)
        self.current_step = obs.step
        report = self.transit_agent.observe(obs.step, obs.pose, obs.arrived, obs.threat)
        out.send(self.transit_out_topic, report)
        return self._take_early(out)

    def _take_early(self, out: Effects) -> Effects:
        early, self.early = self.early, []
        for d in early:
            self._deliver(d, out)
        return out

    def _hold(self, d: UavDelivery, out: Effects) -> None:
        if len(self.early) >= MAX_EARLY:
            out.refuse(self.radio_in_topic, "RadioDelivery: too many deliveries ahead of their steps")
            return
        self.early.append(d)

    def _deliver(self, d: UavDelivery, out: Effects) -> None:
        if d.receiver != self.uav_id:
            out.refuse(self.radio_in_topic, f"RadioDelivery.receiver: {d.receiver} on UAV {self.uav_id}'s topic")
            return
        # A delivery may overtake its own step's observation, never more: anything further
        # ahead, or beyond the mission, is refused.
        if not 0 <= d.step <= self.current_step + 1 or d.phase not in PHASES:
            out.refuse(
                self.radio_in_topic, f"RadioDelivery.step: {d.step} (phase {d.phase}) at step {self.current_step}"
            )
            return
        if d.phase != self.phase:
            if d.phase == SEARCH:
                self._hold(d, out)  # the search's first delivery before its first observation
            return
        if d.step > self.current_step:
            self._hold(d, out)
            return
        if d.phase == TRANSIT:
            self._transit_delivery(d, out)
            return
        if any(r.sender == self.uav_id for r in d.reports):  # the relay never returns one's own
            out.refuse(self.radio_in_topic, f"RadioDelivery.messages: a report from UAV {self.uav_id} itself")
            return
        # A late delivery still informs the belief. The relay's order: sent step, then sender
        # (the ground station, id N, after the UAVs).
        arrivals: list[tuple[int, int, int, TeamReport | GroundReport[TeamReport]]] = [
            (r.step, r.sender, k, r) for k, r in enumerate(d.reports)
        ]
        arrivals += [(g.step, g.sender, k, g) for k, g in enumerate(d.grounds)]
        for _, _, _, radio in sorted(arrivals, key=lambda a: a[:3]):
            if isinstance(radio, TeamReport):
                self.agent.receive(radio)
            else:
                self.agent.receive_ground(radio)
        if d.step == self.current_step and self.planned_step < d.step:
            self.planned_step = d.step  # plan once per step
            out.send(self.command_topic, SearchCommand(self.uav_id, d.step, self.agent.decide()))

    def _transit_delivery(self, d: UavDelivery, out: Effects) -> None:
        agent = self.transit_agent
        if agent is None:
            return
        for report in d.transit_reports:
            agent.receive(report)
        for update in d.news:  # no station: the replan every UAV has at once
            agent.receive_plan(update, d.step)
            out.send(self.curve_topic, agent.flyer.reference.points)
            out.say(INFO, f"step {d.step}: the pop-up threat is known to all; flying the replan")
        for update in d.plans:
            before = agent.revision
            agent.receive_plan(update, d.step)
            if agent.revision != before:
                out.send(self.curve_topic, agent.flyer.reference.points)
                out.say(
                    INFO,
                    f"step {d.step}: took the station's plan revision {agent.revision} "
                    f"(planned at step {update.planned_step})",
                )
        if d.step == self.current_step and self.planned_step < d.step:
            self.planned_step = d.step
            out.send(self.command_topic, TransitCommand(self.uav_id, d.step, agent.decide(), agent.revision))
