"""When a UAV or the station decides that its world is gone (uav_coop.sim.nodes.liveness)."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from uav_coop.sim.nodes.liveness import WorldLiveness

GRACE = 3.0


def seen_at(now: float = 0.0) -> WorldLiveness:
    watch = WorldLiveness(GRACE)
    watch.liveliness(now, 1)
    watch.graph(now, 1)
    return watch


def test_a_world_never_seen_is_waited_for_however_long():
    watch = WorldLiveness(GRACE)
    assert not any(watch.graph(t, 0) for t in range(0, 1000, 7))
    assert not watch.liveliness(2000.0, 0)


def test_a_lapse_that_comes_back_within_the_grace_is_no_death():
    """The CI failure: every node of a mission starved past the 3 s lease at once while the
    world ran; they had left at the lapse. Regained within the grace, the team flies on."""
    watch = seen_at()
    assert not watch.liveliness(10.0, 0)
    assert not watch.graph(11.0, 1)
    assert not watch.liveliness(12.9, 1)
    assert not watch.graph(100.0, 1)
    assert not watch.gone


def test_a_lapse_held_for_the_grace_is_a_death_counted_from_the_first_look():
    watch = seen_at()
    assert not watch.liveliness(10.0, 0)  # kill -9: the writer stays in the graph, not alive
    assert not watch.graph(12.5, 1)
    assert watch.graph(13.0, 1)
    assert watch.graph(14.0, 1) and watch.liveliness(20.0, 1)  # once gone, gone for good


def test_a_node_that_learns_of_the_lapse_late_still_gives_the_whole_grace():
    """Starved itself, a node's first look after a long gap finds the lapse: not at once."""
    watch = seen_at(0.0)
    assert not watch.liveliness(50.0, 0)
    assert not watch.graph(52.0, 1)
    assert watch.graph(53.0, 1)


def test_no_writer_left_is_a_death_after_the_grace_too():
    watch = seen_at()
    assert not watch.graph(5.0, 0)  # a clean exit: the writer is gone from the graph
    assert not watch.graph(7.9, 0)
    assert watch.graph(8.0, 0)


def test_a_middleware_without_liveliness_events_leaves_the_graph_to_decide():
    watch = WorldLiveness(GRACE)
    assert not watch.graph(0.0, 1)
    assert watch.seen
    assert not watch.graph(1.0, 0) and watch.graph(4.0, 0)


@pytest.mark.parametrize("grace", [-1.0, float("nan"), float("inf")])
def test_a_grace_must_be_a_finite_number_of_seconds(grace):
    with pytest.raises(ValueError, match="grace_s"):
        WorldLiveness(grace)


EVENTS = st.lists(
    st.tuples(st.floats(0.0, 5.0), st.sampled_from(["liveliness", "graph"]), st.integers(0, 2)),
    max_size=60,
)


@given(EVENTS)
def test_gone_exactly_when_a_seen_world_looked_dead_for_the_grace_on_end(events):
    """The law against a plain reference: gone at a look iff the world was seen alive before
    and every look since the first dead one (at least ``GRACE`` ago) found it dead; and gone
    stays gone."""
    watch = WorldLiveness(GRACE)
    now, seen, dead_since, gone = 0.0, False, None, False
    lively, writers = True, 0
    for gap, kind, count in events:
        now += gap
        if kind == "liveliness":
            lively = count > 0
            writers = max(writers, count) if lively else writers
            said = watch.liveliness(now, count)
        else:
            writers = count
            said = watch.graph(now, count)
        alive = lively and writers > 0
        if not gone:
            if alive:
                seen, dead_since = True, None
            elif seen:
                dead_since = now if dead_since is None else dead_since
                gone = now - dead_since >= GRACE
        assert said == gone
