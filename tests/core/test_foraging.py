"""The foraging model (seed 000 eq. 2–3) flown by Dubins cars."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_coop.planning.dubins import Pose, max_turn_rate
from uav_coop.planning.foraging import Flyer, ForagingConfig, Reference, foraging_step, hazard_gradient
from uav_coop.planning.risk import HostileArea, hazard_grid


def crossing(m, seed, theta_spread=0.5):
    """m UAVs from the west edge to well-separated goals on the east edge in reverse order:
    their straight references cross mid-way."""
    rng = np.random.default_rng(seed)
    ys = np.sort(rng.choice(np.arange(2, 38, 3), m, replace=False)).astype(float)
    gy = np.sort(rng.choice(np.arange(4, 37, 6), m, replace=False)).astype(float)[::-1]
    return [
        Flyer(
            Pose(2.0, y, float(rng.uniform(-theta_spread, theta_spread))), Reference([(2.0, y), (37.0, g)]), (37.0, g)
        )
        for y, g in zip(ys, gy, strict=True)
    ]


def fly(flyers, hazard, config, steps=400, rng=None):
    tracks = [[f.pose] for f in flyers]
    closest = math.inf
    for _ in range(steps):
        foraging_step(flyers, hazard, config, rng)
        for t, f in zip(tracks, flyers, strict=True):
            if not f.arrived:
                t.append(f.pose)
        flying = [f.position for f in flyers if not f.arrived]
        for a in range(len(flying)):
            for b in range(a + 1, len(flying)):
                closest = min(closest, float(np.hypot(*(flying[a] - flying[b]))))
        if all(f.arrived for f in flyers):
            break
    return tracks, closest


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 5), st.integers(0, 10_000), st.floats(0.0, 0.3))
def test_no_uav_ever_turns_tighter_than_its_minimum_radius(m, seed, sigma):
    config = ForagingConfig(sensing_sigma=sigma)
    flyers = crossing(m, seed, theta_spread=3.0)  # some start facing away from their goal
    hazard = hazard_grid(40, 40, [HostileArea((20.0, 20.0), 0.5, 5.0)])
    tracks, _ = fly(flyers, hazard, config, steps=250, rng=np.random.default_rng(seed))
    for track in tracks:
        assert max_turn_rate(track) <= (1 / config.min_turn_radius) * (1 + 1e-9)
        steps = [math.hypot(b.x - a.x, b.y - a.y) for a, b in itertools.pairwise(track)]
        assert all(s <= config.speed + 1e-9 for s in steps)  # constant speed: an arc's chord is shorter


def test_every_uav_reaches_its_goal_on_a_free_map():
    config = ForagingConfig()
    for seed in range(5):
        flyers = crossing(4, seed)
        fly(flyers, np.zeros((40, 40)), config)
        assert all(f.arrived for f in flyers), seed
        for f in flyers:
            assert math.dist((f.pose.x, f.pose.y), f.goal) <= config.arrival_radius


def test_repulsion_keeps_crossing_uavs_further_apart():
    """Over the same 20 crossings: the closest approach with k_r > 0 beats k_r = 0 on
    average and in most crossings (a head-on meeting under the turn limit can still come
    close: the worst seen with the default gains is about 0.2 cells)."""
    with_r, without = [], []
    for seed in range(20):
        with_r.append(fly(crossing(4, seed), np.zeros((40, 40)), ForagingConfig())[1])
        without.append(fly(crossing(4, seed), np.zeros((40, 40)), ForagingConfig(k_r=0.0))[1])
    assert np.mean(with_r) > 2 * np.mean(without)
    assert sum(a > b for a, b in zip(with_r, without, strict=True)) >= 16


def side_by_side(offset, heading, lag):
    """Two UAVs on parallel references ``offset`` cells apart (closer than r_s), the second
    ``lag`` cells behind, starting ``heading`` rad off their references, mirrored."""
    return [
        Flyer(Pose(2.0 - lag * k, y, heading * (1 - 2 * k)), Reference([(2.0 - lag * k, y), (37.0, y)]), (37.0, y))
        for k, y in enumerate((20.0, 20.0 + offset))
    ]


def cruise_separations(flyers, config):
    """Their distance at every step from 30 steps after take-off to 20 before the first
    arrival (their goals are as close as their references: they must close in at the end)."""
    gaps = []
    for _ in range(300):
        foraging_step(flyers, np.zeros((40, 40)), config)
        if any(f.arrived for f in flyers):
            break
        gaps.append(float(np.hypot(*(flyers[0].position - flyers[1].position))))
    return gaps[30:-20]


@settings(max_examples=40, deadline=None)
@given(st.floats(1.0, 3.0), st.floats(0.1, 0.6), st.floats(-0.3, 0.3), st.floats(0.0, 0.5))
def test_repulsion_keeps_uavs_on_close_references_apart_in_cruise(k_r, offset, heading, lag):
    """The separation bound of eq. 3's Gaussian repulsion: UAVs given references closer than
    its range spread to at least 0.9 cells apart once the take-off transient is over (the
    repulsion balances the attraction to the references), with any k_r in [1, 3] (the worst
    seen on a grid of these cases: 1.02); without repulsion they stay as close as their
    references (within 0.8 cells here). With k_r = 0.5 the worst seen is 0.82. It is not a
    bound for every geometry: references that cross head-on under the turn limit can still
    bring two UAVs within 0.2 cells (see the test above)."""
    spread = cruise_separations(side_by_side(offset, heading, lag), ForagingConfig(k_r=k_r))
    assert spread and min(spread) >= 0.9
    close = cruise_separations(side_by_side(offset, heading, lag), ForagingConfig(k_r=0.0))
    assert max(close) < 0.8


def test_the_risk_gradient_pushes_the_flight_off_a_threat_on_the_reference():
    hazard = hazard_grid(40, 40, [HostileArea((20.0, 20.0), 1.0, 4.0)])
    config = ForagingConfig()

    def closest_to_threat(risk_weight):
        flyer = Flyer(Pose(2.0, 20.3, 0.0), Reference([(2.0, 20.3), (37.0, 20.3)]), (37.0, 20.3))
        tracks, _ = fly([flyer], hazard, ForagingConfig(risk_weight=risk_weight))
        assert flyer.arrived
        return min(math.hypot(p.x - 20, p.y - 20) for p in tracks[0])

    assert closest_to_threat(config.risk_weight) > closest_to_threat(0.0) + 2.0
    g = hazard_gradient(hazard, np.array([22.0, 20.0]))
    assert g[0] < 0 and abs(g[1]) < 1e-9  # downhill points away from the centre


def test_same_seed_same_flight_and_bad_gains_are_refused():
    config = ForagingConfig(sensing_sigma=0.2)
    runs = []
    for _ in range(2):
        flyers = crossing(3, 7)
        fly(flyers, np.zeros((40, 40)), config, rng=np.random.default_rng(11))
        runs.append([f.pose for f in flyers])
    assert runs[0] == runs[1]
    with pytest.raises(ValueError, match="min_turn_radius must be a positive finite number"):
        ForagingConfig(min_turn_radius=0.0)
    with pytest.raises(ValueError, match="k_r must be a finite number >= 0"):
        ForagingConfig(k_r=-1.0)
    with pytest.raises(ValueError, match="at least 1 point"):
        Reference([])
    still = Reference([(3.0, 4.0)])  # a UAV already at its goal: a path of length 0
    assert still.length == 0 and list(still.at(5.0)) == [3.0, 4.0]
