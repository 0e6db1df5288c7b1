"""The ``horizon`` planner: receding-horizon detection search with task allocation.

Not from the seeds: designed from the belief the UAVs already share (seed 001's surrogate
map), to find every target quickly whatever the prior's quality. Three parts:

1. **Posterior per target.** Peak ``i`` of the prior map is read as target ``i``'s density
   (seed 001 eq. 2 normalised over the grid), mixed with a uniform density of weight
   ``epsilon`` (the prior may be wrong) and conditioned on the perfect sensor's readings
   (seed 001 eq. 5: a cell sensed empty holds no target, nor does one where a target was
   found: targets stand on distinct cells)::

       w_i(x) = [x not sensed] · ((1 - ε) g_i(x) / Σ_y g_i(y) + ε / (W H))
       p_i(x) = w_i(x) / Σ_y w_i(y)

   Each ``p_i`` sums to 1 over the cells not yet sensed, so a target whose core has been
   searched keeps its whole weight on the cells left: the search widens around the peak
   instead of giving up on it. Once the Gaussian's mass left is below ``ε`` the uniform
   term dominates and the planner falls back to covering the nearest unsensed cells.
2. **Task allocation.** Vehicle ``v``'s value of target ``i`` is the best discounted
   probability it can reach, ``b_iv = max_x p_i(x) (1 + T(v, x))^-β``, with ``T`` the exact
   number of steps from the vehicle's cell and heading to ``x`` under the turn limit (seed 001
   eq. 1, :func:`cost_to_go`). A power law, not ``ρ^T``: steep between neighbours, it does
   not write a far peak off, where ``ρ^T`` lets the uniform part of a few cells nearby
   outweigh a peak some 40 steps away (sooner on larger grids). Targets are allocated by the
   Hungarian method on slots: slot ``(i, k)`` is the ``k``-th vehicle on target ``i`` with
   cost ``-log b_iv + k K``, so every target gets a vehicle before any gets a second; with
   more vehicles than targets the spare ones go where the discounted value left is highest.
3. **Receding-horizon path.** Each vehicle, in id order, takes its target's
   ``q_v = p_{a(v)} + η Σ_{j ≠ a(v)} p_j`` with the cells planned by the vehicles before it
   removed, and its goal ``x* = argmax_x q_v(x) (1 + T(v, x))^-β``. It scores every admissible
   ``H``-step path (turns within ±135°, on the grid; 7^H of them, straight first on ties) by
   the sharpened probability it senses and its progress::

       score = Σ_t γ^t (q_v(c_t) / q_v(x*))^κ (1 + λ h(c_t)) [c_t new]  +  μ (T(v, x*) - T(c_H, x*))

   ``κ`` makes the path take the cells nearest the goal's value first (a spiral outward from
   a peak rather than a walk through its flanks); ``T`` is exact on the grid near its edges,
   where the best way to a goal may need room the grid lacks, so that following the progress
   term never circles; a path through ``x*`` has made all its progress. ``h(c)`` is the share
   of ``c``'s 8 neighbours sensed or off the grid: a cell passed by now is a hole to come back
   for later, so among equals the path takes it first (covering, it follows the edge of what
   is sensed). The vehicle flies the first step and plans again at the next.

The planner keeps no state between steps: every vehicle computing on the same belief
computes the same team plan, and one vehicle's plan needs only the vehicles before it.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uav_coop.model import PublicInfo
from uav_coop.search import compiled
from uav_coop.search.bounds import state_graph
from uav_coop.search.kinematics import HEADING_VECTORS, MAX_TURN, N_HEADINGS, Cell, straight_path
from uav_coop.search.maps import FloatGrid, SearchBelief
from uav_coop.search.planner_api import Plan, Planner, PlannerOptionError, TeamView, VehicleState, register_planner


@dataclass(frozen=True)
class HorizonConfig:
    """Parameters of the ``horizon`` planner (all dimensionless unless stated)."""

    horizon: int = field(default=4, metadata={"doc": "H, steps of each scored path (1–6; 7^H paths per vehicle)"})
    epsilon: float = field(default=1e-5, metadata={"doc": "ε, weight of the uniform density: how wrong a prior may be"})
    travel_power: float = field(default=3.0, metadata={"doc": "β: a goal T steps away counts (1 + T)^-β (b_iv, x*)"})
    step_discount: float = field(default=0.9, metadata={"doc": "γ, per step within a scored path"})
    others_weight: float = field(default=0.1, metadata={"doc": "η, weight of the other targets' posteriors in q"})
    progress_weight: float = field(default=0.5, metadata={"doc": "μ, weight of progress toward the goal, per step"})
    sharpness: float = field(default=12.0, metadata={"doc": "κ: the scores prefer cells near the goal's value"})
    edge_bonus: float = field(default=0.5, metadata={"doc": "λ: cells hemmed in by sensed ones and edges weigh more"})

    def check(self) -> None:
        problems = []
        if not (isinstance(self.horizon, int) and 1 <= self.horizon <= 6):
            problems.append(f"horizon must be an integer in 1..6, got {self.horizon!r}")
        if not 0.0 < self.epsilon < 1.0:
            problems.append(f"epsilon must be in (0, 1), got {self.epsilon!r}")
        if not 0.0 < self.step_discount <= 1.0:
            problems.append(f"step_discount must be in (0, 1], got {self.step_discount!r}")
        if not 0.0 < self.travel_power <= 20.0:
            problems.append(f"travel_power must be in (0, 20], got {self.travel_power!r}")
        for name in ("others_weight", "progress_weight", "sharpness", "edge_bonus"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                problems.append(f"{name} must be a finite number >= 0, got {value!r}")
        if problems:
            raise PlannerOptionError("; ".join(problems))


#: Cells from an edge within which the way to a goal may need room the grid lacks.
_EDGE_MARGIN = 4
#: Goals this many steps beyond the horizon still get the exact on-grid time (farther ones:
#: the unbounded table, which the boundary no longer bends much at that range).
_EXACT_REACH = 6
#: Largest grid (cells) searched exactly: the state graph has 8 states per cell, and on larger
#: grids the edges are a small share of the search.
_EXACT_MAX_CELLS = 256 * 256
#: On-grid cost-to-go arrays kept per planner (goals repeat from step to step).
_EXACT_CACHE = 64

#: Slot penalty of the allocation: larger than any difference of ``-log b`` (b >= 1e-300).
_SLOT_COST = 1e4


@lru_cache(maxsize=64)
def _paths(heading: int, horizon: int) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
    """Every ``horizon``-step path from heading ``heading`` at offset (0, 0), ignoring the
    grid: offsets ``(P, H, 2)``, headings ``(P, H)`` and ``new`` ``(P, H)`` (the step enters
    a cell the path has not been on, start included). Paths in lexicographic order of their
    turns, each step's turns ordered 0, +45°, -45°, ... so that ties go to the straighter path."""
    turns = sorted(range(-MAX_TURN, MAX_TURN + 1), key=lambda t: (abs(t), -t))  # straight first
    offsets, headings, new = [], [], []
    for seq in itertools.product(turns, repeat=horizon):
        x = y = 0
        h = heading
        seen = {(0, 0)}
        cells, hs, fresh = [], [], []
        for turn in seq:
            h = (h + turn) % N_HEADINGS
            dx, dy = HEADING_VECTORS[h]
            x, y = x + dx, y + dy
            cells.append((x, y))
            hs.append(h)
            fresh.append((x, y) not in seen)
            seen.add((x, y))
        offsets.append(cells)
        headings.append(hs)
        new.append(fresh)
    return np.array(offsets, dtype=np.int64), np.array(headings, dtype=np.int64), np.array(new, dtype=bool)


@dataclass(frozen=True)
class _WindowPaths:
    """The on-grid paths of :func:`_paths` as indices into the ``(2H + 1)²`` window of cells
    around the vehicle (row-major, x first): ``cells``, ``headings`` and ``fresh`` ``(P, H)``;
    ``ends`` each path's end state ``cell * 8 + heading``, ``distinct`` those states once each
    (window coordinates ``end_x``, ``end_y``, heading ``end_heading``)."""

    cells: NDArray[np.int64]
    headings: NDArray[np.int64]
    fresh: NDArray[np.bool_]
    ends: NDArray[np.int64]
    distinct: NDArray[np.int64]
    end_x: NDArray[np.int64]
    end_y: NDArray[np.int64]
    end_heading: NDArray[np.int64]


@lru_cache(maxsize=64)
def _all_window_paths(
    heading: int, horizon: int
) -> tuple[
    NDArray[np.int64],
    NDArray[np.int64],
    NDArray[np.bool_],
    NDArray[np.int64],
    NDArray[np.int64],
    NDArray[np.int64],
    NDArray[np.int64],
]:
    """Every path of :func:`_paths` in window indices, with its extent: ``(cells, headings,
    fresh, min x, max x, min y, max y)`` (offsets, for :func:`_window_paths` to filter)."""
    offsets, headings, new = _paths(heading, horizon)
    ox, oy = offsets[:, :, 0], offsets[:, :, 1]
    side = 2 * horizon + 1
    cells: NDArray[np.int64] = (ox + horizon) * side + (oy + horizon)
    return cells, headings, new, ox.min(axis=1), ox.max(axis=1), oy.min(axis=1), oy.max(axis=1)


@lru_cache(maxsize=512)
def _window_paths(heading: int, horizon: int, room: tuple[int, int, int, int]) -> _WindowPaths:
    """The paths that stay on the grid for a vehicle with ``room`` cells (at most ``horizon``)
    to the low-x, high-x, low-y and high-y edges: in the grid's interior, all of them."""
    every, headings, new, low_x, high_x, low_y, high_y = _all_window_paths(heading, horizon)
    valid = (low_x >= -room[0]) & (high_x <= room[1]) & (low_y >= -room[2]) & (high_y <= room[3])
    side = 2 * horizon + 1
    cells = every[valid]
    heads = headings[valid]
    ends = cells[:, -1] * N_HEADINGS + heads[:, -1]
    distinct = np.flatnonzero(np.bincount(ends, minlength=side * side * N_HEADINGS))
    end_cell, end_heading = np.divmod(distinct, N_HEADINGS)
    end_x, end_y = np.divmod(end_cell, side)
    for a in (cells, heads, ends, distinct, end_x, end_y, end_heading):
        a.setflags(write=False)
    return _WindowPaths(cells, heads, new[valid], ends, distinct, end_x, end_y, end_heading)


#: Offsets farther than this (cells, either axis) from the goal take the Chebyshev distance
#: as their cost-to-go: the turn limit no longer matters there, and the table stays small.
COST_TO_GO_RADIUS = 64


@lru_cache(maxsize=8)
def cost_to_go(radius: int) -> NDArray[np.int64]:
    """``C[h, R + ox, R + oy]``: fewest steps from offset ``(ox, oy)`` to a goal at the
    origin with heading ``h`` under the turn limit, off-grid moves allowed (|o| <= R).
    Value iteration of ``C[h, o] = 1 + min_t C[h + t, o + e(h + t)]`` (seed 001 eq. 1)."""
    size = 2 * radius + 1
    big = 4 * size
    cost = np.full((N_HEADINGS, size, size), big, dtype=np.int64)
    cost[:, radius, radius] = 0
    while True:
        new = cost.copy()
        for h in range(N_HEADINGS):
            for turn in range(-MAX_TURN, MAX_TURN + 1):
                nh = (h + turn) % N_HEADINGS
                dx, dy = HEADING_VECTORS[nh]
                # offset o moves to o + (dx, dy): its cost is 1 + cost[nh, o + (dx, dy)].
                src = cost[nh, max(dx, 0) : size + min(dx, 0), max(dy, 0) : size + min(dy, 0)]
                dst = new[h, max(-dx, 0) : size + min(-dx, 0), max(-dy, 0) : size + min(-dy, 0)]
                np.minimum(dst, src + 1, out=dst)
        new[:, radius, radius] = 0
        if np.array_equal(new, cost):
            cost.setflags(write=False)
            return cost
        cost = new


class _DiscountTable:
    """``(1 + T(v, x))^-β`` for every goal cell ``x``: ``T`` the fewest steps from the vehicle's
    state (cell and heading, :func:`cost_to_go`) when the whole grid fits in its radius, the
    Chebyshev distance otherwise. One table per heading, so a vehicle's grid is a view.

    Heading-aware travel times make the goal stick: flying toward the chosen goal lowers its
    time by one per step and no other cell's by more, so no farther cell can overtake it
    (``(1 + 1/T)^β`` falls with ``T``); a nearer one can, and the vehicle then takes that."""

    def __init__(self, width: int, height: int, power: float) -> None:
        self.width, self.height = width, height
        radius = max(width, height) - 1
        if radius <= COST_TO_GO_RADIUS:
            cost = cost_to_go(radius)
            # steps[h, W-1+dx, H-1+dy] = C[h, R-dx, R-dy]: the vehicle is at offset -d from x.
            steps = cost[:, radius - (width - 1) : radius + width, radius - (height - 1) : radius + height][
                :, ::-1, ::-1
            ]
        else:  # one table for every heading (8 would be 8 (2W-1)(2H-1) floats)
            dx = np.abs(np.arange(-(width - 1), width))[:, None]
            dy = np.abs(np.arange(-(height - 1), height))[None, :]
            steps = np.maximum(dx, dy)[None, :, :]
        self.table: NDArray[np.float64] = (1.0 + steps.astype(np.float64)) ** -power

    def from_state(self, cell: Cell, heading: int) -> FloatGrid:
        x0, y0 = self.width - 1 - cell[0], self.height - 1 - cell[1]
        return self.table[heading % len(self.table), x0 : x0 + self.width, y0 : y0 + self.height]


def target_posteriors(belief: SearchBelief, epsilon: float) -> tuple[list[int], NDArray[np.float64]]:
    """Step 1 of the module docstring: ``(peak indices, p)`` with ``p`` of shape
    ``(n_remaining, W, H)``, each slice summing to 1 over the unsensed cells (all zeros if
    every cell is sensed)."""
    remaining = list(belief.remaining_peaks)
    if not remaining:
        return remaining, np.zeros((0, belief.width, belief.height))
    g = belief.components[remaining]
    totals = g.sum(axis=(1, 2), keepdims=True)
    totals[totals <= 0.0] = 1.0
    w = (1.0 - epsilon) * g / totals + epsilon / (belief.width * belief.height)
    # Sensed: empty, or a target was found there (its peak is gone). Not ``visited``: an OLFO
    # planning copy marks a stale teammate's predicted cells visited, unsensed.
    w[:, belief.sensed] = 0.0
    z = w.sum(axis=(1, 2), keepdims=True)
    z[z <= 0.0] = 1.0
    return remaining, w / z


@register_planner("horizon")
class HorizonPlanner(Planner):
    """Receding-horizon detection search: Hungarian task allocation on discounted target
    posteriors, 7^H-path look-ahead under the turn limit, uniform fall-back to coverage."""

    USES = ("scipy.ndimage", "scipy.optimize", "scipy.sparse.csgraph")  # distances, allocation, exact steps

    name = "horizon"

    def __init__(
        self,
        public: PublicInfo,
        horizon: int = HorizonConfig.horizon,
        epsilon: float = HorizonConfig.epsilon,
        travel_power: float = HorizonConfig.travel_power,
        step_discount: float = HorizonConfig.step_discount,
        others_weight: float = HorizonConfig.others_weight,
        progress_weight: float = HorizonConfig.progress_weight,
        sharpness: float = HorizonConfig.sharpness,
        edge_bonus: float = HorizonConfig.edge_bonus,
    ) -> None:
        super().__init__(public)
        try:
            self.config = HorizonConfig(
                int(horizon) if float(horizon).is_integer() else horizon,
                float(epsilon),
                float(travel_power),
                float(step_discount),
                float(others_weight),
                float(progress_weight),
                float(sharpness),
                float(edge_bonus),
            )
        except (TypeError, ValueError) as exc:
            raise PlannerOptionError(f"horizon planner options must be numbers: {exc}") from None
        self.config.check()
        self._discount = _DiscountTable(public.width, public.height, self.config.travel_power)
        self._exact: dict[Cell, tuple[int, NDArray[np.float64], int, int]] = {}
        self._reverse: Any = None
        self._radius = min(max(public.width, public.height) - 1, COST_TO_GO_RADIUS)
        self._cost = cost_to_go(self._radius)
        self._step_weights = self.config.step_discount ** np.arange(self.config.horizon, dtype=np.float64)
        compiled.warm_up_horizon()  # now, not inside the first step's deadline

    def plan(self, view: TeamView) -> list[Plan]:
        return self._plans(view, None)

    def plan_for(self, view: TeamView, vehicle_id: int) -> Plan:
        return next(p for p in self._plans(view, vehicle_id) if p.vehicle_id == vehicle_id)

    # --- the three steps ---------------------------------------------------------------
    def _plans(self, view: TeamView, stop_after: int | None) -> list[Plan]:
        cfg = self.config
        width, height = self.public.width, self.public.height
        vehicles = sorted(view.vehicles, key=lambda v: v.vehicle_id)
        peaks, post = target_posteriors(view.belief, cfg.epsilon)
        n = post.shape[0]
        total = post.sum(axis=0) if n else np.zeros((width, height))
        if n == 0 or not total.any():  # nothing left to find, or every cell sensed
            return [_hold(v, width, height) for v in vehicles]
        # b[v, i] (allocation) from the posteriors themselves.
        kernels = compiled.choice_kernels()
        best = np.empty((len(vehicles), n))
        for a, vehicle in enumerate(vehicles):
            disc = self._discount.from_state(vehicle.cell, vehicle.heading)
            best[a] = kernels[0](post, disc) if kernels else (post * disc).reshape(n, -1).max(axis=1)
        assigned = _allocate(best)
        taken = np.zeros((width, height), dtype=bool)
        hemmed = 1.0 + cfg.edge_bonus * _hemmed_in(view.belief.sensed)
        plans = []
        for a, vehicle in enumerate(vehicles):
            i = assigned[a]
            disc = self._discount.from_state(vehicle.cell, vehicle.heading)
            if kernels:
                flat = kernels[1](post[i], total, taken, disc, cfg.others_weight)
            else:
                q = post[i] + cfg.others_weight * (total - post[i])
                q[taken] = 0.0
                flat = int(np.argmax(q * disc))
            goal = divmod(flat, height)
            plan = self._forced(view, vehicle, peaks[i], goal)
            if plan is None:
                score = _Scored(post[i], total, taken, cfg.others_weight)
                plan = self._adjust(view, self._look_ahead(vehicle, score, goal, peaks[i], width, height, hemmed))
            plans.append(plan)
            for c in plan.trajectory[: cfg.horizon]:
                taken[c] = True
            if vehicle.vehicle_id == stop_after:
                break
        return plans

    def _forced(self, view: TeamView, vehicle: VehicleState, target: int, goal: Cell) -> Plan | None:
        """A plan fixed before any look-ahead, given the vehicle's target and goal ``x*``
        (``None`` here: the look-ahead decides)."""
        return None

    def _adjust(self, view: TeamView, plan: Plan) -> Plan:
        """The plan a vehicle flies given the one the look-ahead chose: the same here; the
        ``guarded`` planner (:mod:`uav_coop.search.guard`) replaces it when it must."""
        return plan

    def _look_ahead(
        self, vehicle: VehicleState, q: _Scored, goal: Cell, target: int, width: int, height: int, hemmed: FloatGrid
    ) -> Plan:
        cfg = self.config
        r = cfg.horizon
        side = 2 * r + 1
        x, y = vehicle.cell
        room = (min(x, r), min(width - 1 - x, r), min(y, r), min(height - 1 - y, r))
        paths = _window_paths(vehicle.heading, r, room)
        cells, heads, fresh = paths.cells, paths.headings, paths.fresh
        # The window of cells within H steps: every path stays in it, so each cell's value is
        # computed once (not once per path through it) and the paths gather them.
        wx = np.arange(x - r, x + r + 1)
        wy = np.arange(y - r, y + r + 1)
        x0, x1, y0, y1 = x - room[0], x + room[1] + 1, y - room[2], y + room[3] + 1
        # Sharpened relative to the goal's value: (q / q(x*))^κ, in logs (no underflow).
        ref = q.at(goal)
        q_near = q.block(x0, x1, y0, y1)
        with np.errstate(divide="ignore"):
            rel = np.log(q_near) - math.log(ref) if ref > 0.0 else np.full(q_near.shape, -np.inf)
        window = np.zeros((side, side))  # off the grid: no path goes there
        window[r - room[0] : r + room[1] + 1, r - room[2] : r + room[3] + 1] = (
            np.exp(np.minimum(cfg.sharpness * rel, 50.0)) * hemmed[x0:x1, y0:y1]
        )
        value = window.ravel()
        start_d = self._one_to_goal(x, y, vehicle.heading, goal)
        # Steps to the goal from each distinct end state (cell and heading) of a valid path.
        table = np.empty(side * side * N_HEADINGS)
        table[paths.distinct] = self._to_goal(wx[paths.end_x], wy[paths.end_y], paths.end_heading, goal)
        # A path through the goal has made all the progress there is: without this, "the goal
        # last" outscores "the goal now, then on", again at every step, and the goal waits.
        ox, oy = goal[0] - wx[0], goal[1] - wy[0]
        goal_cell = ox * side + oy if 0 <= ox < side and 0 <= oy < side else -1
        k = compiled.best_path(  # first on ties: the lexicographic turn order
            cells, fresh, value, self._step_weights, table, paths.ends, goal_cell, cfg.progress_weight, start_d
        )
        kx, ky = np.divmod(cells[k], side)
        path = [(int(px), int(py)) for px, py in zip(wx[kx], wy[ky], strict=True)]
        end_heading = int(heads[k, -1])
        onward = tuple(c for c, _ in straight_path(path[-1], end_heading, goal, width, height))
        return Plan(
            vehicle.vehicle_id,
            "RH",
            path[0],
            int(heads[k, 0]),
            vehicle,
            (width, height),
            claimed_peak=target,
            then=tuple(path[1:]) + onward,
        )

    def _to_goal(
        self, xs: NDArray[np.int64], ys: NDArray[np.int64], heads: NDArray[np.int64], goal: Cell
    ) -> NDArray[np.float64]:
        """Steps from states ``(x, y, heading)`` to ``goal``. Exact on the grid (a search over
        the mission's state graph, seed 001 eq. 1 with the boundary) when the goal or a state is
        near an edge of a grid of at most ``_EXACT_MAX_CELLS``, where the best way may need room
        the grid does not have; otherwise :func:`cost_to_go` within its radius and the Chebyshev
        distance beyond."""
        width, height = self.public.width, self.public.height
        margin = _EDGE_MARGIN
        kernels = compiled.goal_kernels()
        if kernels is not None:
            reach, near_edge = kernels[0](xs, ys, goal[0], goal[1], width, height, margin)
        else:
            reach = int(np.max(np.maximum(np.abs(xs - goal[0]), np.abs(ys - goal[1]))))
            near_edge = self._near_edge(goal) or bool(
                ((xs < margin) | (ys < margin) | (xs >= width - margin) | (ys >= height - margin)).any()
            )
        if self._exact_wanted(near_edge, reach):
            limit = reach + 2 * MAX_TURN + 2
            steps, x0, y0 = self._exact_to_goal(goal, limit)  # every state is within reach of it
            found = steps[heads, xs - x0, ys - y0]
            return np.where(found <= limit, found, float(limit + 1))
        r = self._radius
        if kernels is not None:
            return kernels[1](xs, ys, heads, goal[0], goal[1], self._cost, r)
        ox, oy = xs - goal[0], ys - goal[1]
        near = (np.abs(ox) <= r) & (np.abs(oy) <= r)
        cheb = np.maximum(np.abs(ox), np.abs(oy)).astype(np.float64)
        exact = self._cost[heads, np.clip(ox, -r, r) + r, np.clip(oy, -r, r) + r]
        return np.where(near, exact, cheb)

    def _one_to_goal(self, x: int, y: int, heading: int, goal: Cell) -> float:
        """:meth:`_to_goal` of the one state ``(x, y, heading)``, in scalars (it is asked for
        every look-ahead, where NumPy's per-call cost would be most of the work)."""
        width, height, margin = self.public.width, self.public.height, _EDGE_MARGIN
        reach = max(abs(x - goal[0]), abs(y - goal[1]))
        near_edge = self._near_edge(goal) or x < margin or y < margin or x >= width - margin or y >= height - margin
        if self._exact_wanted(near_edge, reach):
            limit = reach + 2 * MAX_TURN + 2
            steps, x0, y0 = self._exact_to_goal(goal, limit)
            found = float(steps[heading, x - x0, y - y0])
            return found if found <= limit else float(limit + 1)
        r = self._radius
        ox, oy = x - goal[0], y - goal[1]
        if abs(ox) <= r and abs(oy) <= r:
            return float(self._cost[heading, ox + r, oy + r])
        return float(max(abs(ox), abs(oy)))

    def _near_edge(self, cell: Cell) -> bool:
        """Whether ``cell`` lies within ``_EDGE_MARGIN`` of an edge of the grid."""
        width, height = self.public.width, self.public.height
        return min(cell[0], cell[1], width - 1 - cell[0], height - 1 - cell[1]) < _EDGE_MARGIN

    def _exact_wanted(self, near_edge: bool, reach: int) -> bool:
        """Whether :meth:`_to_goal` searches the grid exactly: near an edge, within reach, on a
        grid small enough (one rule for the array and the scalar form)."""
        pub = self.public
        return near_edge and reach <= self.config.horizon + _EXACT_REACH and pub.width * pub.height <= _EXACT_MAX_CELLS

    def _exact_to_goal(self, goal: Cell, limit: int) -> tuple[NDArray[np.float64], int, int]:
        """Steps to ``goal`` on the grid from every state within Chebyshev distance ``limit``
        of it, exact up to ``limit`` at least (``inf`` or more beyond): ``(steps, x0, y0)``,
        ``steps[h, x - x0, y - y0]`` (:func:`~uav_coop.search.compiled.steps_near`); cached per
        goal with the limit it was searched to, so that a vehicle closing in searches once."""
        cached = self._exact.get(goal)
        if cached is None or cached[0] < limit:
            # A little beyond this limit: the next asks for the same goal are seldom farther.
            reach = min(limit + 2, self.config.horizon + _EXACT_REACH + 2 * MAX_TURN + 2)
            width, height = self.public.width, self.public.height
            x0, y0 = max(goal[0] - reach, 0), max(goal[1] - reach, 0)
            near = compiled.steps_near(width, height, goal, reach)
            if near is None:
                whole = exact_steps_to(self, [(goal, h) for h in range(N_HEADINGS)], reach)
                near = whole.reshape(N_HEADINGS, width, height)[
                    :, x0 : goal[0] + reach + 1, y0 : goal[1] + reach + 1
                ].copy()
            cached = (reach, near, x0, y0)
            if goal not in self._exact and len(self._exact) >= _EXACT_CACHE:
                self._exact.pop(next(iter(self._exact)))
            self._exact[goal] = cached
        return cached[1], cached[2], cached[3]


def exact_steps_to(owner: Any, targets: list[tuple[Cell, int]], limit: float) -> NDArray[np.float64]:
    """Fewest steps from every state (flat, as :func:`~uav_coop.search.bounds.state_graph`) to
    any of ``targets`` (cell, heading) on ``owner.public``'s grid, up to ``limit`` (``inf``
    beyond): compiled (:func:`uav_coop.search.compiled.steps_to`) or SciPy's search over the
    state graph, which ``owner`` keeps as ``_reverse``; the same numbers either way."""
    width, height = owner.public.width, owner.public.height
    flat = [(h * width + c[0]) * height + c[1] for c, h in targets]
    steps = compiled.steps_to(width, height, flat, limit)
    if steps is not None:
        return steps
    from scipy.sparse.csgraph import dijkstra  # imported here: 0.25 s that only exact searches pay

    if owner._reverse is None:
        owner._reverse = state_graph(width, height).T.tocsr()
    return np.asarray(dijkstra(owner._reverse, unweighted=True, indices=flat, min_only=True, limit=limit))


@dataclass(frozen=True)
class _Scored:
    """A vehicle's ``q_v = p_a + η Σ_{j ≠ a} p_j`` (0 where ``taken``), computed where it is read:
    at the goal and in the look-ahead's window (not over the whole grid, once per vehicle)."""

    target: FloatGrid
    total: FloatGrid
    taken: NDArray[np.bool_]
    others: float

    def block(self, x0: int, x1: int, y0: int, y1: int) -> FloatGrid:
        t = self.target[x0:x1, y0:y1]
        q = t + self.others * (self.total[x0:x1, y0:y1] - t)
        q[self.taken[x0:x1, y0:y1]] = 0.0
        return q

    def at(self, cell: Cell) -> float:
        if self.taken[cell]:
            return 0.0
        t = float(self.target[cell])
        return t + self.others * (float(self.total[cell]) - t)  # the same IEEE operations as block


def _hemmed_in(sensed: NDArray[np.bool_]) -> FloatGrid:
    """Share of each cell's 8 neighbours that are sensed or off the grid, shape (W, H): a cell
    passed by now is one to come back for later."""
    kernel = compiled.hemmed_kernel()
    if kernel is not None:
        return kernel(sensed)
    width, height = sensed.shape
    padded = np.ones((width + 2, height + 2), dtype=bool)
    padded[1:-1, 1:-1] = sensed
    count = np.zeros(sensed.shape)
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            if dx or dy:
                count += padded[1 + dx : 1 + dx + width, 1 + dy : 1 + dy + height]
    return count / 8.0


def _allocate(best: NDArray[np.float64]) -> list[int]:
    """Step 2: each vehicle's target index (columns of ``best``), Hungarian over slots."""
    m, n = best.shape
    with np.errstate(divide="ignore"):
        cost = -np.log(np.maximum(best, 1e-300))
    slots = -(-m // n)  # enough slots per target for every vehicle
    big = np.concatenate([cost + k * _SLOT_COST for k in range(slots)], axis=1)
    from scipy.optimize import linear_sum_assignment  # imported here: 0.4 s that only assigning pays

    rows, cols = linear_sum_assignment(big)
    out = [0] * m
    for r, c in zip(rows, cols, strict=True):
        out[int(r)] = int(c) % n
    return out


def _hold(vehicle: VehicleState, width: int, height: int) -> Plan:
    return Plan(vehicle.vehicle_id, "RH", vehicle.cell, vehicle.heading, vehicle, (width, height))
