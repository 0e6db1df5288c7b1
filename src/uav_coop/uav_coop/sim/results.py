"""What a mission leaves: :class:`MissionResult` (the ``results.json`` document) and the
pieces it is built from, shared by every driver of the engine (:mod:`uav_coop.sim.mission`).

``results.json`` is compared whole between the in-process and the ROS run of a scenario and
seed, but for :data:`TIMING_KEYS` (wall-clock and host facts).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uav_coop.model import Scenario, to_paper
from uav_coop.outputs import write_text
from uav_coop.search import bounds
from uav_coop.search.maps import SearchBelief
from uav_coop.sim.relay import Relay
from uav_coop.sim.world import World

#: Keys of ``results.json`` that hold wall-clock or host facts: the only keys in which the
#: in-process and the ROS run of one scenario and seed may differ (the parity tests drop them).
TIMING_KEYS: tuple[tuple[str, ...], ...] = (("timing",), ("transit", "timing"))


def comparable(doc: dict[str, Any]) -> dict[str, Any]:
    """A ``results.json`` document without :data:`TIMING_KEYS`: equal for equal missions."""
    out = dict(doc)
    for path in TIMING_KEYS:
        if len(path) == 1:
            out.pop(path[0], None)
        elif isinstance(out.get(path[0]), dict):
            out[path[0]] = {k: v for k, v in out[path[0]].items() if k != path[1]}
    return out


#: Version 2: ``messages`` carries the late and lost counts and the station's ``heard`` and
#: ``lost`` in every transport, ``beliefs`` is the world's measure of what was delivered.
RESULTS_FORMAT = "uav_coop.results/2"


@dataclass
class MissionResult:
    """Outcome of one mission. :meth:`to_dict` is the ``results.json`` document; every
    field but ``timing`` is a deterministic function of the scenario and seed."""

    scenario: str
    seed: int
    planner: str
    steps: int
    k_max: int
    all_found: bool
    credits: int
    max_credits: int
    targets: list[dict[str, Any]]
    trajectories: list[list[list[int]]]  # per vehicle: [[x, y, heading_deg], ...] from k = 0
    bounds: dict[str, Any] = field(default_factory=dict)
    timing: dict[str, float] = field(default_factory=dict)
    #: Radio ground truth (totals and per directed link); ``None`` for the shared runner,
    #: which exchanges no messages.
    messages: dict[str, Any] | None = None
    #: How far the UAVs' maps drifted apart (:func:`belief_divergence`), per step; agents only.
    beliefs: dict[str, Any] | None = None
    #: The UAVs' policy for teammates between updates (naive or olfo).
    teammates: str = "naive"
    #: The transit (ingress) phase before the search, if the scenario has one
    #: (:meth:`uav_coop.sim.transit.result.TransitResult.to_dict`).
    transit: dict[str, Any] | None = None
    #: Set only for a mission stopped before its end (:meth:`Mission.partial_result`): why,
    #: in which phase and at which step. A complete result has no ``partial`` key.
    partial: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": RESULTS_FORMAT,
            "scenario": self.scenario,
            "seed": self.seed,
            "planner": self.planner,
            "teammates": self.teammates,
            "steps": self.steps,
            "k_max": self.k_max,
            "all_found": self.all_found,
            "credits": self.credits,
            "max_credits": self.max_credits,
            "targets": self.targets,
            "vehicles": [{"id": i, "trajectory": t} for i, t in enumerate(self.trajectories)],
            "bounds": self.bounds,
            "messages": self.messages,
            "beliefs": self.beliefs,
            **({} if self.transit is None else {"transit": self.transit}),
            **({} if self.partial is None else {"partial": self.partial}),
            "timing": self.timing,
        }

    def mission_dict(self) -> dict[str, Any]:
        """:meth:`to_dict` without :data:`TIMING_KEYS`: equal for equal scenario and seed."""
        return comparable(self.to_dict())

    def write(self, path: Path) -> None:
        """``results.json`` atomically (never half a file; :class:`~uav_coop.outputs.OutputError`
        on a full disk, with the previous file, if any, left as it was)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text(path, json.dumps(self.to_dict(), indent=1) + "\n")


def mission_bounds(scenario: Scenario, distributions: list[np.ndarray] | None = None) -> dict[str, Any]:
    """Oracle makespan and coverage-rate bound for a scenario. ``distributions`` are the
    target distributions for the coverage bound; default: the prior peaks, normalised."""
    pub = scenario.public
    starts = [(v.start, v.heading) for v in pub.vehicles]
    oracle = bounds.oracle_makespan(starts, [t.cell for t in scenario.truth.targets], pub.width, pub.height)
    if distributions is None:
        belief = SearchBelief(pub.peaks, pub.width, pub.height)
        distributions = bounds.prior_distributions(belief.components)
        basis = "prior"
    else:
        basis = "given"
    coverage = bounds.coverage_bound(starts, distributions, pub.k_max, pub.width, pub.height)
    return {"oracle_makespan": oracle, "coverage_bound": round(coverage, 3), "coverage_distribution": basis}


def belief_divergence(visited: list[np.ndarray]) -> tuple[float, float]:
    """How far the UAVs' maps are apart at one step, from their visited masks (each (W, H)
    bool): ``(divergence, knowledge_gap)``. Divergence: the mean over pairs of the Jaccard
    distance ``|V_i xor V_j| / |V_i or V_j|``. Knowledge gap: the mean over UAVs of the share
    of the team's sensed cells (the union) that UAV does not know. Both are 0 under perfect
    links and at most 1.

    The pairwise intersections come from one matrix product (exact: counts below 2**53), so
    the world can afford it every step for large teams."""
    union = np.logical_or.reduce(visited)
    total = int(union.sum())
    n = len(visited)
    if total == 0 or n < 2:
        return 0.0, 0.0
    flat = np.stack(visited).reshape(n, -1).astype(np.float64)
    counts = [int(c) for c in flat.sum(axis=1)]
    inter = (flat @ flat.T).round().astype(np.int64)
    gap = float(np.mean([(total - c) / total for c in counts]))
    pairs = []
    for i in range(n):
        for j in range(i + 1, n):
            both = int(inter[i, j])
            either = counts[i] + counts[j] - both
            pairs.append((either - both) / either if either else 0.0)
    return float(np.mean(pairs)), gap


class Knowledge:
    """What each of ``n`` UAVs knows of the map: the cells it sensed or a delivered report told
    it of. Each UAV's cells are also one bit set (a Python int, a bit per cell the team has
    seen), so that :meth:`terms` counts a pair's common cells with one AND and popcount:
    O(n²) machine-word work per step, where keeping pair counts per learned cell cost O(n)
    Python steps per cell, O(n³) per step (a third of the world's step at 64 UAVs). It
    equals ``belief_divergence(masks)``."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.cells: list[set[tuple[int, int]]] = [set() for _ in range(n)]
        self._bit: dict[tuple[int, int], int] = {}  # cell -> its bit, in the order first seen
        self._bits = [0] * n

    def learn(self, uav: int, cell: tuple[int, int]) -> None:
        known = self.cells[uav]
        if cell in known:
            return
        known.add(cell)
        bit = self._bit.get(cell)
        if bit is None:
            bit = self._bit[cell] = 1 << len(self._bit)
        self._bits[uav] |= bit

    def masks(self, width: int, height: int) -> list[np.ndarray]:
        """Each UAV's known cells as a (width, height) bool mask."""
        out = []
        for cells in self.cells:
            mask = np.zeros((width, height), dtype=bool)
            for x, y in cells:
                mask[x, y] = True
            out.append(mask)
        return out

    def divergence(self) -> tuple[float, float]:
        """:func:`belief_divergence` of the UAVs' current knowledge, from the counts."""
        return divergence_from_terms(self.terms())

    def terms(self) -> tuple[list[float], list[float]]:
        """The terms whose means :meth:`divergence` is (one Jaccard distance per pair, one gap
        per UAV): cheap to keep per step, the means taken once at the end."""
        total = len(self._bit)
        if total == 0 or self.n < 2:
            return [], []
        counts = [len(c) for c in self.cells]
        bits = self._bits
        pairs = []
        for i in range(self.n):
            for j in range(i + 1, self.n):
                both = (bits[i] & bits[j]).bit_count()
                either = counts[i] + counts[j] - both
                pairs.append((either - both) / either if either else 0.0)
        return pairs, [(total - c) / total for c in counts]


def divergence_from_terms(terms: tuple[list[float], list[float]]) -> tuple[float, float]:
    """``(divergence, knowledge_gap)`` from :meth:`Knowledge.terms`: the means of its terms."""
    pairs, gaps = terms
    return (float(np.mean(pairs)), float(np.mean(gaps))) if pairs else (0.0, 0.0)


def divergence_summary(series: list[tuple[float, float]]) -> dict[str, Any]:
    """The ``beliefs`` section from one ``(divergence, knowledge_gap)`` per step."""
    div = [d for d, _ in series] or [0.0]
    gap = [g for _, g in series] or [0.0]
    return {
        "divergence_mean": round(float(np.mean(div)), 4),
        "divergence_max": round(max(div), 4),
        "knowledge_gap_mean": round(float(np.mean(gap)), 4),
        "knowledge_gap_final": round(gap[-1], 4),
        "knowledge_gap_series": [round(g, 4) for g in gap],
    }


def relay_summary(relay: Relay[Any], end_step: int) -> dict[str, Any]:
    """The ``messages`` section of results: totals, per-link counts and timing, and every
    message's record (shared by the in-process runner and the ROS world node)."""
    return {
        "totals": relay.totals(),
        "links": relay.to_dict(end_step),
        "records": relay.records_to_dict(),
    }


def build_result(
    scenario: Scenario,
    name: str,
    world: World,
    trajectories: list[list[list[int]]],
    with_bounds: bool,
    distributions: list[np.ndarray] | None,
    messages: dict[str, Any] | None,
) -> MissionResult:
    """The :class:`MissionResult` of a finished world (the mission engine's); its ``timing``
    is the driver's to fill."""
    pub = scenario.public
    steps = max(world.found_step.values(), default=0) if world.all_found else pub.k_max
    targets = [
        {
            "id": t.peak,
            "priority": t.priority,
            "cell": to_paper(t.cell),
            "found_step": world.found_step.get(t.peak),
            "found_by": world.found_by.get(t.peak),
        }
        for t in scenario.truth.targets
    ]
    return MissionResult(
        scenario=pub.name,
        seed=scenario.seed,
        planner=name,
        steps=steps,
        k_max=pub.k_max,
        all_found=world.all_found,
        credits=world.credits,
        max_credits=sum(t.priority for t in scenario.truth.targets),
        targets=targets,
        trajectories=trajectories,
        bounds=mission_bounds(scenario, distributions) if with_bounds else {},
        messages=messages,
    )


def planner_timing(plan_seconds: list[float], n_vehicles: int) -> dict[str, float]:
    """Planning time per step (``plan_seconds``: one entry per step, seconds), in ms."""
    ms = np.array(plan_seconds) * 1e3 if plan_seconds else np.zeros(1)
    return {
        "planner_ms_per_step_mean": round(float(ms.mean()), 4),
        "planner_ms_per_step_p99": round(float(np.percentile(ms, 99)), 4),
        "planner_ms_per_vehicle_step_mean": round(float(ms.mean()) / max(n_vehicles, 1), 4),
    }
