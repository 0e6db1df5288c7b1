"""The scenario file's fields as data: names, types, bounds, defaults and what each means.

One description serves three readers: the loader (:mod:`uav_coop.scenario`) takes each
section's allowed field names from it, :func:`json_schema` turns it into the JSON Schema
shipped as ``docs/scenario.schema.json`` (editors and other tools validate files with it),
and :func:`field_rows` into the field table of ``docs/scenarios.md``. What a schema cannot
say (a cell inside the grid, one goal per vehicle, one target per peak, strictly increasing
thresholds) the loader checks and its messages name.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

_UNSET: Any = object()

SCHEMA_ID = "https://uav-coop.example.org/scenario.schema.json"

# Limits of what one scenario may ask for: well above every study here, far below what
# exhausts a machine (a 2000 x 2000 grid's float maps take 32 MB each; planners keep several).
MAX_GRID_SIDE = 4000
MAX_GRID_CELLS = 4_000_000
MAX_VEHICLES = 256
MAX_TARGETS = 64
MAX_STEPS = 100_000
MAX_DELAY_STEPS = 1000
MAX_ORDER = 6
MAX_THRESHOLDS = 32
#: A hostile area's hazard: beyond this rate (1/cell) at the centre, survival through it is
#: nil (e^-100) anyway; a larger one only overflows the risk sums.
MAX_HAZARD_INTENSITY = 100.0
#: A hostile area's radius, cells: below a tenth of a cell it is no area (its Gaussian
#: underflows), above twice the largest grid it covers every grid alike.
MIN_AREA_RADIUS = 0.1
MAX_AREA_RADIUS = 2.0 * MAX_GRID_SIDE


def hazard_problem(kind: str, value: float, positive: bool = False) -> str | None:
    """What is wrong with a hostile area's ``intensity`` or ``radius`` (``kind``), if anything:
    the one range check of scenario files and of threats in messages."""
    if kind == "intensity":
        low_ok = value > 0 if positive else value >= 0
        if not (low_ok and value <= MAX_HAZARD_INTENSITY):
            low = "above 0" if positive else "at least 0"
            return f"must be {low} and at most {MAX_HAZARD_INTENSITY:g} (1/cell), got {value:g}"
        return None
    if not MIN_AREA_RADIUS <= value <= MAX_AREA_RADIUS:
        return f"must be from {MIN_AREA_RADIUS:g} to {MAX_AREA_RADIUS:g} cells, got {value:g}"
    return None


@dataclass(frozen=True)
class Field:
    """One field. ``kind``: object, array, integer, number, string, boolean, cell (1-based
    ``[x, y]`` integers), point (``[x, y]`` numbers, cells) or any."""

    kind: str
    doc: str
    required: bool = False
    default: Any = _UNSET
    minimum: float | None = None
    exclusive_minimum: float | None = None
    maximum: float | None = None
    exclusive_maximum: float | None = None
    multiple_of: int | None = None
    enum: tuple[Any, ...] | None = None
    nullable: bool = False
    fields: Mapping[str, Field] = field(default_factory=dict)
    open: bool = False  # an object whose keys are free (planner_options)
    items: Field | None = None
    min_items: int | None = None
    max_items: int | None = None


def _probability(doc: str, default: Any = _UNSET, required: bool = False) -> Field:
    return Field("number", doc, required=required, default=default, minimum=0.0, maximum=1.0)


def _positive(doc: str, default: Any = _UNSET, required: bool = False) -> Field:
    return Field("number", doc, required=required, default=default, exclusive_minimum=0.0)


def _comms(where: str) -> Field:
    return Field(
        "object",
        f"{where}: the channel models, composed in order range, bandwidth, loss models, delay; absent: perfect links",
        fields={
            "range": Field("number", "disk radius, cells; null: unlimited", exclusive_minimum=0.0, nullable=True),
            "loss": _probability("Bernoulli loss probability per message", 0.0),
            "gilbert_elliott": Field(
                "object",
                "bursty loss: a two-state Markov chain, one move per step",
                fields={
                    "p_good_to_bad": _probability("P(good → bad) per step", required=True),
                    "p_bad_to_good": _probability("P(bad → good) per step", required=True),
                    "loss_good": _probability("loss probability in the good state", 0.0),
                    "loss_bad": _probability("loss probability in the bad state", 1.0),
                },
            ),
            "path_loss": Field(
                "object",
                "log-distance path loss with log-normal shadowing; the SNR gives a BPSK bit error rate and "
                "the packet error rate follows from the message's size",
                fields={
                    "tx_power_dbm": Field("number", "transmit power, dBm", default=20.0),
                    "reference_loss_db": Field("number", "loss at the reference distance, dB", default=40.0),
                    "reference_distance_m": _positive("reference distance, m", 1.0),
                    "exponent": _positive("path-loss exponent", 2.7),
                    "shadowing_sigma_db": Field("number", "shadowing standard deviation, dB", default=4.0, minimum=0),
                    "noise_floor_dbm": Field("number", "noise floor, dBm", default=-95.0),
                    "cell_size_m": _positive("metres per cell", 10.0),
                },
            ),
            "delay": Field(
                "object",
                "uniform integer delay in steps (equal bounds: fixed); messages may overtake each other",
                fields={
                    "min_steps": Field("integer", "least delay, steps", default=0, minimum=0, maximum=MAX_DELAY_STEPS),
                    "max_steps": Field(
                        "integer", "largest delay, steps (at least min_steps)", minimum=0, maximum=MAX_DELAY_STEPS
                    ),
                },
            ),
            "bandwidth_bytes_per_step": Field("integer", "bytes per step per directed link", minimum=1),
        },
    )


_AREA = {
    "centre": Field("point", "centre [x, y], cells (1-based, may be fractional)", required=True),
    "intensity": Field(
        "number", "hazard rate at the centre, 1/cell", required=True, minimum=0.0, maximum=MAX_HAZARD_INTENSITY
    ),
    "radius": Field("number", "radius, cells", required=True, minimum=MIN_AREA_RADIUS, maximum=MAX_AREA_RADIUS),
}

FORAGING_DOC = {
    "k_p": "cohesion gain",
    "k_v": "alignment gain",
    "k_r": "Gaussian repulsion gain",
    "r_s": "repulsion range, cells",
    "k_f": "attraction to the reference point ahead",
    "risk_weight": "weight of the hazard gradient",
    "lookahead": "how far ahead on the reference the attraction point lies, cells",
    "arrival_radius": "distance to the goal that counts as arrived, cells",
    "sensing_sigma": "standard deviation of the foraging sensing errors",
}
#: Foraging gains that must be positive (the others: at least 0).
POSITIVE_GAINS = ("r_s", "lookahead", "arrival_radius")

SCENARIO = Field(
    "object",
    "a uav_coop scenario (YAML); cells are the paper's 1-based [x, y], headings degrees counter-clockwise from +x",
    fields={
        "name": Field("string", "the scenario's name (default: the file's stem)"),
        "description": Field("any", "free text; ignored"),
        "grid": Field(
            "object",
            "the search area",
            required=True,
            fields={
                "width": Field("integer", "cells along x", required=True, minimum=2, maximum=MAX_GRID_SIDE),
                "height": Field("integer", "cells along y", required=True, minimum=2, maximum=MAX_GRID_SIDE),
            },
        ),
        "k_max": Field(
            "integer",
            "mission horizon, steps (default: the exhaustive-search horizon for grid and team)",
            minimum=1,
            maximum=MAX_STEPS,
        ),
        "seed": Field("integer", "seed of every random choice (channels, sensing errors)", default=0, minimum=0),
        "planner": Field("string", "es | ppp | mppp | any registered planner", default="mppp"),
        "planner_options": Field("object", "the planner's keyword options, e.g. {assignment: fixed}", open=True),
        "vehicles": Field(
            "array",
            "the team, one entry per UAV (no two on one start cell)",
            required=True,
            min_items=1,
            max_items=MAX_VEHICLES,
            items=Field(
                "object",
                "one UAV",
                fields={
                    "start": Field("cell", "start cell [x, y]", required=True),
                    "heading": Field("integer", "start heading, degrees (multiple of 45)", default=0, multiple_of=45),
                },
            ),
        ),
        "prior": Field(
            "object",
            "the prior belief: a sum of Gaussian peaks (seed 001 eq. 2)",
            required=True,
            fields={
                "peaks": Field(
                    "array",
                    "the peaks",
                    required=True,
                    min_items=1,
                    max_items=MAX_TARGETS,
                    items=Field(
                        "object",
                        "one peak",
                        fields={
                            "centre": Field("cell", "centre [x, y]", required=True),
                            "height": _positive("height", required=True),
                            "width": _positive("width v, cells", 4.0),
                        },
                    ),
                )
            },
        ),
        "targets": Field(
            "array",
            "the truth: one target per peak",
            required=True,
            min_items=1,
            max_items=MAX_TARGETS,
            items=Field(
                "object",
                "one target",
                fields={
                    "cell": Field("cell", "where it is", required=True),
                    "priority": Field("integer", "credit for finding it", default=1, minimum=1),
                    "peak": Field("integer", "index of its prior peak (default: its own index)", minimum=0),
                },
            ),
        ),
        "comms": _comms("the UAV links"),
        "teammates": Field(
            "object",
            "how a UAV treats teammates between updates, and its update-time predictor (seed 000 §3)",
            fields={
                "policy": Field("string", "naive | olfo", default="naive", enum=("naive", "olfo")),
                "thresholds": Field(
                    "array",
                    "fuzzy interval states l_1..l_max, steps, strictly increasing (seed 000 eq. 5)",
                    default=[1, 3, 6, 12],
                    min_items=1,
                    max_items=MAX_THRESHOLDS,
                    items=_positive("a threshold, steps"),
                ),
                "max_order": Field(
                    "integer", "Markov chain orders considered", default=2, minimum=1, maximum=MAX_ORDER
                ),
                "order": Field(
                    "integer", "fixed order; null: chosen by BIC", minimum=0, maximum=MAX_ORDER, nullable=True
                ),
                "predicted_sites": Field("boolean", "OLFO: predicted coverage also lowers D", default=False),
            },
        ),
        "radio": Field(
            "object",
            "what a report carries",
            fields={
                "resend_window": Field(
                    "integer", "each report repeats the last W steps' readings", default=0, minimum=0, maximum=MAX_STEPS
                )
            },
        ),
        "ground": Field(
            "object",
            "a ground station that repeats what it hears (absent: none)",
            fields={
                "cell": Field("cell", "where it stands", required=True),
                "comms": _comms("its links (absent: the same as comms)"),
                "repeat": Field(
                    "string",
                    "freshest: each silent UAV's freshest report; once: each report once",
                    default="freshest",
                    enum=("freshest", "once"),
                ),
            },
        ),
        "transit": Field(
            "object",
            "ingress then search (seed 000 §4); absent: a search-only mission",
            fields={
                "goals": Field(
                    "array",
                    "one ingress cell per vehicle, where its search starts",
                    required=True,
                    items=Field("cell", "a goal"),
                ),
                "hostile": Field(
                    "array", "known hostile areas", default=[], items=Field("object", "one area", fields=dict(_AREA))
                ),
                "popup_areas": Field(
                    "array",
                    "where a pop-up threat may appear",
                    default=[],
                    items=Field(
                        "object",
                        "one area",
                        fields={
                            "centre": _AREA["centre"],
                            "probability": _probability("chance that it appears", required=True),
                            "intensity": _AREA["intensity"],
                            "radius": _AREA["radius"],
                        },
                    ),
                ),
                "popup": Field(
                    "object",
                    "the pop-up threat of this mission",
                    fields={
                        "centre": _AREA["centre"],
                        "intensity": Field(
                            "number",
                            "hazard rate at the centre, 1/cell",
                            required=True,
                            exclusive_minimum=0.0,
                            maximum=MAX_HAZARD_INTENSITY,
                        ),
                        "radius": _AREA["radius"],
                        "step": Field("integer", "when it appears, step", required=True, minimum=0, maximum=MAX_STEPS),
                        "detect_range": _positive("a UAV this close detects it, cells", required=True),
                    },
                ),
                "dubins": Field(
                    "object",
                    "the UAVs' kinematic limits",
                    fields={
                        "speed": _positive("cells per step", 0.5),
                        "min_turn_radius": _positive("cells", 1.5),
                    },
                ),
                "lambdas": Field(
                    "array",
                    "Pareto coefficients λ_j, one per vehicle, each in (0, 1) (seed 000 eq. 1; default equal)",
                    items=Field("number", "λ_j", exclusive_minimum=0.0, exclusive_maximum=1.0),
                ),
                "max_steps": Field("integer", "transit horizon, steps", default=400, minimum=1, maximum=MAX_STEPS),
                "foraging": Field(
                    "object",
                    "eq. 3's gains (seed 000), all optional",
                    fields={
                        name: (_positive(doc) if name in POSITIVE_GAINS else Field("number", doc, minimum=0.0))
                        for name, doc in FORAGING_DOC.items()
                    },
                ),
            },
        ),
    },
)


def section(path: str) -> Field:
    """The field at a dotted path (``ground.comms``, ``vehicles[]`` for an array's items)."""
    node = SCENARIO
    for part in (p for p in path.split(".") if p):
        name, many = (part[:-2], True) if part.endswith("[]") else (part, False)
        node = node.fields[name]
        if many:
            assert node.items is not None
            node = node.items
    return node


def names(path: str = "") -> set[str]:
    """The field names allowed in the object at ``path``."""
    return set(section(path).fields)


def _schema(f: Field) -> dict[str, Any]:
    out: dict[str, Any] = {"description": f.doc}
    if f.kind == "cell":
        out.update(type="array", items={"type": "integer", "minimum": 1}, minItems=2, maxItems=2)
    elif f.kind == "point":
        out.update(type="array", items={"type": "number", "minimum": 1}, minItems=2, maxItems=2)
    elif f.kind == "object":
        out["type"] = "object"
        if f.fields:
            out["properties"] = {k: _schema(v) for k, v in f.fields.items()}
            required = [k for k, v in f.fields.items() if v.required]
            if required:
                out["required"] = required
        out["additionalProperties"] = f.open
    elif f.kind == "array":
        out["type"] = "array"
        if f.items is not None:
            out["items"] = _schema(f.items)
        if f.min_items is not None:
            out["minItems"] = f.min_items
        if f.max_items is not None:
            out["maxItems"] = f.max_items
    elif f.kind != "any":
        out["type"] = f.kind
    for key, value in (
        ("minimum", f.minimum),
        ("exclusiveMinimum", f.exclusive_minimum),
        ("maximum", f.maximum),
        ("exclusiveMaximum", f.exclusive_maximum),
        ("multipleOf", f.multiple_of),
    ):
        if value is not None:
            out[key] = value
    if f.enum is not None:
        out["enum"] = list(f.enum)
    if f.default is not _UNSET:
        out["default"] = f.default
    if f.nullable and "type" in out:
        out["type"] = [out["type"], "null"]
    return out


def json_schema() -> dict[str, Any]:
    """The scenario file's JSON Schema (draft 2020-12)."""
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "$id": SCHEMA_ID, **_schema(SCENARIO)}


def _walk(f: Field, path: str) -> Iterator[tuple[str, Field]]:
    for name, sub in f.fields.items():
        here = f"{path}.{name}" if path else name
        yield here, sub
        if sub.kind == "object":
            yield from _walk(sub, here)
        elif sub.kind == "array" and sub.items is not None and sub.items.kind == "object":
            yield from _walk(sub.items, here + "[]")


def _bounds(f: Field) -> str:
    parts = []
    if f.minimum is not None:
        parts.append(f"≥ {f.minimum:g}")
    if f.exclusive_minimum is not None:
        parts.append(f"> {f.exclusive_minimum:g}")
    if f.maximum is not None:
        parts.append(f"≤ {f.maximum:g}")
    if f.exclusive_maximum is not None:
        parts.append(f"< {f.exclusive_maximum:g}")
    if f.multiple_of is not None:
        parts.append(f"multiple of {f.multiple_of}")
    if f.enum is not None:
        parts.append(" \\| ".join(map(str, f.enum)))
    if f.min_items:
        parts.append(f"at least {f.min_items} item{'s' if f.min_items > 1 else ''}")
    if f.max_items:
        parts.append(f"at most {f.max_items} items")
    if f.nullable:
        parts.append("or null")
    return ", ".join(parts)


def field_rows() -> str:
    """Every field as a Markdown table: path, type, required, default, bounds, meaning."""
    lines = ["| field | type | required | default | bounds | meaning |", "|---|---|---|---|---|---|"]
    for path, f in _walk(SCENARIO, ""):
        default = "" if f.default is _UNSET else f"`{f.default!r}`".replace("'", "")
        doc = f.doc.replace("|", "\\|")
        lines.append(f"| `{path}` | {f.kind} | {'yes' if f.required else ''} | {default} | {_bounds(f)} | {doc} |")
    return "\n".join(lines) + "\n"
