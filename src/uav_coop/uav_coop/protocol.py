"""The lock-step protocol between the world and the UAVs: topic names and QoS choices.

Plain data (no ROS import): each ROS package turns :class:`QosSpec` into an rclpy profile
in its ``conversions.py``, so that both ends of every topic agree.

One step ``k``:

1. world → ``/uavN/observation`` (``Observation``): N's pose after step ``k``'s move and its
   sensor reading there;
2. UAV N → ``/uavN/radio_out`` (``TeamMessage``): what N radios at step ``k``;
3. world → ``/uavM/radio_in`` (``RadioDelivery``): one per live UAV M, holding a copy of
   each step-``k`` radio message the channel model lets reach M (possibly none); it closes
   step ``k``'s radio traffic for M;
4. UAV M → ``/uavM/command`` (``Command``): its control for step ``k``; the world advances
   once every live UAV answered or the deadline passed.

That is four messages per UAV and step, whatever the team size.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class QosSpec:
    reliable: bool
    transient_local: bool
    depth: int


#: The lock-step exchange: reliable, and deep enough that DDS never drops, so that the
#: channel model is the only source of loss. Transient-local so that a message published
#: just before discovery completes still reaches its subscriber.
LOCKSTEP = QosSpec(reliable=True, transient_local=True, depth=100)
#: Stands in for a latched topic (ROS 1): the last value, kept for late joiners
#: (mission status, ground-truth markers, a UAV's belief map and plan).
LATCHED = QosSpec(reliable=True, transient_local=True, depth=1)
#: Per-link statistics: every update matters to a recorder, none to a late joiner.
STATS = QosSpec(reliable=True, transient_local=False, depth=100)
#: /clock, as ROS 2 publishes it: newest only, best effort.
CLOCK = QosSpec(reliable=False, transient_local=False, depth=1)


def sim_time(step: int, step_period_s: float) -> tuple[int, int]:
    """Simulated time of step ``k`` as ``(sec, nanosec)``: ``k * step_period_s`` seconds."""
    nanoseconds = round(step * step_period_s * 1e9)
    return nanoseconds // 1_000_000_000, nanoseconds % 1_000_000_000


CLOCK_TOPIC = "/clock"
MISSION_STATUS_TOPIC = "/mission_status"
LINK_STATS_TOPIC = "/link_stats"
TRUTH_MARKERS_TOPIC = "/world/markers"


def uav_ns(uav_id: int) -> str:
    return f"/uav{uav_id}"


def observation_topic(uav_id: int) -> str:
    return f"{uav_ns(uav_id)}/observation"


def radio_out_topic(uav_id: int) -> str:
    return f"{uav_ns(uav_id)}/radio_out"


def radio_in_topic(uav_id: int) -> str:
    return f"{uav_ns(uav_id)}/radio_in"


def command_topic(uav_id: int) -> str:
    return f"{uav_ns(uav_id)}/command"


def belief_topic(uav_id: int) -> str:
    return f"{uav_ns(uav_id)}/belief"


def plan_topic(uav_id: int) -> str:
    return f"{uav_ns(uav_id)}/plan"
