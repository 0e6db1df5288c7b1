"""The compiled hot paths equal the NumPy/SciPy paths they replace: the same floats, so the
same plans and the same missions."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import ndimage

from uav_coop.scenario import load_scenario
from uav_coop.search import compiled, maps
from uav_coop.sim.results import comparable
from uav_coop.sim.runner import run_mission

needs_numba = pytest.mark.skipif(not compiled.AVAILABLE, reason="numba is not installed")


@st.composite
def site_grids(draw, max_side=40):
    width = draw(st.integers(1, max_side))
    height = draw(st.integers(1, max_side))
    density = draw(st.sampled_from([0.0, 0.002, 0.02, 0.2, 0.7, 1.0]))
    grid = draw(arrays(np.float64, (width, height), elements=st.floats(0, 1))) < density
    cell = (draw(st.integers(0, width - 1)), draw(st.integers(0, height - 1)))
    grid[cell] = True  # at least one site, as eq. 10 needs
    return grid


@given(site_grids())
def test_the_compiled_edt_is_scipys_to_the_last_bit(sites):
    expected = ndimage.distance_transform_edt(~sites)
    assert np.array_equal(compiled.edt(sites), expected)
    assert np.array_equal(compiled._edt_py(sites), expected)  # the same algorithm, uncompiled


@given(site_grids())
def test_the_small_grid_edt_is_scipys_to_the_last_bit(sites):
    assert np.array_equal(maps.small_edt(sites), ndimage.distance_transform_edt(~sites))
    assert np.array_equal(maps.small_edt(sites.T), ndimage.distance_transform_edt(~sites.T))  # strides too


@given(site_grids(max_side=12))
def test_the_edt_is_the_brute_force_minimum(sites):
    xs, ys = np.nonzero(sites)
    gx, gy = np.indices(sites.shape)
    brute = np.sqrt(((gx[..., None] - xs) ** 2 + (gy[..., None] - ys) ** 2).min(axis=-1))
    assert np.array_equal(compiled.edt(sites), brute)
    assert np.array_equal(maps.small_edt(sites), brute)


def test_a_transposed_or_strided_grid_gives_the_same_distances():
    rng = np.random.default_rng(4)
    sites = rng.random((70, 90)) < 0.01
    assert np.array_equal(compiled.edt(sites.T), ndimage.distance_transform_edt(~sites.T))
    assert np.array_equal(compiled.edt(sites[::2, 1::3]), ndimage.distance_transform_edt(~sites[::2, 1::3]))


@needs_numba
@pytest.mark.parametrize("planner", ["ppp", "mppp"])
def test_missions_are_the_same_with_and_without_the_compiled_paths(monkeypatch, planner):
    scenario = load_scenario("default")
    calls = []
    monkeypatch.setattr(compiled, "MIN_CELLS", 1)  # every EDT of the 50x50 mission, compiled
    monkeypatch.setattr(compiled, "edt", lambda s, f=compiled.edt: calls.append(s.shape) or f(s))
    with_compiled = run_mission(scenario, planner, with_bounds=False).to_dict()
    assert calls, "the compiled EDT was not used"
    monkeypatch.setattr(compiled, "ENABLED", False)
    calls.clear()
    without = run_mission(scenario, planner, with_bounds=False).to_dict()
    assert not calls
    assert comparable(with_compiled) == comparable(without)


@needs_numba
def test_a_big_grid_plans_the_same_with_and_without_the_compiled_paths(monkeypatch):
    scenario = load_scenario("default")
    public = scenario.public
    big = replace(scenario, public=replace(public, width=130, height=130, k_max=40))
    assert big.public.width * big.public.height >= compiled.MIN_CELLS
    calls = []
    monkeypatch.setattr(compiled, "edt", lambda s, f=compiled.edt: calls.append(s.shape) or f(s))
    with_compiled = run_mission(big, "ppp", with_bounds=False).to_dict()
    assert (130, 130) in calls
    monkeypatch.setattr(compiled, "ENABLED", False)
    assert comparable(with_compiled) == comparable(run_mission(big, "ppp", with_bounds=False).to_dict())


@pytest.mark.processes
def test_the_environment_switch_selects_the_scipy_path():
    code = "from uav_coop.search import compiled; print(compiled.ENABLED)"
    env = {**os.environ, "UAV_COOP_COMPILED": "0"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    code = "import sys; from uav_coop.search import maps; print('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"  # a process on small grids never imports it


def test_distance_function_still_refuses_an_empty_site_grid():
    with pytest.raises(ValueError, match="at least one visited site"):
        maps.distance_function(np.zeros((40, 40), dtype=bool))


# --- the negotiation's choice: the nearest maximum and the vehicle that takes it ------------------


@st.composite
def merits_and_vehicles(draw):
    width, height = draw(st.integers(1, 30)), draw(st.integers(1, 30))
    levels = draw(st.sampled_from([1, 2, 4, 1000]))  # few levels: many tied maxima
    merit = draw(arrays(np.int64, (width, height), elements=st.integers(0, levels - 1))).astype(np.float64)
    if draw(st.booleans()):
        merit = np.sqrt(merit)  # D's values: roots of integers
    m = draw(st.integers(1, 6))
    cells = [(draw(st.integers(0, width - 1)), draw(st.integers(0, height - 1))) for _ in range(m)]
    return merit, cells


def reference_choice(merit, cells):
    """The NumPy path: ``maps.maxima``, then ``nearest_of`` (one vehicle) or
    ``planners._nearest_vehicle``."""
    from uav_coop.search.planners import VehicleState, _nearest_vehicle

    candidates, shape = maps.maxima(merit), merit.shape
    if len(cells) == 1:
        return maps.nearest_of(candidates, shape, cells)[0], 0
    vehicles = [VehicleState(k, c, 0) for k, c in enumerate(cells)]
    goal, vehicle = _nearest_vehicle(candidates, shape, vehicles)
    return goal, vehicle.vehicle_id


@given(merits_and_vehicles())
def test_the_compiled_choice_is_the_numpy_choice_ties_and_all(case):
    merit, cells = case
    px = np.array([c[0] for c in cells], dtype=np.int64)
    py = np.array([c[1] for c in cells], dtype=np.int64)
    x, y, k = compiled.nearest_maximum(merit, px, py)
    assert ((x, y), k) == reference_choice(merit, cells)
    assert compiled._nearest_maximum_py(merit, px, py) == (x, y, k)  # the Python fallback too


@needs_numba
@pytest.mark.parametrize("planner", ["ppp", "mppp"])
def test_small_grid_missions_are_the_same_with_the_compiled_choice(monkeypatch, planner):
    scenario = load_scenario("default")
    calls = []
    monkeypatch.setattr(compiled, "SMALL_GRIDS", True)
    monkeypatch.setattr(compiled, "nearest_maximum", lambda *a, f=compiled.nearest_maximum: calls.append(1) or f(*a))
    with_compiled = run_mission(scenario, planner, with_bounds=False).to_dict()
    assert calls, "the compiled choice was not used"
    monkeypatch.setattr(compiled, "SMALL_GRIDS", False)
    calls.clear()
    without = run_mission(scenario, planner, with_bounds=False).to_dict()
    assert not calls  # a single small mission does not load numba for it
    assert comparable(with_compiled) == comparable(without)


@needs_numba
def test_a_monte_carlo_task_turns_the_compiled_choice_on_and_its_rows_do_not_change(monkeypatch):
    from uav_coop.studies import montecarlo as mc

    base, config = load_scenario("default"), mc.MonteCarloConfig(n_configs=2, levels=(1.0,))
    monkeypatch.setattr(compiled, "SMALL_GRIDS", False)  # whatever an earlier task in this process did
    monkeypatch.setattr(compiled, "ENABLED", False)
    plain = mc.run_task(base, config, 1, 1.0)
    assert not compiled.SMALL_GRIDS  # switched off: the task cannot turn it on
    monkeypatch.setattr(compiled, "ENABLED", True)
    rows = mc.run_task(base, config, 1, 1.0)
    assert compiled.SMALL_GRIDS
    timing = [c for c in mc.TIMING_COLUMNS if c in rows[0]]
    strip = [{k: v for k, v in r.items() if k not in timing} for r in rows]
    assert strip == [{k: v for k, v in r.items() if k not in timing} for r in plain]


# --- the horizon planner's kernels -----------------------------------------------------------
@needs_numba
@given(st.integers(2, 30), st.integers(2, 30), st.data())
def test_the_compiled_search_backwards_is_scipys_dijkstra(width, height, data):
    from scipy.sparse.csgraph import dijkstra

    from uav_coop.search.bounds import state_graph

    n = 8 * width * height
    targets = data.draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=8, unique=True))
    limit = data.draw(st.sampled_from([0, 1, 5, 18, np.inf]))
    expected = dijkstra(
        state_graph(width, height).T.tocsr(), unweighted=True, indices=targets, min_only=True, limit=limit
    )
    assert np.array_equal(compiled.steps_to(width, height, targets, limit), expected)


@needs_numba
@given(st.integers(2, 30), st.integers(2, 30), st.data())
def test_the_search_near_a_goal_is_the_whole_graphs_search_cut_to_its_box(width, height, data):
    from scipy.sparse.csgraph import dijkstra

    from uav_coop.search.bounds import state_graph

    goal = (data.draw(st.integers(0, width - 1)), data.draw(st.integers(0, height - 1)))
    limit = data.draw(st.integers(0, 20))
    sources = [(h * width + goal[0]) * height + goal[1] for h in range(8)]
    whole = dijkstra(state_graph(width, height).T.tocsr(), unweighted=True, indices=sources, min_only=True, limit=limit)
    x0, y0 = max(goal[0] - limit, 0), max(goal[1] - limit, 0)
    box = whole.reshape(8, width, height)[:, x0 : goal[0] + limit + 1, y0 : goal[1] + limit + 1]
    assert np.array_equal(compiled.steps_near(width, height, goal, limit), box)


@needs_numba
@given(st.integers(0, 7), st.integers(1, 4), st.data())
def test_the_compiled_look_ahead_choice_is_the_numpy_choice(heading, horizon, data):
    from uav_coop.search.horizon import _window_paths

    room = tuple(data.draw(st.integers(0, horizon)) for _ in range(4))
    paths = _window_paths(heading, horizon, room)
    assume(paths.cells.shape[0] > 0)  # a corridor one cell wide holds no path of H steps
    side = 2 * horizon + 1
    value = data.draw(arrays(np.float64, side * side, elements=st.sampled_from([0.0, 1e-300, 0.5, 1.0, 3.0, 5e21])))
    table = data.draw(arrays(np.float64, side * side * 8, elements=st.sampled_from([0.0, 1.0, 2.0, 7.0])))
    weights = 0.9 ** np.arange(horizon, dtype=np.float64)
    goal = data.draw(st.integers(-1, side * side - 1))
    progress, start = data.draw(st.sampled_from([0.0, 0.5])), data.draw(st.sampled_from([0.0, 3.0]))
    args = (paths.cells, paths.fresh, value, weights, table, paths.ends, goal, progress, start)
    chosen = compiled.best_path(*args)
    compiled.ENABLED = False
    try:
        assert compiled.best_path(*args) == chosen
    finally:
        compiled.ENABLED = True
    assert compiled._best_path_py(*args) == chosen


@needs_numba
@given(arrays(np.float64, (3, 7, 5), elements=st.sampled_from([0.0, 0.25, 0.5, 1.0])), st.data())
def test_the_compiled_goal_and_allocation_values_are_numpys(post, data):
    disc = data.draw(arrays(np.float64, (7, 5), elements=st.sampled_from([0.0, 0.125, 0.5, 1.0])))
    taken = data.draw(arrays(np.bool_, (7, 5)))
    best_values, goal = compiled.choice_kernels() or (None, None)
    assert best_values is not None and goal is not None
    assert np.array_equal(best_values(post, disc), (post * disc).reshape(3, -1).max(axis=1))
    total = post.sum(axis=0)
    q = post[1] + 0.1 * (total - post[1])
    q[taken] = 0.0
    assert goal(post[1], total, taken, disc, 0.1) == int(np.argmax(q * disc))


@needs_numba
@given(arrays(np.bool_, st.tuples(st.integers(1, 12), st.integers(1, 12))))
def test_the_compiled_hemmed_in_share_is_numpys(sensed):
    from uav_coop.search import horizon

    kernel = compiled.hemmed_kernel()
    assert kernel is not None
    compiled.ENABLED = False
    try:
        expected = horizon._hemmed_in(sensed)
    finally:
        compiled.ENABLED = True
    assert np.array_equal(kernel(sensed), expected)


@needs_numba
@pytest.mark.parametrize(
    ("scenario", "planner"), [("default", "horizon"), ("lossy", "horizon"), ("default", "guarded")]
)
def test_horizon_missions_are_the_same_with_and_without_its_kernels(monkeypatch, scenario, planner):
    loaded = load_scenario(scenario)
    short = replace(loaded, public=replace(loaded.public, k_max=120))
    with_kernels = run_mission(short, planner, with_bounds=False).to_dict()
    monkeypatch.setattr(compiled, "ENABLED", False)
    assert comparable(with_kernels) == comparable(run_mission(short, planner, with_bounds=False).to_dict())
