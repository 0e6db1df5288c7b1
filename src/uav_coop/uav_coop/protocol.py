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


#: ``header.frame_id`` of every lock-step message.
FRAME_ID = "map"


def team_message_size(n_sensed: int, n_plan: int, frame_id: str = FRAME_ID) -> int:
    """Serialized size in bytes of a ``uav_coop_msgs/TeamMessage`` with ``n_sensed`` sensed
    cells and ``n_plan`` plan cells, as DDS sends it: the 4-byte encapsulation header plus
    the CDR body (each field aligned to its own size). The bandwidth and path-loss models
    charge this size, so the in-process runner and the ROS relay charge the same."""
    offset = 0

    def put(size: int, count: int = 1) -> None:
        nonlocal offset
        offset += -offset % size  # CDR aligns each primitive to its size
        offset += size * count

    put(4)  # header.stamp.sec
    put(4)  # header.stamp.nanosec
    put(4)  # frame_id length
    put(1, len(frame_id.encode()) + 1)  # frame_id + NUL
    put(2)  # sender
    put(4)  # seq
    put(4)  # step
    put(4, 2)  # cell_x, cell_y
    put(2)  # heading_deg
    for size, count in ((4, n_sensed), (4, n_sensed), (2, n_sensed)):  # sensed_x, sensed_y, sensed_target
        put(4)
        if count:
            put(size, count)
    put(4, 2)  # goal_x, goal_y
    for _ in range(2):  # plan_x, plan_y
        put(4)
        if n_plan:
            put(4, n_plan)
    return 4 + offset


def teammates_topic(uav_id: int) -> str:
    return f"{uav_ns(uav_id)}/teammates"


def teammate_markers_topic(uav_id: int) -> str:
    return f"{uav_ns(uav_id)}/teammate_markers"
