"""A recorded mission read back into the objects of ``results.json``.

:func:`load_result` rebuilds a :class:`~uav_coop.sim.results.MissionResult` from what the
bag's messages carry: the world's final ``MissionStatus`` (scenario, steps, k_max, credits,
targets found), its search ``Observation``\\ s (each UAV's trajectory, step by step, and
where and when each target was found: the first observation reporting it), the truth
markers (every target's cell) and the last
``LinkStats`` of every directed link (the radio's totals). The bag's custom data (what the
recorder was told) gives the seed, planner and teammate policy, the scenario's own where it
gave none. What no topic carries is left empty: ``bounds``, ``beliefs``, ``timing``, the
transit record and the per-link records. :data:`BAG_KEYS` are the ``results.json`` keys a
bag reproduces; for one mission, those of the bag and of ``results.json`` are equal.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from uav_coop.bag.rosbag2 import BagError, read_info, read_messages
from uav_coop.sim.results import MissionResult

__all__ = ["BAG_KEYS", "load_result", "same_as_results"]

#: The ``results.json`` keys a bag reproduces (``messages``: its ``totals`` only).
BAG_KEYS = (
    "scenario",
    "seed",
    "planner",
    "teammates",
    "steps",
    "k_max",
    "all_found",
    "credits",
    "max_credits",
    "targets",
    "vehicles",
    "messages.totals",
)
_SEARCH = 0  # Observation.PHASE_SEARCH
_STATE_DONE = 1  # MissionStatus.STATE_DONE
_COUNTS = (
    "sent",
    "delivered",
    "dropped_range",
    "dropped_loss",
    "dropped_bandwidth",
    "dropped_receiver_lost",
    "in_flight",
)


def _suffix(topic: str, namespace: str) -> str:
    return topic[len(namespace) :] if topic.startswith(namespace) else topic


def load_result(path: str | Path) -> MissionResult:
    """The mission a bag recorded (see the module's docstring for what it holds)."""
    info = read_info(path)
    ns = info.custom_data.get("namespace", "/").rstrip("/") + "/"
    status: Any = None
    trajectories: dict[int, dict[int, list[int]]] = {}
    found: dict[int, dict[str, Any]] = {}
    links: dict[tuple[int, int], Any] = {}
    truth_cells: dict[int, list[int]] = {}
    for m in read_messages(path):
        name, msg = _suffix(m.topic, ns), m.message
        if name == "mission_status":
            status = msg
        elif name.startswith("uav") and name.endswith("/observation") and msg.phase == _SEARCH:
            if msg.mission_over and msg.step in trajectories.get(msg.uav_id, {}):
                continue  # the farewell repeats the last pose
            trajectories.setdefault(msg.uav_id, {})[msg.step] = [msg.cell_x, msg.cell_y, msg.heading_deg]
            if msg.found_target >= 0 and msg.found_target not in found:
                found[msg.found_target] = {
                    "cell": [msg.cell_x, msg.cell_y],
                    "found_step": msg.step,
                    "found_by": msg.uav_id,
                }
        elif name == "link_stats":
            links[(msg.sender, msg.receiver)] = msg
        elif name == "world/markers":
            marks = {mk.id: mk for mk in msg.markers if mk.ns == "targets"}
            if marks:  # the search's truth markers: each target on its cell's centre
                truth_cells = {i: [round(mk.pose.position.x), round(mk.pose.position.y)] for i, mk in marks.items()}
    if status is None or status.state != _STATE_DONE:
        raise BagError(f"{info.path}: no final mission status (the recording ended before the mission did)")
    scenario = _scenario(info.custom_data.get("scenario", ""))
    seed = int(info.custom_data.get("seed", scenario.seed if scenario else -1))
    planner = info.custom_data.get("planner") or (scenario.planner if scenario else "")
    teammates = info.custom_data.get("teammates") or (scenario.teammates.policy if scenario else "")
    priorities = (
        {t.peak: (t.priority, [t.cell[0] + 1, t.cell[1] + 1]) for t in scenario.truth.targets} if scenario else {}
    )
    targets = []
    for ident in sorted(set(truth_cells) | set(found)):
        cell = found[ident]["cell"] if ident in found else truth_cells[ident]
        priority, scenario_cell = priorities.get(ident, (None, None))
        targets.append(
            {
                "id": ident,
                "priority": priority if scenario_cell == cell else None,
                "cell": cell,
                "found_step": found.get(ident, {}).get("found_step"),
                "found_by": found.get(ident, {}).get("found_by"),
            }
        )
    totals = {k: sum(int(getattr(s, k)) for s in links.values()) for k in _COUNTS}
    n = max(trajectories, default=-1) + 1
    return MissionResult(
        scenario=status.scenario,
        seed=seed,
        planner=planner,
        steps=int(status.step),
        k_max=int(status.k_max),
        all_found=int(status.targets_found) == int(status.targets_total),
        credits=int(status.credits),
        max_credits=int(status.max_credits),
        targets=targets,
        trajectories=[[pose for _, pose in sorted(trajectories.get(i, {}).items())] for i in range(n)],
        messages={"totals": totals} if links else None,
        teammates=teammates,
    )


def _scenario(name: str) -> Any:
    if not name:
        return None
    from uav_coop.scenario import ScenarioError, load_scenario

    try:
        return load_scenario(name)
    except (ScenarioError, OSError):
        return None


def _pick(doc: dict[str, Any], key: str) -> Any:
    for part in key.split("."):
        doc = doc.get(part) if isinstance(doc, dict) else None  # type: ignore[assignment]
    return doc


def same_as_results(bag_result: MissionResult, results: dict[str, Any]) -> list[str]:
    """The :data:`BAG_KEYS` on which a bag's mission and a ``results.json`` document differ
    (empty: they agree). Targets compare on what a bag knows of them: id, cell, found_step,
    found_by (a bag's priorities come from the scenario, when it can be loaded)."""
    ours = bag_result.to_dict()
    differ = []
    for key in BAG_KEYS:
        a, b = _pick(ours, key), _pick(results, key)
        if key == "targets":
            fields = ("id", "cell", "found_step", "found_by")
            b = [{f: t.get(f) for f in fields} for t in (b or [])]
            a = [{f: t.get(f) for f in fields} for t in (a or [])]
        if a != b:
            differ.append(key)
    return differ
