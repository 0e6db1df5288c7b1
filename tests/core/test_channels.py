"""Channel models and the relay's ground truth: statistics, delays, bandwidth, records."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_coop.comms.channels import (
    DROP_BANDWIDTH,
    DROP_LOSS,
    DROP_RECEIVER_LOST,
    CommsSpec,
    DelaySpec,
    GilbertElliottSpec,
    PathLossSpec,
    Transmission,
)
from uav_coop.scenario import ScenarioError, load_scenario, parse_scenario, scenario_to_dict
from uav_coop.sim.relay import Relay
from uav_coop.sim.runner import run_mission


def losses(link, steps, distance=1.0, size=100):
    return np.array([link.transmit(Transmission(0, 1, k, distance, size)).dropped == DROP_LOSS for k in range(steps)])


def run_lengths(flags):
    runs, current = [], 0
    for f in flags:
        if f:
            current += 1
        elif current:
            runs.append(current)
            current = 0
    return runs


def test_gilbert_elliott_reproduces_its_loss_rate_and_burst_length():
    ge = GilbertElliottSpec(p_good_to_bad=0.05, p_bad_to_good=0.2, loss_good=0.0, loss_bad=1.0)
    lost = losses(CommsSpec(gilbert_elliott=ge).link(7, 0, 1), 200_000)
    assert ge.mean_loss == pytest.approx(0.2)
    assert lost.mean() == pytest.approx(ge.mean_loss, abs=0.01)
    # With loss 1 in the bad state and 0 in the good one, a loss run is a bad-state run:
    # geometric with mean 1 / p_bad_to_good = 5 steps. Bernoulli at the same rate: 1.25.
    assert np.mean(run_lengths(lost)) == pytest.approx(5.0, rel=0.05)
    bernoulli = losses(CommsSpec(loss=0.2).link(7, 0, 1), 200_000)
    assert np.mean(run_lengths(bernoulli)) == pytest.approx(1.25, rel=0.05)


def test_gilbert_elliott_state_runs_on_steps_not_messages():
    """Messages 1000 steps apart are (nearly) independent even in a very sticky chain."""
    ge = GilbertElliottSpec(p_good_to_bad=0.001, p_bad_to_good=0.001, loss_good=0.0, loss_bad=1.0)
    link = CommsSpec(gilbert_elliott=ge).link(3, 0, 1)
    flags = [link.transmit(Transmission(0, 1, 1000 * k, 1.0)).dropped == DROP_LOSS for k in range(4000)]
    assert np.mean(flags) == pytest.approx(0.5, abs=0.04)
    assert np.mean(run_lengths(flags)) < 2.5  # a sticky chain per message would give ~1000
    dense = CommsSpec(gilbert_elliott=ge).link(3, 0, 1)
    dense_flags = [dense.transmit(Transmission(0, 1, k, 1.0)).dropped == DROP_LOSS for k in range(4000)]
    assert np.mean(run_lengths(dense_flags)) > 100  # one message per step: long bursts (seeded: fixed)


def test_path_loss_per_follows_its_formula():
    spec = PathLossSpec(shadowing_sigma_db=0.0)
    # Hand computation at 30 cells (300 m), 150 bytes: PL = 40 + 27 log10(300) = 106.88 dB,
    # SNR = 20 - 106.88 + 95 = 8.12 dB = 6.49; BER = erfc(2.548) / 2 = 1.06e-4; PER = 1 - (1 - BER)^1200.
    snr = 10 ** ((20 - (40 + 27 * math.log10(300)) + 95) / 10)
    ber = 0.5 * math.erfc(math.sqrt(snr))
    assert spec.packet_error_rate(30, 150) == pytest.approx(1 - (1 - ber) ** 1200, rel=1e-12)
    assert 0.05 < spec.packet_error_rate(30, 150) < 0.2
    pers = [spec.packet_error_rate(d, 150) for d in (1, 10, 30, 50, 80, 200)]
    assert pers == sorted(pers) and pers[0] < 1e-9 and pers[-1] > 0.999
    assert spec.packet_error_rate(30, 40) < spec.packet_error_rate(30, 150) < spec.packet_error_rate(30, 600)
    link = CommsSpec(path_loss=spec).link(0, 0, 1)
    assert losses(link, 50_000, distance=30, size=150).mean() == pytest.approx(
        spec.packet_error_rate(30, 150), abs=0.01
    )


def test_path_loss_shadowing_averages_the_per_over_a_lognormal_draw():
    spec = PathLossSpec(shadowing_sigma_db=6.0)
    rng = np.random.default_rng(1)
    expected = np.mean([spec.packet_error_rate(40, 150, x) for x in rng.normal(0, 6.0, 40_000)])
    observed = losses(CommsSpec(path_loss=spec).link(5, 0, 1), 40_000, distance=40, size=150).mean()
    assert observed == pytest.approx(expected, abs=0.015)
    flat = PathLossSpec(shadowing_sigma_db=0.0).packet_error_rate(40, 150)
    assert abs(expected - flat) > 0.02  # shadowing matters at this distance


def relay_run(spec, steps=60, n=3, seed=11, positions=None):
    relay = Relay(spec, seed, n)
    positions = positions or {i: (3 * i, 0) for i in range(n)}
    delivered = []  # (receiver, step delivered, sender, sent step)
    for k in range(steps):
        for s in range(n):
            relay.offer(s, k, positions, range(n), (s, k), size_bytes=120, seq=k)
        for receiver, got in relay.collect(k).items():
            delivered += [(receiver, k, s, sent) for s, sent in got]
    return relay, delivered


def test_fixed_delay_delivers_every_message_that_many_steps_later():
    relay, delivered = relay_run(CommsSpec(delay=DelaySpec(3, 3)))
    assert delivered and all(at == sent + 3 for _, at, _, sent in delivered)
    assert relay.totals()["in_flight"] == 3 * 2 * 3  # the last three steps are still on the air
    cols = relay.records_to_dict()
    assert cols["delivered_step"].count(None) == 18 and cols["dropped"].count(None) == len(cols["dropped"])


def test_random_delay_reorders_and_keeps_every_message_exactly_once():
    relay, delivered = relay_run(CommsSpec(delay=DelaySpec(0, 4)), steps=200)
    per_link = {}
    for receiver, at, sender, sent in delivered:
        assert 0 <= at - sent <= 4
        per_link.setdefault((sender, receiver), []).append(sent)
    for sents in per_link.values():
        assert len(sents) == len(set(sents))  # no duplicates
        assert sents != sorted(sents)  # some overtaking on every link
    totals = relay.totals()
    assert totals["sent"] == totals["delivered"] + totals["in_flight"]


def test_bandwidth_cap_drops_what_exceeds_the_step_budget():
    relay = Relay(CommsSpec(bandwidth_bytes_per_step=250), 0, 2)
    positions = {0: (0, 0), 1: (1, 1)}
    for k in range(5):
        for size in (100, 100, 100):  # three messages a step on link 0 -> 1
            relay.offer(0, k, positions, [1], None, size_bytes=size)
    counts = relay.counts[(0, 1)]
    assert (counts.delivered, counts.dropped[DROP_BANDWIDTH]) == (0, 5)  # not collected yet
    relay.collect(10)
    assert (counts.delivered, counts.dropped[DROP_BANDWIDTH]) == (10, 5)
    big = Relay(CommsSpec(bandwidth_bytes_per_step=50), 0, 2)
    big.offer(0, 0, positions, [1], None, size_bytes=51)
    assert big.counts[(0, 1)].dropped[DROP_BANDWIDTH] == 1


def test_receiver_lost_while_a_message_is_in_flight_drops_it_as_receiver_lost():
    relay = Relay(CommsSpec(delay=DelaySpec(2, 2)), 0, 2)
    positions = {0: (0, 0), 1: (1, 1)}
    relay.offer(0, 0, positions, [1], "hello")
    assert relay.collect(1) == {}
    assert relay.collect(2, lost=frozenset({1})) == {}
    assert relay.counts[(0, 1)].dropped[DROP_RECEIVER_LOST] == 1
    assert relay.records[0].dropped == DROP_RECEIVER_LOST


def test_link_timing_intervals_and_age_of_information_by_hand():
    relay = Relay(CommsSpec(), 0, 2)
    positions = {0: (0, 0), 1: (1, 1)}
    delivered_at = {0, 1, 4, 5, 9}  # the sender is heard at these steps only
    for k in range(11):
        if k in delivered_at:
            relay.offer(0, k, positions, [1], k)
        relay.collect(k)
    timing = relay.link_timing(0, 1, end_step=10)
    # intervals 1, 3, 1, 4; ages at steps 0..10: 0 0 1 2 0 0 1 2 3 0 1
    assert timing == {"intervals_mean": 2.25, "intervals_max": 4, "aoi_mean": round(10 / 11, 3), "aoi_max": 3}
    assert relay.link_timing(1, 0, 10)["aoi_mean"] is None


@settings(max_examples=40, deadline=None)
@given(
    st.floats(0.0, 1.0),
    st.one_of(st.none(), st.floats(1.0, 40.0)),
    st.integers(0, 3),
    st.integers(0, 2),
    st.integers(0, 2**31 - 1),
)
def test_relay_accounts_for_every_message(loss, radius, delay_lo, delay_extra, seed):
    """Law: sent = delivered + dropped (by reason) + in flight, on every link, whatever the models."""
    spec = CommsSpec(
        range=math.inf if radius is None else radius,
        loss=loss,
        gilbert_elliott=GilbertElliottSpec(0.1, 0.3, 0.05, 0.7),
        delay=DelaySpec(delay_lo, delay_lo + delay_extra),
        bandwidth_bytes_per_step=300,
    )
    positions = {i: (7 * i, 5 * i) for i in range(4)}
    relay, _ = relay_run(spec, steps=25, n=4, seed=seed, positions=positions)
    for counts in relay.counts.values():
        assert counts.sent == counts.delivered + sum(counts.dropped.values()) + counts.in_flight
        assert counts.in_flight >= 0
    assert len(relay.records) == 25 * 4 * 3


def test_comms_scenario_section_round_trips_and_names_bad_fields():
    doc = scenario_to_dict(load_scenario("default"))
    doc["comms"] = {
        "range": 15,
        "loss": 0.05,
        "gilbert_elliott": {"p_good_to_bad": 0.05, "p_bad_to_good": 0.25, "loss_bad": 0.9},
        "path_loss": {"exponent": 3.0, "shadowing_sigma_db": 2},
        "delay": {"min_steps": 1, "max_steps": 2},
        "bandwidth_bytes_per_step": 400,
    }
    comms = parse_scenario(doc).comms
    assert comms.gilbert_elliott == GilbertElliottSpec(0.05, 0.25, 0.0, 0.9)
    assert comms.path_loss == PathLossSpec(exponent=3.0, shadowing_sigma_db=2.0)
    assert (comms.delay, comms.bandwidth_bytes_per_step, comms.max_delay) == (DelaySpec(1, 2), 400, 2)
    assert parse_scenario(scenario_to_dict(replace(load_scenario("default"), comms=comms))).comms == comms
    doc["comms"] = {
        "gilbert_elliott": {"p_good_to_bad": 1.5, "loss_bad": "x"},
        "path_loss": {"exponent": -1, "colour": 3},
        "delay": {"min_steps": 3, "max_steps": 1},
        "bandwidth_bytes_per_step": 0,
    }
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc)
    text = str(info.value)
    for expected in (
        "comms.gilbert_elliott.p_bad_to_good: is required",
        "comms.gilbert_elliott.p_good_to_bad: must be a probability in [0, 1], got 1.5",
        "comms.gilbert_elliott.loss_bad: must be a finite number, got str 'x'",
        "comms.path_loss.exponent: must be positive, got -1",
        "comms.path_loss.colour: unknown field",
        "comms.delay.max_steps: must be at least min_steps (3), got 1",
        "comms.bandwidth_bytes_per_step: must be at least 1, got 0",
    ):
        assert expected in text


@pytest.mark.parametrize(
    "comms",
    [
        CommsSpec(range=20.0, delay=DelaySpec(0, 3)),
        CommsSpec(gilbert_elliott=GilbertElliottSpec(0.1, 0.2, 0.0, 0.9), path_loss=PathLossSpec()),
    ],
)
def test_lossy_delayed_missions_are_deterministic_and_account_for_every_message(comms):
    s = replace(load_scenario("default"), comms=comms)
    a = run_mission(s, "mppp", with_bounds=False)
    b = run_mission(s, "mppp", with_bounds=False)
    assert a.mission_dict() == b.mission_dict()
    totals = a.messages["totals"]
    dropped = sum(v for k, v in totals.items() if k.startswith("dropped_"))
    assert totals["sent"] == totals["delivered"] + dropped + totals["in_flight"] > 0
    assert len(a.messages["records"]["sender"]) == totals["sent"]
    assert all(row["aoi_mean"] is None or row["aoi_mean"] >= 0 for row in a.messages["links"])
    other = run_mission(replace(s, seed=s.seed + 1), "mppp", with_bounds=False)
    assert other.messages["records"] != a.messages["records"]


def test_builtin_lossy_scenario_and_link_descriptions():
    lossy = load_scenario("lossy")
    assert lossy.teammates.policy == "olfo" and lossy.comms.gilbert_elliott.mean_loss == pytest.approx(0.5)
    assert replace(lossy.public, name="default") == load_scenario("default").public  # same team, prior, horizon
    assert lossy.comms.describe() == "range 15 cells, Gilbert–Elliott loss 50 % (bursts of 5 steps)"
    assert CommsSpec().describe() == "perfect"
    mixed = CommsSpec(loss=0.1, path_loss=PathLossSpec(), delay=DelaySpec(1, 3), bandwidth_bytes_per_step=300)
    assert mixed.describe() == (
        "Bernoulli loss 10 %, path loss (exponent 2.7, σ 4 dB), delay 1-3 steps, 300 bytes/step per link"
    )
