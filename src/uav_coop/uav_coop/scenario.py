"""Scenario model: load and validate a YAML scenario, split it into public info and truth.

Scenario files and reports use the paper's coordinates: cells are 1-based ``[x, y]`` with
``1 <= x <= width``, so the default prior peaks (6,46), (50,6), (40,40) lie on the 50x50
grid. Inside the library cells are 0-based; this module is the one place that converts.
Headings in files are degrees counter-clockwise from +x, multiples of 45.

The split enforces who may know what: planners are built from :class:`PublicInfo` (grid,
prior, team, horizon) only; the true target cells live in :class:`Truth`, which only the
world and the bounds read.
"""

from __future__ import annotations

import itertools
import math
import reprlib
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from uav_coop import safe_yaml
from uav_coop import scenario_fields as fields
from uav_coop.comms.channels import CommsSpec, DelaySpec, GilbertElliottSpec, PathLossSpec
from uav_coop.estimation.teammates import POLICIES, TeammateModel
from uav_coop.model import (
    REPEAT_POLICIES,
    GroundSpec,
    PopupEvent,
    PublicInfo,
    Scenario,
    TargetSpec,
    TransitSpec,
    Truth,
    VehicleSpec,
    to_paper,
)
from uav_coop.search.kinematics import Cell, quantize_heading
from uav_coop.search.maps import Peak
from uav_coop.search.planners import PlannerOptionError, available_planners, create_planner, es_horizon

#: Fields of earlier scenario files that now have another name: refused, naming the new one.
RENAMED = {"algorithm": "planner"}

#: What a scenario file may be: its size, the nodes it expands to, its nesting and aliases.
YAML_LIMITS = safe_yaml.YamlLimits()

#: Built-in scenarios, loadable by name instead of a path.
BUILTIN_SCENARIOS = ("default", "lossy", "relay", "transit", "ingress")


class ScenarioError(ValueError):
    """A scenario that cannot be used. ``problems`` lists ``field: what is wrong`` lines."""

    def __init__(self, source: str, problems: list[str]) -> None:
        self.source = source
        self.problems = problems
        lines = "\n".join(f"  {p}" for p in problems)
        super().__init__(f"invalid scenario {source}:\n{lines}")


def load_scenario(spec: str | Path) -> Scenario:
    """Load a scenario by built-in name (``default``) or path. Raises :class:`ScenarioError`."""
    text: str
    if isinstance(spec, str) and spec in BUILTIN_SCENARIOS:
        source = f"<builtin {spec}>"
        text = resources.files("uav_coop.scenarios").joinpath(f"{spec}.yaml").read_text()
    else:
        path = Path(spec)
        source = str(path)
        if not path.exists():
            hint = f" (built-in scenarios: {', '.join(BUILTIN_SCENARIOS)})"
            raise ScenarioError(source, [f"file not found{hint}"])
        if path.is_dir():
            raise ScenarioError(source, ["is a directory, not a scenario file"])
        if not path.is_file():  # a FIFO or a device would be read forever
            raise ScenarioError(source, ["is not a regular file"])
        try:
            with path.open("rb") as fh:  # at most one byte more than a scenario may have
                raw = fh.read(YAML_LIMITS.max_bytes + 1)
            if len(raw) > YAML_LIMITS.max_bytes:
                raise ScenarioError(source, [f"is more than the {YAML_LIMITS.max_bytes} bytes a scenario may have"])
            text = raw.decode("utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ScenarioError(source, [f"cannot be read: {exc}"]) from None
    try:
        data = safe_yaml.load(text, YAML_LIMITS)
    except safe_yaml.YamlLimitError as exc:
        raise ScenarioError(source, [str(exc)]) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ScenarioError(source, [f"{where}not valid YAML: {problem}"]) from None
    return parse_scenario(data, source)


class _Checker:
    """Collects every problem of a scenario document, each naming its field."""

    def __init__(self) -> None:
        self.problems: list[str] = []

    def fail(self, where: str, message: str) -> None:
        self.problems.append(f"{where}: {message}")

    def mapping(self, value: Any, where: str, allowed: set[str]) -> dict[str, Any] | None:
        if not isinstance(value, dict):
            self.fail(where, f"must be a mapping, got {_describe(value)}")
            return None
        for key in value:
            name = f"{where}.{key}" if where else str(key)
            if key not in allowed and name in RENAMED:
                self.fail(name, f"renamed: write {RENAMED[name]} (one name per concept)")
            elif key not in allowed:
                self.fail(name, f"unknown field (allowed: {', '.join(sorted(allowed))})")
        return value

    def integer(self, value: Any, where: str, minimum: int | None = None, maximum: int | None = None) -> int | None:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(where, f"must be an integer, got {_describe(value)}")
            return None
        if minimum is not None and value < minimum:
            self.fail(where, f"must be at least {minimum}, got {value}")
            return None
        if maximum is not None and value > maximum:
            self.fail(where, f"must be at most {maximum}, got {value}")
            return None
        return value

    def count(self, value: list[Any], where: str, maximum: int) -> bool:
        """Whether a list is short enough; if not, says so once (its items are not checked)."""
        if len(value) > maximum:
            self.fail(where, f"lists {len(value)} items, more than the {maximum} a scenario may have")
            return False
        return True

    def number(self, value: Any, where: str, positive: bool = False) -> float | None:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            self.fail(where, f"must be a finite number, got {_describe(value)}")
            return None
        if positive and value <= 0:
            self.fail(where, f"must be positive, got {value}")
            return None
        return float(value)

    def cell(self, value: Any, where: str, width: int | None, height: int | None) -> Cell | None:
        if (
            not isinstance(value, list | tuple)
            or len(value) != 2
            or any(isinstance(v, bool) or not isinstance(v, int) for v in value)
        ):
            self.fail(where, f"must be a cell [x, y] of two integers, got {_describe(value)}")
            return None
        x, y = int(value[0]), int(value[1])
        if width is not None and height is not None and not (1 <= x <= width and 1 <= y <= height):
            self.fail(
                where, f"({x}, {y}) is outside the {width}x{height} grid (cells run from (1, 1) to ({width}, {height}))"
            )
            return None
        return (x - 1, y - 1)

    def heading(self, value: Any, where: str) -> int | None:
        degrees = self.number(value, where)
        if degrees is None:
            return None
        if degrees % 45 != 0:
            self.fail(where, f"must be a multiple of 45 degrees, got {value}")
            return None
        return int(degrees // 45) % 8


def _probability(check: _Checker, value: Any, where: str) -> float | None:
    p = check.number(value, where)
    if p is not None and not 0.0 <= p <= 1.0:
        check.fail(where, f"must be a probability in [0, 1], got {p:g}")
        return None
    return p


def _parse_comms(raw: Any, check: _Checker, section_name: str = "comms") -> CommsSpec:
    """The ``comms`` section (all optional; absent: perfect links); ``ground.comms`` has the
    same fields (``section_name`` names it in errors)::

    comms:
      range: 15                 # disk radius, cells (null: unlimited)
      loss: 0.1                 # Bernoulli loss probability per message
      gilbert_elliott: {p_good_to_bad: 0.05, p_bad_to_good: 0.25, loss_good: 0.0, loss_bad: 0.9}
      path_loss: {tx_power_dbm: 20, reference_loss_db: 40, reference_distance_m: 1, exponent: 2.7,
                  shadowing_sigma_db: 4, noise_floor_dbm: -95, cell_size_m: 10}
      delay: {min_steps: 0, max_steps: 2}   # uniform integer delay; equal bounds: fixed
      bandwidth_bytes_per_step: 400         # per directed link
    """
    if raw is None or check.mapping(raw, section_name, fields.names("comms")) is None:
        return CommsSpec()
    radius = math.inf
    if raw.get("range") is not None:
        r = check.number(raw["range"], f"{section_name}.range", positive=True)
        radius = math.inf if r is None else r
    loss = _probability(check, raw.get("loss", 0.0), f"{section_name}.loss")

    ge = None
    if raw.get("gilbert_elliott") is not None:
        where = f"{section_name}.gilbert_elliott"
        keys = ("p_good_to_bad", "p_bad_to_good", "loss_good", "loss_bad")
        section = check.mapping(raw["gilbert_elliott"], where, set(keys))
        if section is not None:
            for key in keys[:2]:
                if key not in section:
                    check.fail(f"{where}.{key}", "is required")
            defaults = {"loss_good": 0.0, "loss_bad": 1.0}
            values = {k: _probability(check, section.get(k, defaults.get(k)), f"{where}.{k}") for k in keys}
            if all(v is not None for v in values.values()):
                if values["p_good_to_bad"] + values["p_bad_to_good"] == 0:  # type: ignore[operator]
                    check.fail(where, "p_good_to_bad and p_bad_to_good cannot both be 0 (the chain never moves)")
                else:
                    ge = GilbertElliottSpec(**values)  # type: ignore[arg-type]

    path_loss = None
    if raw.get("path_loss") is not None:
        where = f"{section_name}.path_loss"
        names = set(PathLossSpec.__dataclass_fields__)
        section = check.mapping(raw["path_loss"], where, names)
        if section is not None:
            ok = True
            for key, value in section.items():
                if key not in names:
                    ok = False
                    continue
                positive = key in ("reference_distance_m", "exponent", "cell_size_m")
                number = check.number(value, f"{where}.{key}", positive=positive)
                if number is None:
                    ok = False
                elif key == "shadowing_sigma_db" and number < 0:
                    check.fail(f"{where}.{key}", f"must be at least 0, got {number:g}")
                    ok = False
            if ok:
                path_loss = PathLossSpec(**{k: float(v) for k, v in section.items()})

    delay = None
    if raw.get("delay") is not None:
        where = f"{section_name}.delay"
        section = check.mapping(raw["delay"], where, fields.names("comms.delay"))
        if section is not None:
            most = fields.MAX_DELAY_STEPS
            lo = check.integer(section.get("min_steps", 0), f"{where}.min_steps", minimum=0, maximum=most)
            hi = check.integer(
                section.get("max_steps", lo if lo is not None else 0), f"{where}.max_steps", minimum=0, maximum=most
            )
            if lo is not None and hi is not None:
                if hi < lo:
                    check.fail(f"{where}.max_steps", f"must be at least min_steps ({lo}), got {hi}")
                else:
                    delay = DelaySpec(lo, hi)

    bandwidth = None
    if raw.get("bandwidth_bytes_per_step") is not None:
        bandwidth = check.integer(
            raw["bandwidth_bytes_per_step"], f"{section_name}.bandwidth_bytes_per_step", minimum=1
        )

    return CommsSpec(radius, 0.0 if loss is None else loss, ge, path_loss, delay, bandwidth)


def _parse_ground(
    raw: Any, check: _Checker, width: int | None, height: int | None, comms: CommsSpec
) -> GroundSpec | None:
    """The ``ground`` section (absent: no ground station)::

    ground:
      cell: [25, 25]            # where the station stands, 1-based; it never moves
      comms: {range: 30, gilbert_elliott: {...}}   # its links' model (fields as in comms);
                                                   # absent: the same as the UAV links
      repeat: freshest          # freshest (default) | once: see uav_coop.sim.ground.GroundStation
    """

    if raw is None or check.mapping(raw, "ground", fields.names("ground")) is None:
        return None
    repeat = raw.get("repeat", "freshest")
    if repeat not in REPEAT_POLICIES:
        check.fail("ground.repeat", f"must be one of {', '.join(REPEAT_POLICIES)}, got {_describe(repeat)}")
        repeat = "freshest"
    if "cell" not in raw:
        check.fail("ground.cell", "is required")
        return None
    cell = check.cell(raw["cell"], "ground.cell", width, height)
    links = comms if raw.get("comms") is None else _parse_comms(raw["comms"], check, "ground.comms")
    return None if cell is None else GroundSpec(cell, links, repeat)


def _point(
    check: _Checker, value: Any, where: str, width: int | None, height: int | None
) -> tuple[float, float] | None:
    """A point ``[x, y]`` in the paper's coordinates (cells, may be fractional) → 0-based."""
    if not isinstance(value, list | tuple) or len(value) != 2:
        check.fail(where, f"must be a point [x, y], got {_describe(value)}")
        return None
    x = check.number(value[0], f"{where}[0]")
    y = check.number(value[1], f"{where}[1]")
    if x is None or y is None:
        return None
    if width is not None and height is not None and not (1 <= x <= width and 1 <= y <= height):
        check.fail(where, f"({x:g}, {y:g}) is outside the {width}x{height} grid")
        return None
    return (x - 1, y - 1)


def _hazard_value(check: _Checker, value: Any, where: str, kind: str, positive: bool = False) -> float | None:
    """A hostile area's ``intensity`` or ``radius``, in its range (scenario_fields)."""
    number = check.number(value, where)
    if number is None:
        return None
    problem = fields.hazard_problem(kind, number, positive)
    if problem is not None:
        check.fail(where, problem)
        return None
    return number


#: The foraging gains a scenario may set (``transit.foraging``), each with whether it must be
#: positive (else >= 0): uav_coop.planning.foraging.ForagingConfig's fields.
FORAGING_GAINS = {
    "k_p": False,
    "k_v": False,
    "k_r": False,
    "r_s": True,
    "k_f": False,
    "risk_weight": False,
    "lookahead": True,
    "arrival_radius": True,
    "sensing_sigma": False,
}


def _parse_transit(raw: Any, check: _Checker, width: int | None, height: int | None, n: int) -> TransitSpec | None:
    """The ``transit`` section (absent: a search-only mission)::

    transit:
      goals: [[48, 10], [48, 20]]             # one destination cell per vehicle, 1-based
      hostile: [{centre: [25, 25], intensity: 0.3, radius: 5}]      # known threats
      popup_areas: [{centre: [30, 12], probability: 0.5, intensity: 0.6, radius: 4}]
      popup: {centre: [30, 12], intensity: 0.8, radius: 4, step: 20, detect_range: 8}
      dubins: {speed: 0.5, min_turn_radius: 1.5}   # cells per step, cells
      lambdas: [0.5, 0.5]                     # Pareto coefficients, each in (0, 1)
      max_steps: 400
      foraging: {k_r: 3.0, sensing_sigma: 0.1}  # eq. 3's gains (FORAGING_GAINS), all optional
    """
    if raw is None or check.mapping(raw, "transit", fields.names("transit")) is None:
        return None
    ok = True
    goals: list[Cell] = []
    raw_goals = raw.get("goals")
    if not isinstance(raw_goals, list) or len(raw_goals) != n:
        check.fail("transit.goals", f"must list one goal cell per vehicle ({n}), got {_describe(raw_goals)}")
        ok = False
    else:
        for k, g in enumerate(raw_goals):
            cell = check.cell(g, f"transit.goals[{k}]", width, height)
            ok = ok and cell is not None
            if cell is not None:
                goals.append(cell)

    def areas(key: str, keys: tuple[str, ...]) -> list[tuple[Any, ...]]:
        nonlocal ok
        out: list[tuple[Any, ...]] = []
        items = raw.get(key, [])
        if not isinstance(items, list):
            check.fail(f"transit.{key}", f"must be a list, got {_describe(items)}")
            ok = False
            return out
        for k, item in enumerate(items):
            where = f"transit.{key}[{k}]"
            if check.mapping(item, where, set(keys)) is None:
                ok = False
                continue
            missing = [f for f in keys if f not in item]
            for f in missing:
                check.fail(f"{where}.{f}", "is required")
            centre = _point(check, item.get("centre"), f"{where}.centre", width, height) if "centre" in item else None
            values: list[float | None] = []
            for f in keys[1:]:
                if f not in item:
                    values.append(None)
                elif f == "probability":
                    values.append(_probability(check, item[f], f"{where}.{f}"))
                else:
                    values.append(_hazard_value(check, item[f], f"{where}.{f}", f))
            if centre is None or any(v is None for v in values) or missing:
                ok = False
                continue
            out.append((centre, *values))
        return out

    hostile = areas("hostile", ("centre", "intensity", "radius"))
    popup_areas = areas("popup_areas", ("centre", "probability", "intensity", "radius"))
    popup = None
    if raw.get("popup") is not None:
        e = raw["popup"]
        keys = ("centre", "intensity", "radius", "step", "detect_range")
        if check.mapping(e, "transit.popup", fields.names("transit.popup")) is None:
            ok = False
        else:
            for f in keys:
                if f not in e:
                    check.fail(f"transit.popup.{f}", "is required")
                    ok = False
            if ok:
                centre = _point(check, e["centre"], "transit.popup.centre", width, height)
                intensity = _hazard_value(check, e["intensity"], "transit.popup.intensity", "intensity", positive=True)
                radius = _hazard_value(check, e["radius"], "transit.popup.radius", "radius")
                step = check.integer(e["step"], "transit.popup.step", minimum=0, maximum=fields.MAX_STEPS)
                detect = check.number(e["detect_range"], "transit.popup.detect_range", positive=True)
                if None in (centre, intensity, radius, step, detect):
                    ok = False
                else:
                    popup = PopupEvent(centre, intensity, radius, step, detect)  # type: ignore[arg-type]
    speed, radius_min = 0.5, 1.5
    if raw.get("dubins") is not None:
        d = raw["dubins"]
        if check.mapping(d, "transit.dubins", fields.names("transit.dubins")) is None:
            ok = False
        else:
            sp = check.number(d.get("speed", speed), "transit.dubins.speed", positive=True)
            rm = check.number(d.get("min_turn_radius", radius_min), "transit.dubins.min_turn_radius", positive=True)
            if sp is None or rm is None:
                ok = False
            else:
                speed, radius_min = sp, rm
    lambdas: tuple[float, ...] = tuple([1.0 / max(n, 1)] * n)
    if raw.get("lambdas") is not None:
        lam = raw["lambdas"]
        if not isinstance(lam, list) or len(lam) != n:
            check.fail("transit.lambdas", f"must list one coefficient per vehicle ({n}), got {_describe(lam)}")
            ok = False
        else:
            values = [check.number(v, f"transit.lambdas[{k}]") for k, v in enumerate(lam)]
            for k, v in enumerate(values):
                if v is not None and not 0 < v < 1:
                    check.fail(f"transit.lambdas[{k}]", f"must be in (0, 1) (seed 000 eq. 1), got {v:g}")
                    ok = False
            if ok and all(v is not None for v in values):
                lambdas = tuple(float(v) for v in values)  # type: ignore[arg-type]
    max_steps = check.integer(raw.get("max_steps", 400), "transit.max_steps", minimum=1, maximum=fields.MAX_STEPS)
    foraging: list[tuple[str, float]] = []
    if raw.get("foraging") is not None:
        gains = raw["foraging"]
        if check.mapping(gains, "transit.foraging", set(FORAGING_GAINS)) is None:
            ok = False
        else:
            for name in sorted(set(gains) & set(FORAGING_GAINS)):  # unknown names: failed above
                value = check.number(gains[name], f"transit.foraging.{name}", positive=FORAGING_GAINS[name])
                if value is None:
                    ok = False
                elif value < 0:
                    check.fail(f"transit.foraging.{name}", f"must be >= 0, got {value:g}")
                    ok = False
                else:
                    foraging.append((name, value))
    if not ok or max_steps is None:
        return None
    return TransitSpec(
        tuple(goals),
        tuple(hostile),
        tuple(popup_areas),
        popup,
        speed,
        radius_min,
        lambdas,
        max_steps,
        tuple(foraging),
    )


def _parse_teammates(raw: Any, check: _Checker) -> TeammateModel:
    """The ``teammates`` section (all optional; absent: naive)::

    teammates:
      policy: olfo              # naive | olfo
      thresholds: [1, 3, 6, 12] # fuzzy interval states l_1..l_max, steps (seed 000 eq. 5)
      max_order: 2              # Markov chain orders considered
      order: null               # fixed order, or null: chosen from data (BIC)
      predicted_sites: false    # OLFO: predicted coverage also lowers D
    """
    if raw is None or check.mapping(raw, "teammates", fields.names("teammates")) is None:
        return TeammateModel()
    default = TeammateModel()
    policy = raw.get("policy", default.policy)
    if policy not in POLICIES:
        check.fail("teammates.policy", f"must be one of {', '.join(POLICIES)}, got {_describe(policy)}")
        policy = default.policy
    thresholds = default.thresholds
    if "thresholds" in raw:
        values = raw["thresholds"]
        if not isinstance(values, list) or not values:
            check.fail("teammates.thresholds", f"must be a non-empty list of numbers, got {_describe(values)}")
        elif check.count(values, "teammates.thresholds", fields.MAX_THRESHOLDS):
            numbers = [check.number(v, f"teammates.thresholds[{i}]", positive=True) for i, v in enumerate(values)]
            if all(n is not None for n in numbers):
                if any(b <= a for a, b in itertools.pairwise(numbers)):  # type: ignore[operator]
                    check.fail("teammates.thresholds", f"must increase strictly, got {values}")  # at most 32 items
                else:
                    thresholds = tuple(float(n) for n in numbers)  # type: ignore[arg-type]
    max_order = check.integer(
        raw.get("max_order", default.max_order), "teammates.max_order", minimum=1, maximum=fields.MAX_ORDER
    )
    max_order = default.max_order if max_order is None else max_order
    order = raw.get("order")
    if order is not None:
        order = check.integer(order, "teammates.order", minimum=0)
        if order is not None and order > max_order:
            check.fail("teammates.order", f"must be at most max_order ({max_order}), got {order}")
            order = None
    sites = raw.get("predicted_sites", default.predicted_sites)
    if not isinstance(sites, bool):
        check.fail("teammates.predicted_sites", f"must be true or false, got {_describe(sites)}")
        sites = default.predicted_sites
    return TeammateModel(policy, thresholds, max_order, order, predicted_sites=sites)


_SHORT = reprlib.Repr()  # Python 3.11's Repr takes no keyword arguments
_SHORT.maxlevel, _SHORT.maxlist, _SHORT.maxdict, _SHORT.maxstring, _SHORT.maxother = 2, 4, 4, 30, 30


def _describe(value: Any) -> str:
    if value is None:
        return "nothing"
    text = _SHORT.repr(value)  # bounded: never the repr of a whole expansion
    return f"{type(value).__name__} {text if len(text) <= 40 else text[:37] + '...'}"


def parse_scenario(data: Any, source: str = "<memory>") -> Scenario:
    """Validate a parsed scenario document. Raises :class:`ScenarioError` listing every problem."""

    check = _Checker()
    doc = check.mapping(data, "", fields.names())
    if doc is None:
        raise ScenarioError(source, check.problems)
    for required in ("grid", "vehicles", "prior", "targets"):
        if doc.get(required) is None:  # `grid:` with nothing after it is missing too
            check.fail(required, "is required")

    name = doc.get("name", Path(source).stem if not source.startswith("<") else "scenario")
    if not isinstance(name, str) or not name:
        check.fail("name", f"must be a non-empty string, got {_describe(name)}")
        name = "scenario"

    width = height = None
    grid = doc.get("grid")
    if grid is not None and check.mapping(grid, "grid", fields.names("grid")) is not None:
        for key in ("width", "height"):
            if key not in grid:
                check.fail(f"grid.{key}", "is required")
        side = fields.MAX_GRID_SIDE
        width = check.integer(grid.get("width", 0), "grid.width", minimum=2, maximum=side) if "width" in grid else None
        height = (
            check.integer(grid.get("height", 0), "grid.height", minimum=2, maximum=side) if "height" in grid else None
        )
        if width is not None and height is not None and width * height > fields.MAX_GRID_CELLS:
            check.fail(
                "grid",
                f"{width}x{height} is {width * height} cells, "
                f"more than the {fields.MAX_GRID_CELLS} a scenario may have",
            )
            width = height = None

    vehicles: list[VehicleSpec] = []
    raw_vehicles = doc.get("vehicles")
    if raw_vehicles is not None:
        if not isinstance(raw_vehicles, list) or not raw_vehicles:
            check.fail("vehicles", f"must be a non-empty list, got {_describe(raw_vehicles)}")
        elif check.count(raw_vehicles, "vehicles", fields.MAX_VEHICLES):
            starts: dict[Cell, int] = {}
            for i, raw in enumerate(raw_vehicles):
                where = f"vehicles[{i}]"
                if check.mapping(raw, where, fields.names("vehicles[]")) is None:
                    continue
                if "start" not in raw:
                    check.fail(f"{where}.start", "is required")
                    continue
                start = check.cell(raw["start"], f"{where}.start", width, height)
                if start is not None and start in starts:
                    # Two UAVs on one cell have collided before they start.
                    check.fail(f"{where}.start", f"the same cell as vehicles[{starts[start]}].start")
                    start = None
                elif start is not None:
                    starts[start] = i
                heading = check.heading(raw.get("heading", 0), f"{where}.heading")
                if start is not None and heading is not None:
                    vehicles.append(VehicleSpec(start, heading))

    peaks: list[Peak] = []
    prior = doc.get("prior")
    if prior is not None and check.mapping(prior, "prior", fields.names("prior")) is not None:
        raw_peaks = prior.get("peaks")
        if not isinstance(raw_peaks, list) or not raw_peaks:
            check.fail("prior.peaks", f"must be a non-empty list, got {_describe(raw_peaks)}")
        elif check.count(raw_peaks, "prior.peaks", fields.MAX_TARGETS):
            for i, raw in enumerate(raw_peaks):
                where = f"prior.peaks[{i}]"
                if check.mapping(raw, where, fields.names("prior.peaks[]")) is None:
                    continue
                for key in ("centre", "height"):
                    if key not in raw:
                        check.fail(f"{where}.{key}", "is required")
                if "centre" not in raw or "height" not in raw:
                    continue
                centre = check.cell(raw["centre"], f"{where}.centre", width, height)
                h = check.number(raw["height"], f"{where}.height", positive=True)
                v = check.number(raw.get("width", 4), f"{where}.width", positive=True)
                if centre is not None and h is not None and v is not None:
                    peaks.append(Peak(centre, h, v))

    targets: list[TargetSpec] = []
    raw_targets = doc.get("targets")
    n_peaks = len(prior.get("peaks") or []) if isinstance(prior, dict) and isinstance(prior.get("peaks"), list) else 0
    if raw_targets is not None:
        if not isinstance(raw_targets, list) or not raw_targets:
            check.fail("targets", f"must be a non-empty list, got {_describe(raw_targets)}")
        elif check.count(raw_targets, "targets", fields.MAX_TARGETS):
            if n_peaks and len(raw_targets) != n_peaks:
                check.fail("targets", f"needs one target per prior peak: {n_peaks} peaks, {len(raw_targets)} targets")
            seen_peaks: dict[int, int] = {}
            for i, raw in enumerate(raw_targets):
                where = f"targets[{i}]"
                if check.mapping(raw, where, fields.names("targets[]")) is None:
                    continue
                if "cell" not in raw:
                    check.fail(f"{where}.cell", "is required")
                    continue
                cell = check.cell(raw["cell"], f"{where}.cell", width, height)
                priority = check.integer(raw.get("priority", 1), f"{where}.priority", minimum=1)
                peak = check.integer(raw.get("peak", i), f"{where}.peak", minimum=0)
                if peak is not None and n_peaks and peak >= n_peaks:
                    check.fail(
                        f"{where}.peak", f"names peak {peak} but prior.peaks has {n_peaks} (indices 0..{n_peaks - 1})"
                    )
                    peak = None
                if peak is not None and peak in seen_peaks:
                    check.fail(f"{where}.peak", f"peak {peak} already has targets[{seen_peaks[peak]}]")
                    peak = None
                if peak is not None:
                    seen_peaks[peak] = i
                if cell is not None and priority is not None and peak is not None:
                    targets.append(TargetSpec(cell, priority, peak))
            cells = [t.cell for t in targets]
            if len(set(cells)) != len(cells):
                check.fail("targets", "two targets share a cell")

    default_k_max = None
    if width is not None and height is not None and vehicles:
        default_k_max = es_horizon(width, height, len(vehicles))
    if "k_max" not in doc and default_k_max is not None and default_k_max > fields.MAX_STEPS:
        check.fail(
            "k_max",
            f"the default (the exhaustive-search horizon, {default_k_max}) is more than {fields.MAX_STEPS}: give k_max",
        )
        default_k_max = None
    k_max = check.integer(doc.get("k_max", default_k_max or 1), "k_max", minimum=1, maximum=fields.MAX_STEPS)
    seed = check.integer(doc.get("seed", 0), "seed", minimum=0)

    planner = doc.get("planner", "mppp")
    known = available_planners()
    if not isinstance(planner, str) or planner.lower() not in known:
        check.fail("planner", f"unknown planner {planner!r} (available: {', '.join(known)})")
        planner = "mppp"
    options = doc.get("planner_options", {})
    if not isinstance(options, dict):
        check.fail("planner_options", f"must be a mapping, got {_describe(options)}")
        options = {}

    comms = _parse_comms(doc.get("comms"), check)
    teammates = _parse_teammates(doc.get("teammates"), check)
    resend_window = 0
    radio = doc.get("radio")
    if radio is not None and check.mapping(radio, "radio", fields.names("radio")) is not None:
        window = check.integer(
            radio.get("resend_window", 0), "radio.resend_window", minimum=0, maximum=fields.MAX_STEPS
        )
        resend_window = 0 if window is None else window
    ground = _parse_ground(doc.get("ground"), check, width, height, comms)
    transit = _parse_transit(doc.get("transit"), check, width, height, len(vehicles))

    if check.problems:
        raise ScenarioError(source, check.problems)
    assert width is not None and height is not None and k_max is not None and seed is not None
    targets.sort(key=lambda t: t.peak)
    priorities = tuple(t.priority for t in targets)
    public = PublicInfo(name, width, height, k_max, tuple(peaks), tuple(vehicles), len(targets), priorities)

    try:  # a planner option the planner does not take is a mistake in this file
        create_planner(planner, public, **options)
    except (PlannerOptionError, ValueError) as exc:
        raise ScenarioError(source, [f"planner_options: {exc}"]) from None
    return Scenario(
        public,
        Truth(tuple(targets)),
        planner.lower(),
        dict(options),
        seed,
        source,
        comms,
        teammates,
        resend_window,
        ground,
        transit,
    )


def border_team(width: int, height: int, m: int) -> list[dict[str, Any]]:
    """``vehicles`` entries (scenario-file form) for ``m`` vehicles spread evenly along the
    grid's border, counter-clockwise from (1, 1), each heading toward the grid centre."""

    w, h = width, height
    border = [(x, 0) for x in range(w)] + [(w - 1, y) for y in range(1, h)]
    border += [(x, h - 1) for x in range(w - 2, -1, -1)] + [(0, y) for y in range(h - 2, 0, -1)]
    cells = [border[(k * len(border)) // m] for k in range(m)]
    centre = ((w - 1) / 2, (h - 1) / 2)
    return [{"start": to_paper(c), "heading": 45 * quantize_heading(centre[0] - c[0], centre[1] - c[1])} for c in cells]


def scenario_to_dict(scenario: Scenario) -> dict[str, Any]:
    """The scenario as a document :func:`parse_scenario` accepts (paper coordinates)."""
    pub = scenario.public
    return {
        "name": pub.name,
        "grid": {"width": pub.width, "height": pub.height},
        "k_max": pub.k_max,
        "seed": scenario.seed,
        "planner": scenario.planner,
        "planner_options": dict(scenario.planner_options),
        "vehicles": [{"start": to_paper(v.start), "heading": v.heading * 45} for v in pub.vehicles],
        "prior": {"peaks": [{"centre": to_paper(p.centre), "height": p.height, "width": p.width} for p in pub.peaks]},
        "targets": [{"cell": to_paper(t.cell), "priority": t.priority, "peak": t.peak} for t in scenario.truth.targets],
        "comms": scenario.comms.to_dict(),
        "teammates": {
            "policy": scenario.teammates.policy,
            "thresholds": list(scenario.teammates.thresholds),
            "max_order": scenario.teammates.max_order,
            "order": scenario.teammates.order,
            "predicted_sites": scenario.teammates.predicted_sites,
        },
        "radio": {"resend_window": scenario.resend_window},
        **({} if scenario.ground is None else {"ground": scenario.ground.to_dict()}),
        **({} if scenario.transit is None else {"transit": scenario.transit.to_dict()}),
    }
