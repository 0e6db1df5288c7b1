"""When a UAV or the station decides that its world is gone (uav_coop.sim.nodes.liveness)."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from uav_coop import protocol
from uav_coop.sim.nodes.liveness import WorldLiveness

GRACE = 3.0
OVERDUE = protocol.HEARTBEAT_OVERDUE_S
STARTED = 1_700_000_000_000_000_000


def heard_at(now: float = 0.0) -> WorldLiveness:
    watch = WorldLiveness(GRACE, OVERDUE)
    assert watch.heartbeat(now, STARTED, 0)
    return watch


def test_a_world_never_heard_is_waited_for_however_long():
    watch = WorldLiveness(GRACE, OVERDUE)
    assert not any(watch.check(t) for t in range(0, 10_000, 7))


def test_a_heartbeat_stream_keeps_the_world_alive():
    watch = heard_at()
    for k in range(1, 200):
        now = k * protocol.HEARTBEAT_PERIOD_S
        assert watch.heartbeat(now, STARTED, k)
        assert not watch.check(now + 0.1)


def test_a_late_heartbeat_within_the_grace_is_no_death():
    """The CI failure behind this: every node of a mission starved together for about 3 s
    while the world ran, and left. Late, then back: the team flies on."""
    watch = heard_at(0.0)
    assert not watch.check(2.0)  # overdue: the grace begins
    assert not watch.check(4.9)
    assert watch.heartbeat(4.95, STARTED, 1)
    assert not watch.check(5.0)
    assert not watch.gone


def test_a_silence_held_for_the_grace_is_a_death_counted_from_the_first_overdue_look():
    watch = heard_at(0.0)
    assert not watch.check(1.0)  # not yet overdue
    assert not watch.check(2.0)  # overdue from here
    assert not watch.check(4.99)
    assert watch.check(5.0)
    assert watch.heartbeat(5.1, STARTED, 1) and watch.check(5.2)  # once gone, gone for good


def test_a_node_that_looks_late_still_gives_its_world_the_whole_grace():
    """Starved itself, a node's first look after a long gap finds the heartbeat overdue:
    the grace starts there, not when the heartbeat became overdue."""
    watch = heard_at(0.0)
    assert not watch.check(60.0)
    assert not watch.check(62.9)
    assert watch.check(63.0)


def test_replays_and_older_worlds_are_no_news():
    watch = heard_at(0.0)
    assert watch.heartbeat(0.5, STARTED, 1)
    assert not watch.heartbeat(1.0, STARTED, 1)  # the same one again
    assert not watch.heartbeat(1.0, STARTED, 0)  # an older one
    assert not watch.heartbeat(1.0, STARTED - 1, 10**9)  # a world started before this one
    assert watch.stale == 3
    assert not watch.check(2.5)  # overdue (heard at 0.5)
    assert watch.check(2.5 + GRACE)  # the replays kept nothing alive
    assert watch.heartbeat(9.0, STARTED + 1, 0)  # a world started later is news


@pytest.mark.parametrize("grace", [-1.0, float("nan"), float("inf")])
def test_a_grace_must_be_a_finite_number_of_seconds(grace):
    with pytest.raises(ValueError, match="grace_s"):
        WorldLiveness(grace, OVERDUE)


EVENTS = st.lists(st.tuples(st.floats(0.0, 4.0), st.booleans(), st.integers(-2, 3)), max_size=80)


@given(EVENTS)
def test_gone_iff_no_news_at_every_look_for_the_grace(events):
    """Against a plain reference: gone at a look iff a heartbeat was taken once, and every
    look from the first overdue one (at least GRACE ago) found the newest overdue; stale
    heartbeats (a sequence not above the newest) never count; gone stays gone."""
    watch = WorldLiveness(GRACE, OVERDUE)
    now, newest, heard, overdue_since, gone = 0.0, None, None, None, False
    for gap, is_heartbeat, delta in events:
        now += gap
        if is_heartbeat:
            seq = (newest if newest is not None else 0) + delta
            fresh = newest is None or seq > newest
            assert watch.heartbeat(now, STARTED, seq) == fresh
            if fresh:
                newest, heard, overdue_since = seq, now, None
            continue
        if not gone and heard is not None:
            if now - heard <= OVERDUE:
                overdue_since = None
            else:
                overdue_since = now if overdue_since is None else overdue_since
                gone = now - overdue_since >= GRACE
        assert watch.check(now) == gone
