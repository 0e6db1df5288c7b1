"""The ``guarded`` planner: ``horizon``'s search, never worse than exhaustive search (ES).

**The rule.** Every vehicle ``v`` carries a *reference*: the states ES's vehicle ``v`` would
fly from the state ``v`` had when the guard first saw it, ``r_0 .. r_K`` with
``K = k_max - k_0`` (ES's own block assignment and sweep, :class:`~uav_coop.search.planners.
ExhaustivePlanner`, integrated by the world's kinematics, seed 001 eq. 1). Every cell that
some reference senses is *owned* by the vehicle whose reference senses it first (ties: the
lower id; :func:`share_out`), so the owned cells ``O_v`` of all vehicles are exactly what ES
senses by ``k_max``. At step ``k`` with the set ``S`` of cells the vehicle knows to be sensed
(its own readings and the reports it got; never a teammate's predicted cells), let ``j`` and
``l`` be the first and last reference indices whose cells are in ``O_v`` and not in ``S``,
and define the *certificate cost*::

    Φ(s, S) = T(s, r_j) + (l - j)          (0 when every cell of O_v is in S)

``T`` is the exact number of steps between two states on the grid under the turn limit. It
is the length of a flight that senses every cell of ``O_v`` not yet sensed: to ``r_j`` by a
shortest way, then along the reference to ``r_l``. The guard keeps ``Φ(s_k, S_k) <= k_max - k``
at every step: it lets the vehicle fly ``horizon``'s choice when the state that choice
reaches keeps it (``Φ(s', S') <= k_max - k - 1``), and otherwise flies the first step of a
shortest way to ``r_j`` (along the reference when the vehicle is on it; there it does not
score paths at all when ``Φ = k_max - k``: no other step can keep the bound for long).

**Why it holds.** At the first step ``s = r_0``, so ``Φ <= j + (l - j) = l <= K``. The
fallback step lowers ``T(·, r_j)`` by one; if more cells get sensed meanwhile (``S`` only
grows), ``j`` can only move on to some ``j' > j`` and ``l`` only back, and since the
reference itself flies from ``r_j`` to ``r_j'`` in ``j' - j`` steps, ``T(s', r_j') <= T(s', r_j)
+ (j' - j)``: the new cost is at most the old one minus one. So the invariant survives either
choice, and at ``k = k_max`` it says ``Φ = 0``: every cell of ``O_v`` is sensed. Over the
team, every cell ES senses by ``k_max`` is sensed by ``k_max``, and every target ES finds, the
guarded team finds. Nothing in the argument needs the teammates' reports: with lossy links
each vehicle still covers its own ``O_v``, and a report only spares it work. It needs the
references to be the ones ES would fly: each vehicle computes them from the team's states as
it first sees them, which are where the team is in every mission without an ingress (after
one, each UAV sees its teammates at their ingress points until it hears from them). A vehicle
lost from the mission covers nothing (nor does ES's).

**What it costs.** Nothing while the certificate has slack; where ES's own flight already
takes all ``k_max`` steps (vehicles at their block corners with ``k_max`` the block size, the
default scenario) the invariant has no slack from the first step, and the guarded planner
then flies ES's sweep: with zero slack, any planner that never misses what ES finds must
sense a new cell at every step. docs/planners.md measures both.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uav_coop.model import PublicInfo
from uav_coop.search.horizon import HorizonPlanner, exact_steps_to
from uav_coop.search.kinematics import HEADING_VECTORS, N_HEADINGS, Cell, admissible_moves, step
from uav_coop.search.planner_api import (
    Plan,
    PlannerOptionError,
    TeamView,
    VehicleState,
    create_planner,
    register_planner,
)

#: The share of its reference's steps a vehicle must have to spare at the start for the guarded
#: planner to search with it (option ``spare``): a decision rule, not part of the guarantee
#: (which holds for any value).
SPARE = 0.25
#: Reference cells after the next one reported in a fallback plan's trajectory.
_PLAN_CELLS = 16
#: Exact cost-to-go arrays kept per planner (one per reference state aimed at).
_CACHE = 16


@dataclass(frozen=True)
class Reference:
    """ES's flight for one vehicle: states ``0..K`` (``K = len - 1``), from its first step."""

    first_step: int
    xs: NDArray[np.int64]
    ys: NDArray[np.int64]
    headings: NDArray[np.int64]
    #: Whether the cell at each index is this vehicle's to sense: ES senses it here first
    #: (no other vehicle's ES flight earlier, or at the same step with a lower id).
    owned: NDArray[np.bool_]

    def state(self, index: int) -> tuple[tuple[int, int], int]:
        return (int(self.xs[index]), int(self.ys[index])), int(self.headings[index])

    @cached_property
    def spare_at_start(self) -> int:
        """``K - l`` at the first step: the steps left over once its share is swept."""
        owned = np.flatnonzero(self.owned)
        return (len(self.xs) - 1) - (int(owned[-1]) if owned.size else 0)


def es_reference(es: Any, public: PublicInfo, vehicle: VehicleState, first_step: int) -> Reference:
    """The states ES's vehicle ``vehicle.vehicle_id`` flies from ``vehicle``'s state at
    ``first_step`` until ``k_max`` (``es``: an :class:`~uav_coop.search.planners.ExhaustivePlanner`
    of the mission, seed 001 §3, and the world's kinematics, eq. 1)."""
    n = max(public.k_max - first_step, 0) + 1
    xs, ys, hs = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64)
    state = vehicle
    for t in range(n):
        xs[t], ys[t], hs[t] = state.cell[0], state.cell[1], state.heading
        if t + 1 < n:
            wanted = es._sweep(state).wanted_heading
            cell, heading = step(state.cell, state.heading, wanted, public.width, public.height)
            state = VehicleState(vehicle.vehicle_id, cell, heading)
    return Reference(first_step, xs, ys, hs, np.ones(n, dtype=bool))


def share_out(references: dict[int, Reference], width: int, height: int) -> dict[int, Reference]:
    """The references with ``owned`` set: each cell any of them senses belongs to the one that
    senses it first (ties: the lower id), at that index only."""
    first = np.full(width * height, np.iinfo(np.int64).max, dtype=np.int64)
    m = max(references, default=0) + 1
    keys = {}
    for vid, ref in references.items():
        flat = ref.xs * height + ref.ys
        keys[vid] = (flat, np.arange(len(flat), dtype=np.int64) * m + vid)
        np.minimum.at(first, flat, keys[vid][1])
    out = {}
    for vid, ref in references.items():
        flat, key = keys[vid]
        out[vid] = Reference(ref.first_step, ref.xs, ref.ys, ref.headings, first[flat] == key)
    return out


class Certificate:
    """The guard of one planner: references, the cost ``Φ`` and the fallback (module docstring)."""

    def __init__(self, public: PublicInfo) -> None:
        self.public = public
        self.references: dict[int, Reference] = {}
        self._es: Any = None
        self._reverse: Any = None
        self._to: dict[int, tuple[int, NDArray[np.float64]]] = {}  # state index -> (limit, steps)

    def prepare(self, view: TeamView) -> None:
        """At the first step seen: every vehicle's reference from its state in ``view``, the
        cells shared out (:func:`share_out`)."""
        if self.references:
            return
        self._es = create_planner("es", self.public)  # ES as registered (planners imports this module)
        refs = {v.vehicle_id: es_reference(self._es, self.public, v, view.step) for v in view.vehicles}
        self.references = share_out(refs, self.public.width, self.public.height)

    def reference(self, vehicle: VehicleState, step_now: int) -> Reference:
        ref = self.references.get(vehicle.vehicle_id)
        if ref is None:  # not in the first view: every cell of its flight is its own
            if self._es is None:
                self._es = create_planner("es", self.public)
            ref = es_reference(self._es, self.public, vehicle, step_now)
            self.references[vehicle.vehicle_id] = ref
        return ref

    def searches(self, ref: Reference, spare: float) -> bool:
        """Whether the reference's own vehicle had ``spare K`` steps to spare at its first step."""
        return ref.spare_at_start >= spare * (len(ref.xs) - 1)

    def open_span(self, ref: Reference, sensed: NDArray[np.bool_], extra: tuple[int, int] | None) -> tuple[int, int]:
        """``(j, l)``: first and last reference indices whose cells are this vehicle's and not
        sensed, ``(-1, -1)`` when none is; ``extra`` counts as sensed (the cell a move is about
        to sense)."""
        todo = ref.owned & ~sensed[ref.xs, ref.ys]
        if extra is not None:
            todo &= ~((ref.xs == extra[0]) & (ref.ys == extra[1]))
        hits = np.flatnonzero(todo)
        if hits.size == 0:
            return -1, -1
        return int(hits[0]), int(hits[-1])

    def steps_between(
        self, cell: tuple[int, int], heading: int, target: tuple[tuple[int, int], int], limit: int
    ) -> int:
        """Exact ``T(state, target)`` when it is at most ``limit``, else ``limit + 1``."""
        w, h = self.public.width, self.public.height
        (tx, ty), th = target
        if max(abs(cell[0] - tx), abs(cell[1] - ty)) > limit:
            return limit + 1  # Chebyshev distance: a lower bound of T
        index = (th * w + tx) * h + ty
        cached = self._to.get(index)
        if cached is None or cached[0] < limit:
            steps = exact_steps_to(self, [target], limit)
            if len(self._to) >= _CACHE:
                self._to.pop(next(iter(self._to)))
            cached = self._to[index] = (limit, steps)
        found = cached[1][(heading * w + cell[0]) * h + cell[1]]
        return int(found) if np.isfinite(found) and found <= limit else limit + 1

    def keeps(
        self, ref: Reference, sensed: NDArray[np.bool_], cell: tuple[int, int], heading: int, budget: int
    ) -> bool:
        """Whether ``Φ((cell, heading), S ∪ {cell}) <= budget``."""
        j, last = self.open_span(ref, sensed, cell)
        if j < 0:
            return True
        allowed = budget - (last - j)
        if allowed < 0:
            return False
        # On the reference at an index i <= j, the reference itself gets there in j - i steps.
        on = np.flatnonzero(
            (ref.xs[: j + 1] == cell[0]) & (ref.ys[: j + 1] == cell[1]) & (ref.headings[: j + 1] == heading)
        )
        if on.size and j - int(on[-1]) <= allowed:
            return True
        return self.steps_between(cell, heading, ref.state(j), allowed) <= allowed

    def fallback(self, ref: Reference, sensed: NDArray[np.bool_], vehicle: VehicleState, left: int) -> tuple[int, int]:
        """``(wanted heading, index aimed at)`` of a step that lowers ``Φ`` by one at least,
        ``left`` moves being left: on the reference at ``r_i`` (``i < j``) and with the rest of
        it fitting (``l - i <= left``), the reference's own next step (ES's flight, cells that
        others sensed included); otherwise the first step of a shortest way to ``r_j``."""
        w, h = self.public.width, self.public.height
        j, last = self.open_span(ref, sensed, vehicle.cell)
        on = np.flatnonzero(
            (ref.xs[:j] == vehicle.cell[0]) & (ref.ys[:j] == vehicle.cell[1]) & (ref.headings[:j] == vehicle.heading)
        )
        if on.size and last - int(on[-1]) <= left:
            i = int(on[-1]) + 1
            return int(ref.headings[i]), i
        target = ref.state(j)
        limit = w * h * N_HEADINGS
        best, best_heading = limit + 2, vehicle.heading
        for cell, heading in admissible_moves(vehicle.cell, vehicle.heading, w, h):
            steps = 0 if (cell, heading) == target else self.steps_between(cell, heading, target, limit)
            if steps < best:
                best, best_heading = steps, heading
        return best_heading, j


@register_planner("guarded")
class GuardedPlanner(HorizonPlanner):
    """horizon's search, never worse than exhaustive search: it finds every target ES finds.

    On any mission and any links, by k_max: each vehicle keeps a flight that senses its share of
    ES's cells in the steps left, and flies it once no step can be spared (module docstring)."""

    name = "guarded"

    def __init__(self, public: PublicInfo, spare: float = SPARE, **options: Any) -> None:
        super().__init__(public, **options)
        try:
            self.spare = float(spare)
        except (TypeError, ValueError):
            raise PlannerOptionError(f"spare must be a number, got {spare!r}") from None
        if not 0.0 <= self.spare <= 1.0:
            raise PlannerOptionError(f"spare must be in [0, 1], got {spare!r}")
        self.certificate = Certificate(public)

    def _forced(self, view: TeamView, vehicle: VehicleState, target: int, goal: Cell) -> Plan | None:
        """The reference's step, unscored, for a vehicle that does not search: one whose
        reference left it fewer than ``spare K`` spare steps at the start (``K - l``, ``l`` the
        last index of its share). A search on a few spare steps finds little and delays the
        sweep of everything else by as many; with many, horizon's search usually ends before
        they do. A searching vehicle searches until the bound stops it (:meth:`_adjust`)."""
        cert = self.certificate
        cert.prepare(view)
        ref = cert.reference(vehicle, view.step)
        if cert.searches(ref, self.spare):
            return None
        j, _ = cert.open_span(ref, view.belief.sensed, vehicle.cell)
        return None if j < 0 else self._fallback(view, vehicle, target)

    def _adjust(self, view: TeamView, plan: Plan) -> Plan:
        vehicle = plan.start
        cert = self.certificate
        ref = cert.reference(vehicle, view.step)
        budget = self.public.k_max - view.step - 1  # moves left after this one
        if budget < 0:
            return plan
        w, h = self.public.width, self.public.height
        cell, heading = step(vehicle.cell, vehicle.heading, plan.wanted_heading, w, h)
        if cert.keeps(ref, view.belief.sensed, cell, heading, budget):
            return plan
        return self._fallback(view, vehicle, plan.claimed_peak)

    def _fallback(self, view: TeamView, vehicle: VehicleState, target: int | None) -> Plan:
        cert = self.certificate
        ref = cert.reference(vehicle, view.step)
        w, h = self.public.width, self.public.height
        wanted, j = cert.fallback(ref, view.belief.sensed, vehicle, self.public.k_max - view.step)
        dx, dy = HEADING_VECTORS[wanted]
        nxt = (vehicle.cell[0] + dx, vehicle.cell[1] + dy)
        then = tuple(
            (int(x), int(y)) for x, y in zip(ref.xs[j : j + _PLAN_CELLS], ref.ys[j : j + _PLAN_CELLS], strict=True)
        )
        if then and then[0] == nxt:
            then = then[1:]
        return Plan(vehicle.vehicle_id, "ES", nxt, wanted, vehicle, (w, h), target, then)


# It takes horizon's options and its own, by name: ``planner_options`` and ``--help`` read the
# signature.
_HORIZON = list(inspect.signature(HorizonPlanner).parameters.values())
GuardedPlanner.__signature__ = inspect.Signature(  # type: ignore[attr-defined]
    [*_HORIZON, inspect.Parameter("spare", inspect.Parameter.KEYWORD_ONLY, default=SPARE)]
)
