"""Search planners behind one interface: exhaustive search (ES), PPP and MPPP (seed 001).

A planner is built from the scenario's :class:`~uav_coop.model.PublicInfo` only (it
never sees the truth) and is asked once per step for the whole team's plans given a
:class:`TeamView`: the belief it plans on and the vehicles' states. PPP and MPPP are
*sequential* (seed 001 §3): vehicle ``i``'s merit function depends on the plans of
vehicles ``1..i-1``, so one call returns every vehicle's plan, in merit order. A vehicle
running alone (one process per UAV) calls the same function on its own belief and keeps
its own plan; with perfect communication every vehicle computes the same team plan.

Register your own planner with :func:`register_planner`; ``uavcoop run --planner NAME``
and the scenario's ``planner`` field then accept it.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

import uav_coop.search.guard
import uav_coop.search.horizon  # noqa: F401  (registers the horizon planner)
from uav_coop.model import PublicInfo
from uav_coop.search import compiled
from uav_coop.search.kinematics import Cell, quantize_heading
from uav_coop.search.maps import FloatGrid, SearchBelief, maxima, nearest_of
from uav_coop.search.planner_api import (
    Plan,
    Planner,
    PlannerFactory,
    PlannerOptionError,
    TeamView,
    VehicleState,
    available_planners,
    create_planner,
    planner_description,
    planner_options,
    register_planner,
)

__all__ = [
    "ExhaustivePlanner",
    "MPPPPlanner",
    "PPPPlanner",
    "Plan",
    "Planner",
    "PlannerFactory",
    "PlannerOptionError",
    "SequentialMeritPlanner",
    "TeamView",
    "VehicleState",
    "available_planners",
    "create_planner",
    "es_blocks",
    "es_horizon",
    "plan_toward",
    "planner_description",
    "planner_options",
    "register_planner",
    "serpentine",
]


# --- control law ---------------------------------------------------------------------------
def plan_toward(
    vehicle: VehicleState,
    goal: Cell,
    width: int,
    height: int,
    behaviour: str,
    claimed_peak: int | None = None,
    then: tuple[Cell, ...] = (),
) -> Plan:
    """Seed 001 eq. 7–9 for a chosen maximum ``goal``: the quantised bearing (its planned
    path is :attr:`Plan.trajectory`). On the goal cell itself the vehicle holds its heading."""
    if goal == vehicle.cell:
        wanted = vehicle.heading
    else:
        wanted = quantize_heading(goal[0] - vehicle.cell[0], goal[1] - vehicle.cell[1])
    return Plan(vehicle.vehicle_id, behaviour, goal, wanted, vehicle, (width, height), claimed_peak, then)


def _chebyshev(a: Cell, b: Cell) -> int:
    return max(abs(a[0] - b[0]), abs(a[1] - b[1]))


def _nearest_vehicle(
    candidates: NDArray[np.intp], shape: tuple[int, int], vehicles: Sequence[VehicleState]
) -> tuple[Cell, VehicleState]:
    """The ``"nearest"`` assignment: each vehicle's nearest maximum (:func:`nearest_of`),
    then the vehicle fewest Chebyshev steps from its own; ties go to the earlier vehicle
    (``vehicles`` is in id order). Vectorised: it runs m²/2 times per team plan."""
    xs, ys = np.divmod(candidates, shape[1])
    px = np.array([v.cell[0] for v in vehicles])
    py = np.array([v.cell[1] for v in vehicles])
    best = np.argmin((xs[None, :] - px[:, None]) ** 2 + (ys[None, :] - py[:, None]) ** 2, axis=1)
    gx, gy = xs[best], ys[best]
    j = int(np.argmin(np.maximum(np.abs(gx - px), np.abs(gy - py))))  # first on ties
    return (int(gx[j]), int(gy[j])), vehicles[j]


class SequentialMeritPlanner(Planner):
    """PPP-family planners: vehicle ``i`` heads for the maximum of ``merit^i``, built in
    sequence from the plans of vehicles ``1..i-1`` (seed 001 §3–4).

    ``assignment`` decides which vehicle takes merit function ``i``. ``"fixed"``:
    vehicles in id order, as the paper's notation reads. ``"nearest"``: greedily, the
    not-yet-assigned vehicle nearest (Chebyshev steps) to the maximum of ``merit^i`` (the
    default: it reproduces the paper's Figure 5 step counts, see docs/seed001.md); ties
    go to the lower id. The paper says the assignment makes no difference as long as it is
    sequential; both are offered so that users can measure that.
    """

    # The distance functions (seed 001 eq. 10): NumPy below compiled.MIN_CELLS, numba above.
    USES: tuple[str, ...] = ()

    def __init__(self, public: PublicInfo, assignment: str = "nearest") -> None:
        super().__init__(public)
        self._expansion: _ExpandedDistance | None = None
        if assignment not in ("fixed", "nearest"):
            raise PlannerOptionError(f"assignment must be 'fixed' or 'nearest', got {assignment!r}")
        self.assignment = assignment

    @abstractmethod
    def merit(self, index: int, belief: SearchBelief, plans: Sequence[Plan]) -> tuple[str, FloatGrid]:
        """``(behaviour, merit^index)`` for the ``index``-th vehicle (0-based) given the
        plans already made this step."""

    def claim(self, behaviour: str, belief: SearchBelief, goal: Cell, plans: Sequence[Plan]) -> int | None:
        return None

    def _expanded(self, belief: SearchBelief, plans: Sequence[Plan]) -> FloatGrid:
        """The expanded ``D^i`` over the trajectories of ``plans``: built on the previous
        call's grid when that one covered a prefix of these very plans (as within one team
        plan), from ``D`` otherwise. The grid is reused by the next call: do not keep it."""
        if self._expansion is None or not self._expansion.extends(belief, plans):
            self._expansion = _ExpandedDistance(belief)
        return self._expansion.with_plans(plans)

    def plan(self, view: TeamView) -> list[Plan]:
        return self._negotiate(view, None)

    def plan_for(self, view: TeamView, vehicle_id: int) -> Plan:
        """The negotiation stops once ``vehicle_id`` has its merit function: later merits
        depend on its plan, never the other way round."""
        return next(p for p in self._negotiate(view, vehicle_id) if p.vehicle_id == vehicle_id)

    def plans_until(self, view: TeamView, vehicle_id: int) -> list[Plan]:
        return self._negotiate(view, vehicle_id)

    def _negotiate(self, view: TeamView, stop_after: int | None) -> list[Plan]:
        self._expansion = None
        width, height = self.public.width, self.public.height
        unassigned = sorted(view.vehicles, key=lambda v: v.vehicle_id)
        plans: list[Plan] = []
        for index in range(len(view.vehicles)):
            behaviour, merit = self.merit(index, view.belief, plans)
            pool = unassigned[:1] if self.assignment == "fixed" else unassigned
            if compiled.nearest_maximum_wanted(merit.size):
                px = np.array([v.cell[0] for v in pool], dtype=np.int64)
                py = np.array([v.cell[1] for v in pool], dtype=np.int64)
                gx, gy, k = compiled.nearest_maximum(merit, px, py)
                goal, vehicle = (gx, gy), pool[k]
            elif len(pool) == 1:
                vehicle = pool[0]
                goal = nearest_of(maxima(merit), (merit.shape[0], merit.shape[1]), [vehicle.cell])[0]
            else:
                goal, vehicle = _nearest_vehicle(maxima(merit), (merit.shape[0], merit.shape[1]), pool)
            unassigned.remove(vehicle)
            claimed = self.claim(behaviour, view.belief, goal, plans)
            plans.append(plan_toward(vehicle, goal, width, height, behaviour, claimed))
            if vehicle.vehicle_id == stop_after:
                break
        return plans


class _ExpandedDistance:
    """``D^i`` built cumulatively during one team plan: each call adds the trajectories of
    the plans made since the previous call (seed 001 eq. 10 expanded)."""

    def __init__(self, belief: SearchBelief) -> None:
        self.belief = belief
        self.grid: FloatGrid | None = None
        self.included: list[Plan] = []

    def extends(self, belief: SearchBelief, plans: Sequence[Plan]) -> bool:
        n = len(self.included)
        return (
            belief is self.belief
            and len(plans) >= n
            and all(a is b for a, b in zip(self.included, plans[:n], strict=True))
        )

    def with_plans(self, plans: Sequence[Plan]) -> FloatGrid:
        new_cells = [c for p in plans[len(self.included) :] for c in p.trajectory]
        self.included = list(plans)
        if self.grid is None:
            self.grid = self.belief.distance().copy()  # never lower the belief's own D
        self.belief.lower_distance(self.grid, new_cells)
        return self.grid


@register_planner("ppp")
class PPPPlanner(SequentialMeritPlanner):
    """PPP (seed 001 §3): ``merit¹ = Mp`` (converge, C), ``merit² = D`` (drive search, DS),
    ``merit^i = D^i`` for ``3 <= i <= m`` (D expanded with the planned trajectories of
    vehicles ``1..i-1``)."""

    stateless = True  # its negotiation reads the view alone (the distance cache lives one call)

    name = "ppp"

    def merit(self, index: int, belief: SearchBelief, plans: Sequence[Plan]) -> tuple[str, FloatGrid]:
        if index == 0:
            return "C", belief.prior()
        if index == 1:
            return "DS", belief.distance()
        return f"DS{index + 1}", self._expanded(belief, plans)


@register_planner("mppp")
class MPPPPlanner(SequentialMeritPlanner):
    """MPPP, multiple-attack PPP (seed 001 §4.1): ``merit¹ = Mp``; ``merit^i = Mp^i`` for
    ``2 <= i <= N_t`` (Mp with the peaks claimed by vehicles ``1..i-1`` deleted; ``N_t`` =
    targets not yet found); ``merit^{N_t+1} = D``; ``merit^i = D^i`` after that.

    A converging vehicle claims the not-yet-claimed peak that contributes most to ``Mp`` at
    its goal cell.
    """

    stateless = True  # its negotiation reads the view alone (the distance cache lives one call)

    name = "mppp"

    def merit(self, index: int, belief: SearchBelief, plans: Sequence[Plan]) -> tuple[str, FloatGrid]:
        n_remaining = len(belief.remaining_peaks)
        if index == 0 and n_remaining > 0:
            return "C", belief.prior()
        if index < n_remaining:
            claimed = [p.claimed_peak for p in plans if p.claimed_peak is not None]
            return f"C{index + 1}", belief.prior(excluding=claimed)
        if index == n_remaining:
            return "DS", belief.distance()
        return f"DS{index + 1}", self._expanded(belief, plans)

    def claim(self, behaviour: str, belief: SearchBelief, goal: Cell, plans: Sequence[Plan]) -> int | None:
        if not behaviour.startswith("C"):
            return None
        taken = {p.claimed_peak for p in plans}
        return belief.peak_at(goal, [i for i in belief.remaining_peaks if i not in taken])


# --- exhaustive search -------------------------------------------------------------------------
def _block_layout(m: int, width: int, height: int) -> tuple[int, int]:
    """``(columns, rows)`` of the most nearly square ``m``-block split; more blocks along
    the longer side of the grid."""
    rows = max(r for r in range(1, math.isqrt(m) + 1) if m % r == 0)
    cols = m // rows
    return (cols, rows) if width >= height else (rows, cols)


def _splits(length: int, parts: int) -> list[tuple[int, int]]:
    """``parts`` contiguous ranges ``[lo, hi)`` covering ``0..length``, sizes differing by ≤ 1."""
    bounds = [round(i * length / parts) for i in range(parts + 1)]
    return [(bounds[i], bounds[i + 1]) for i in range(parts)]


def es_blocks(width: int, height: int, m: int) -> list[tuple[int, int, int, int]]:
    """The ES partition: ``m`` rectangles ``(x0, x1, y0, y1)`` (half-open), as equal as the
    grid allows (4 quadrants for 4 vehicles)."""
    cols, rows = _block_layout(m, width, height)
    if cols > width or rows > height:
        raise ValueError(f"cannot split a {width}x{height} grid into {m} exhaustive-search blocks")
    return [(x0, x1, y0, y1) for x0, x1 in _splits(width, cols) for y0, y1 in _splits(height, rows)]


def es_horizon(width: int, height: int, m: int) -> int:
    """Steps in which ES visits every cell: the largest block's cell count (625 for 50x50
    with 4 vehicles, the paper's ``k_max``); used as the default ``k_max``."""
    try:
        return max((x1 - x0) * (y1 - y0) for x0, x1, y0, y1 in es_blocks(width, height, m))
    except ValueError:
        return width * height


def serpentine(block: tuple[int, int, int, int], corner: Cell) -> list[Cell]:
    """Boustrophedon sweep of ``block`` from ``corner``: rows along x, stepping in y."""
    x0, x1, y0, y1 = block
    xs = list(range(x0, x1)) if corner[0] == x0 else list(range(x1 - 1, x0 - 1, -1))
    ys = list(range(y0, y1)) if corner[1] == y0 else list(range(y1 - 1, y0 - 1, -1))
    cells: list[Cell] = []
    for row, y in enumerate(ys):
        cells.extend((x, y) for x in (xs if row % 2 == 0 else reversed(xs)))
    return cells


@register_planner("es")
class ExhaustivePlanner(Planner):
    """Exhaustive search (seed 001 §3–4.2): the grid split into one block per vehicle
    (quadrants for 4), each swept by a serpentine path from the block corner nearest its
    vehicle. Vehicles are matched to blocks by minimum total Chebyshev distance to the
    corner (Hungarian method); a vehicle not yet at its corner flies there by the control
    law first. Keeps a waypoint pointer per vehicle, so ``plan`` must see every step."""

    USES = ("scipy.optimize",)  # the Hungarian assignment of vehicles to quadrants

    name = "es"
    #: Waypoints of the sweep reported in each plan's trajectory (the sweep is fixed, so a
    #: longer horizon says nothing new and costs time every step).
    PLAN_HORIZON = 64

    def __init__(self, public: PublicInfo) -> None:
        super().__init__(public)
        w, h, m = public.width, public.height, len(public.vehicles)
        blocks = es_blocks(w, h, m)
        corners = [[(x0, y0), (x1 - 1, y0), (x0, y1 - 1), (x1 - 1, y1 - 1)] for x0, x1, y0, y1 in blocks]
        cost = np.array([[min(_chebyshev(v.start, c) for c in cs) for cs in corners] for v in public.vehicles])
        from scipy.optimize import linear_sum_assignment  # imported here: 0.4 s that only assigning pays

        vehicle_idx, block_idx = linear_sum_assignment(cost)
        self.routes: dict[int, list[Cell]] = {}
        for vi, bi in zip(vehicle_idx, block_idx, strict=True):
            start = public.vehicles[vi].start
            corner = min(corners[bi], key=lambda c: (_chebyshev(start, c), c))
            self.routes[int(vi)] = serpentine(blocks[bi], corner)
        self.pointer = {vid: 0 for vid in self.routes}

    def plan(self, view: TeamView) -> list[Plan]:
        return [self._sweep(vehicle) for vehicle in view.vehicles]

    def plan_for(self, view: TeamView, vehicle_id: int) -> Plan:
        return self._sweep(next(v for v in view.vehicles if v.vehicle_id == vehicle_id))

    def _sweep(self, vehicle: VehicleState) -> Plan:
        """One vehicle's step along its sweep (advances its waypoint pointer)."""
        w, h = self.public.width, self.public.height
        route = self.routes[vehicle.vehicle_id]
        ptr = self.pointer[vehicle.vehicle_id]
        while ptr < len(route) and route[ptr] == vehicle.cell:
            ptr += 1
        self.pointer[vehicle.vehicle_id] = ptr
        if ptr >= len(route):  # sweep done: hold course
            return plan_toward(vehicle, vehicle.cell, w, h, "ES")
        # Planned trajectory: the way to the next waypoint, then the next stretch of the sweep.
        then = tuple(route[ptr + 1 : ptr + 1 + self.PLAN_HORIZON])
        return plan_toward(vehicle, route[ptr], w, h, "ES", then=then)
