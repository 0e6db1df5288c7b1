"""Risk fields and the offline Pareto planner (seed 000 eq. 1)."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_coop.planning.pareto import (
    ParetoConfig,
    TransitProblem,
    best_response,
    dominates,
    evaluate,
    lambda_sweep,
    pareto_front,
    pareto_paths,
    path_length,
)
from uav_coop.planning.risk import HostileArea, PopupArea, exposure, hazard_grid, survival

FREE = ParetoConfig(length_weight=1.0, separation_weight=0.0)


def octile(a, b):
    dx, dy = abs(a[0] - b[0]), abs(a[1] - b[1])
    return max(dx, dy) + (math.sqrt(2) - 1) * min(dx, dy)


def is_path(path, start, goal):
    steps = list(itertools.pairwise(path))
    return (
        path[0] == start
        and path[-1] == goal
        and all(max(abs(a[0] - b[0]), abs(a[1] - b[1])) == 1 for a, b in steps)
        and len(set(path)) == len(path)
    )


def test_hazard_fields_add_up_and_popups_count_their_expected_hazard():
    area = HostileArea((10.0, 10.0), 0.5, 3.0)
    popup = PopupArea((30.0, 10.0), 0.4, 1.0, 2.0)
    grid = hazard_grid(40, 20, [area], [popup])
    assert grid.shape == (40, 20)
    assert grid[10, 10] == pytest.approx(0.5) and grid[30, 10] == pytest.approx(0.4)
    assert grid[13, 10] == pytest.approx(0.5 * math.exp(-1))  # one radius out
    assert grid[0, 19] < 1e-8
    cells = [(10, 10), (11, 10), (12, 11)]
    expected = 1 * (grid[10, 10] + grid[11, 10]) / 2 + math.sqrt(2) * (grid[11, 10] + grid[12, 11]) / 2
    assert exposure(grid, cells) == pytest.approx(expected)
    assert survival(grid, cells) == pytest.approx(math.exp(-expected))
    for bad, match in (
        (lambda: HostileArea((0, 0), -1, 2), "intensity must be a finite number >= 0"),
        (lambda: HostileArea((0, 0), 1, 0), "radius must be a positive finite number"),
        (lambda: PopupArea((0, 0), 1.5, 1, 2), r"probability must be in \[0, 1\]"),
    ):
        with pytest.raises(ValueError, match=match):
            bad()


def test_without_risk_or_teammates_each_uav_flies_an_octile_shortest_path():
    problem = TransitProblem(np.zeros((30, 20)), ((0, 0), (29, 0)), ((20, 15), (3, 19)))
    solution = pareto_paths(problem, (0.5, 0.5), FREE)
    for path, start, goal in zip(solution.paths, problem.starts, problem.goals, strict=True):
        assert is_path(path, start, goal)
        assert path_length(path) == pytest.approx(octile(start, goal))
    assert solution.risk == (0.0, 0.0) and solution.survival == (1.0, 1.0)


def test_the_path_takes_the_gap_in_a_wall_of_risk():
    hazard = np.zeros((30, 30))
    hazard[15, :] = 50.0
    hazard[15, 25] = 0.0  # the gap, far off the straight line
    problem = TransitProblem(hazard, ((2, 5),), ((28, 5),))
    solution = pareto_paths(problem, (1.0,), FREE)
    assert (15, 25) in solution.paths[0]
    assert solution.risk[0] < 1e-12 and solution.survival[0] == pytest.approx(1.0)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 4))
def test_best_responses_never_raise_the_team_cost_and_each_is_exact(seed, n):
    rng = np.random.default_rng(seed)
    w, h = 14, 12
    areas = [
        HostileArea((rng.uniform(0, w), rng.uniform(0, h)), rng.uniform(0.1, 2.0), rng.uniform(1, 4)) for _ in range(3)
    ]
    cells = [(int(x), int(y)) for x, y in zip(rng.integers(0, w, 2 * n), rng.integers(0, h, 2 * n), strict=True)]
    problem = TransitProblem(hazard_grid(w, h, areas), tuple(cells[:n]), tuple(cells[n:]))
    lambdas = tuple(rng.uniform(0.1, 0.9, n))
    config = ParetoConfig(length_weight=0.1, separation_weight=0.2, separation_range=1.5)
    solution = pareto_paths(problem, lambdas, config)
    assert all(b <= a + 1e-9 for a, b in itertools.pairwise(solution.potentials))
    assert solution.potential == pytest.approx(solution.potentials[-1])
    assert solution.potential == pytest.approx(
        sum(lam * j for lam, j in zip(lambdas, solution.objectives, strict=True))
    )
    for j in range(n):
        assert is_path(solution.paths[j], problem.starts[j], problem.goals[j])
        # no single UAV can lower Φ on its own: its path is its exact best response
        alone = best_response(problem, j, solution.paths, lambdas, config)
        trial = [*solution.paths[:j], alone, *solution.paths[j + 1 :]]
        assert evaluate(problem, trial, lambdas, config).potential == pytest.approx(solution.potential, abs=1e-9)
        # and no other path through the grid beats it: a detour via any cell costs no less
        for via in [(int(rng.integers(0, w)), int(rng.integers(0, h))) for _ in range(3)]:
            first = best_response(
                TransitProblem(problem.hazard, (problem.starts[j],), (via,)), 0, [()], (lambdas[j],), config
            )
            second = best_response(
                TransitProblem(problem.hazard, (via,), (problem.goals[j],)), 0, [()], (lambdas[j],), config
            )
            detour = first + second[1:]
            if len(set(detour)) == len(detour):
                others = [*solution.paths[:j], detour, *solution.paths[j + 1 :]]
                assert evaluate(problem, others, lambdas, config).potential >= solution.potential - 1e-9


def test_separation_pushes_two_uavs_on_the_same_line_apart():
    problem = TransitProblem(np.zeros((40, 21)), ((0, 10), (0, 11)), ((39, 10), (39, 11)))
    together = pareto_paths(problem, (0.5, 0.5), ParetoConfig(length_weight=0.2, separation_weight=0.0))
    apart = pareto_paths(problem, (0.5, 0.5), ParetoConfig(length_weight=0.2, separation_weight=0.5))

    def closest(sol):
        return min(math.dist(a, b) for a in sol.paths[0][5:-5] for b in sol.paths[1][5:-5])

    assert closest(apart) > closest(together) + 1
    assert apart.separation[0] < together.separation[0]
    assert sum(apart.length) > sum(together.length)  # the price: longer paths


def test_the_front_is_non_dominated_and_lambda_shifts_the_shared_corridor():
    # One safe corridor through a risky band: whoever takes it alone survives, the other
    # pays; sharing it costs both the separation term.
    hazard = np.full((30, 20), 0.0)
    hazard[10:20, :] = 0.3
    hazard[10:20, 9:11] = 0.0
    problem = TransitProblem(hazard, ((0, 4), (0, 15)), ((29, 4), (29, 15)))
    config = ParetoConfig(length_weight=0.05, separation_weight=0.05, separation_range=2.0)
    front, every = pareto_front(problem, lambda_sweep(2, 19), config)
    assert len(every) == 19 and len(front) == 3  # UAV 1 gets it, they share it, UAV 2 gets it
    for a, b in itertools.permutations(front, 2):
        assert not dominates(a.objectives, b.objectives)
    for s in every:
        assert any(
            f is s or dominates(f.objectives, s.objectives) or np.allclose(f.objectives, s.objectives) for f in front
        )
    low, high = every[0], every[-1]  # λ_1 = 0.05 vs 0.95: UAV 1 matters more at the end
    assert high.objectives[0] < low.objectives[0] and high.objectives[1] > low.objectives[1]
    assert high.objectives == pytest.approx(low.objectives[::-1])  # the problem is symmetric


def test_bad_problems_are_refused_with_the_field_named():
    with pytest.raises(ValueError, match=r"goals\[1\]: cell \(5, 9\) is outside the 5x5 grid"):
        TransitProblem(np.zeros((5, 5)), ((0, 0), (1, 1)), ((4, 4), (5, 9)))
    with pytest.raises(ValueError, match="need one goal per start"):
        TransitProblem(np.zeros((5, 5)), ((0, 0),), ())
    with pytest.raises(ValueError, match="hazard must be finite"):
        TransitProblem(np.full((5, 5), -1.0), ((0, 0),), ((1, 1),))
    problem = TransitProblem(np.zeros((5, 5)), ((0, 0),), ((4, 4),))
    with pytest.raises(ValueError, match="need 1 Pareto coefficients"):
        pareto_paths(problem, (0.0,))
    with pytest.raises(ValueError, match="separation_range must be a positive"):
        ParetoConfig(separation_range=0)
    assert np.allclose(lambda_sweep(2, 3), [(0.05, 0.95), (0.5, 0.5), (0.95, 0.05)])
    sweep = lambda_sweep(4, 5, seed=3)
    assert len(sweep) == 5 and all(sum(v) == pytest.approx(1.0) for v in sweep) and sweep == lambda_sweep(4, 5, seed=3)
