"""The planner interface and registry (seed 001's planners and yours plug in here).

:mod:`uav_coop.search.planners` re-exports every name; import from there. This module exists
so that planners defined in their own modules (:mod:`uav_coop.search.horizon`) can import the
interface without importing the built-in planners, which import them to register them.
"""

from __future__ import annotations

import importlib
import inspect
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Any

from uav_coop.model import PublicInfo
from uav_coop.search.kinematics import Cell, straight_path
from uav_coop.search.maps import SearchBelief


@dataclass(frozen=True)
class VehicleState:
    vehicle_id: int
    cell: Cell  # 0-based
    heading: int  # 0..7, 45° units


@dataclass(frozen=True)
class TeamView:
    """What a planner may use at step ``k``: a belief and the team's states."""

    step: int
    belief: SearchBelief
    vehicles: tuple[VehicleState, ...]


@dataclass(frozen=True)
class Plan:
    """One vehicle's decision at one step.

    ``wanted_heading`` is the control ``u^i(k)`` of seed 001 eq. 8 before saturation (the
    world saturates it, eq. 1); ``trajectory`` is the planned cells after the current one
    (the quantised straight path from ``start`` to ``goal``, computed when first asked for);
    ``behaviour`` names the merit function used: ``C`` (converge on Mp), ``Cj`` (converge on
    the expanded prior Mp^j), ``DS`` (D), ``DSj`` (expanded D^j), ``ES`` (exhaustive sweep),
    ``RH`` (the ``horizon`` planner's receding-horizon path).
    """

    vehicle_id: int
    behaviour: str
    goal: Cell
    wanted_heading: int
    start: VehicleState
    grid: tuple[int, int]  # (W, H)
    claimed_peak: int | None = None
    #: Cells planned after ``goal`` (ES: the rest of the sweep), appended to the trajectory.
    then: tuple[Cell, ...] = ()

    @cached_property
    def trajectory(self) -> tuple[Cell, ...]:
        if self.goal == self.start.cell:
            return self.then
        path = straight_path(self.start.cell, self.start.heading, self.goal, *self.grid)
        return tuple(c for c, _ in path) + self.then


class Planner(ABC):
    """Interface of every search planner. Subclasses set ``name`` and implement ``plan``."""

    name: str = ""
    #: Modules the planner imports only when it plans (SciPy's parts cost a process that never
    #: plans, a world or a scenario check, up to a second to import). :func:`create_planner`
    #: imports them as it builds the planner, so that a node's first step pays no import.
    USES: tuple[str, ...] = ()

    def __init__(self, public: PublicInfo) -> None:
        self.public = public

    @abstractmethod
    def plan(self, view: TeamView) -> list[Plan]:
        """Plans for every vehicle of ``view`` (any order; one per vehicle).

        Called once per step, in step order: a planner may keep state between calls.
        """

    #: Whether :meth:`plan` is a function of its ``TeamView`` alone (no state kept between
    #: calls, no random draw): agents in one process whose views are equal may then share
    #: one negotiation (:class:`SharedNegotiation`) instead of each replaying it. Read from
    #: the planner's own class only: a subclass that keeps state is not taken for stateless.
    stateless: bool = False

    def plan_for(self, view: TeamView, vehicle_id: int) -> Plan:
        """Only ``vehicle_id``'s plan, as :meth:`plan` would make it: what one UAV process
        needs. Planners may override it to skip work; by default it filters :meth:`plan`."""
        return next(p for p in self.plan(view) if p.vehicle_id == vehicle_id)

    def plans_until(self, view: TeamView, vehicle_id: int) -> list[Plan]:
        """Plans of :meth:`plan`, at least up to ``vehicle_id``'s (each as :meth:`plan`
        would make it); a sequential negotiation may stop there. Default: all of them."""
        return self.plan(view)


#: What a stateless planner's team plan depends on: the step, the team's states and every
#: array of the belief a planner reads (the peaks are the mission's, fixed).
_Inputs = tuple[int, tuple[VehicleState, ...], bytes, bytes, bytes, bytes]


class SharedNegotiation:
    """In one process, agents whose inputs to the team negotiation are identical share it
    instead of each replaying it: with perfect links every agent plays the same sequential
    negotiation, m times per step. Plans are the same as each agent's own (a stateless
    planner's team plan is a function of the view), so the mission is the same. The first
    agent of a view stops its negotiation at its own vehicle (as alone); the second to ask
    for a vehicle not yet planned runs the whole negotiation once, for the others to share.

    For agents whose planners share one name and options (``LocalTeam`` and ``agents_node``
    build them so); a planner that is not :attr:`Planner.stateless` plans alone. Nothing is
    shared across processes: UAV nodes packed into one process share as agents do here, and
    a process per UAV plans wholly alone."""

    def __init__(self) -> None:
        self._step: int | None = None
        self._plans: dict[_Inputs, list[Plan]] = {}
        self.shared = 0  # plans taken from another agent's negotiation

    def plan_for(self, planner: Planner, view: TeamView, vehicle_id: int) -> Plan:
        if not vars(type(planner)).get("stateless", False):
            return planner.plan_for(view, vehicle_id)
        if view.step != self._step:
            self._step, self._plans = view.step, {}
        b = view.belief
        key = (
            view.step,
            view.vehicles,
            b.cleared.tobytes(),
            b.visited.tobytes(),
            b.sensed.tobytes(),
            b.found.tobytes(),
        )
        plans = self._plans.get(key)
        if plans is not None:
            mine = next((p for p in plans if p.vehicle_id == vehicle_id), None)
            if mine is not None:
                self.shared += 1
                return mine
            plans = self._plans[key] = planner.plan(view)
        else:
            plans = self._plans[key] = planner.plans_until(view, vehicle_id)
        return next(p for p in plans if p.vehicle_id == vehicle_id)


PlannerFactory = Callable[..., Planner]
_REGISTRY: dict[str, PlannerFactory] = {}


class PlannerOptionError(ValueError):
    """A planner option that the planner does not accept."""


def register_planner(name: str) -> Callable[[PlannerFactory], PlannerFactory]:
    """Decorator: make ``factory(public, **options)`` available as planner ``name``."""

    def decorate(factory: PlannerFactory) -> PlannerFactory:
        key = name.lower()
        if key in _REGISTRY and _REGISTRY[key] is not factory:
            raise ValueError(f"planner {name!r} is already registered")
        _REGISTRY[key] = factory
        return factory

    return decorate


def available_planners() -> list[str]:
    return sorted(_REGISTRY)


def planner_description(name: str) -> str:
    """The first line of planner ``name``'s docstring ('' if it has none). Raises
    ``KeyError`` for an unknown name."""
    try:
        factory = _REGISTRY[name.lower()]
    except KeyError:
        raise KeyError(f"unknown planner {name!r} (available: {', '.join(available_planners())})") from None
    lines = (factory.__doc__ or "").strip().splitlines()
    return lines[0] if lines else ""


def create_planner(name: str, public: PublicInfo, **options: Any) -> Planner:
    """Build planner ``name``. Raises ``KeyError`` for an unknown name and
    :class:`PlannerOptionError` for an option the planner does not take."""
    try:
        factory = _REGISTRY[name.lower()]
    except KeyError:
        raise KeyError(f"unknown planner {name!r} (available: {', '.join(available_planners())})") from None
    valid = planner_options(name)  # a planner's own checks name bad values; this names bad keys
    if valid is not None:
        unknown = sorted(set(options) - set(valid))
        if unknown:
            takes = ", ".join(valid) if valid else "none"
            raise PlannerOptionError(
                f"planner {name!r}: unknown option {', '.join(map(repr, unknown))} (valid: {takes})"
            )
    for module in getattr(factory, "USES", ()):
        importlib.import_module(module)
    try:
        return factory(public, **options)
    except TypeError as exc:
        raise PlannerOptionError(f"planner {name!r}: {exc}") from None


def planner_options(name: str) -> tuple[str, ...] | None:
    """The keyword options planner ``name`` takes (from its signature, after the public info);
    ``None`` when it takes any (``**kwargs``). Raises ``KeyError`` for an unknown name."""
    try:
        factory = _REGISTRY[name.lower()]
    except KeyError:
        raise KeyError(f"unknown planner {name!r} (available: {', '.join(available_planners())})") from None
    params = list(inspect.signature(factory).parameters.values())[1:]
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return None
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return tuple(p.name for p in params if p.kind in kinds)
