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

Every name here is relative, resolved in the node's namespace: the team's (``/`` by
default, ``/NAME`` with ``--team NAME``), so ``uav0/observation`` is ``/uav0/observation``
for the default team and ``/blue/uav0/observation`` for team ``blue``. Two teams share a
domain without sharing a topic; ``-r __ns:=/NAME`` moves a node into another team.

With a ground station (scenario ``ground:``) it is one more radio node, id ``N``: it gets
its step-``k`` delivery on ``/ground/radio_in`` (the UAV reports its links let through)
and answers at once on ``/ground/radio_out`` with its ``GroundReport`` for step ``k + 1``,
which repeats them; the world offers that report to the UAVs in step ``k + 1``'s radio
phase, inside their ``RadioDelivery``.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class QosSpec:
    reliable: bool
    transient_local: bool
    depth: int
    #: AUTOMATIC liveliness with this lease (seconds); None: DDS's default (infinite).
    liveliness_lease_s: float | None = None


#: The lock-step exchange: reliable, so that the channel model is the only source of loss;
#: VOLATILE, so a late joiner (``ros2.sh topic echo``) sees the current step, not history.
#: The honest protocol needs depth 2: each writer has one message per step in flight and
#: publishes the next only after its reader answered it (a late command and the next
#: step's are the most there can be). Depth 256 is the headroom that keeps a flood of forged
#: messages (refused and counted) from pushing an honest one out of a reader's queue before
#: it is taken: at depth 8, eight forgeries per topic and step lost every UAV; at 256 the
#: mission stays the same up to the rate tests/bench/results/flood.md measures, where the
#: refusals' CPU, not the queue, meets the step deadline (docs/ros.md, Trust). Memory: a
#: process of five nodes peaked at 146 MB against 145 MB at depth 8. A message published
#: before its writer matched would be lost: nodes subscribe only once their writers are heard
#: (``uav_coop_ros.node_tools.JoinWhenHeard``) and the world starts once it hears them.
LOCKSTEP = QosSpec(reliable=True, transient_local=False, depth=256)
#: Stands in for a latched topic (ROS 1): the last value, kept for late joiners
#: (mission status, ground-truth markers, a UAV's belief map and plan).
LATCHED = QosSpec(reliable=True, transient_local=True, depth=1)
#: The world's heartbeat (``WORLD_ALIVE_TOPIC``), a signed ``Heartbeat`` every
#: ``HEARTBEAT_PERIOD_S``: only the newest matters, and a late joiner needs no old one. Not
#: a DDS liveliness lease: anyone on the domain can offer one, so it proves nothing
#: (``uav_coop.sim.nodes.liveness``).
WORLD_ALIVE = QosSpec(reliable=True, transient_local=False, depth=1)
#: Wall seconds between two heartbeats of the world.
HEARTBEAT_PERIOD_S = 0.5
#: Wall seconds the newest heartbeat may be old before the world's grace begins: three
#: periods, so one heartbeat late or lost is no news.
HEARTBEAT_OVERDUE_S = 3 * HEARTBEAT_PERIOD_S
#: Per-link statistics: every update matters to a recorder, none to a late joiner.
STATS = QosSpec(reliable=True, transient_local=False, depth=100)
#: The newest sample is what matters (a UAV's pose, the diagnostics), to a viewer that may
#: ask RELIABLE (RViz does), as diagnostic_updater publishes.
NEWEST = QosSpec(reliable=True, transient_local=False, depth=1)
#: /clock, as ROS 2 publishes it: newest only, best effort.
CLOCK = QosSpec(reliable=False, transient_local=False, depth=1)


def sim_time(step: int, step_period_s: float) -> tuple[int, int]:
    """Simulated time of step ``k`` as ``(sec, nanosec)``: ``k * step_period_s`` seconds."""
    nanoseconds = round(step * step_period_s * 1e9)
    return nanoseconds // 1_000_000_000, nanoseconds % 1_000_000_000


#: The world's simulated time: ``/clock`` for the default team (what ``use_sim_time`` reads);
#: a team's nodes read their own (the start scripts remap ``/clock`` to ``/NAME/clock``).
CLOCK_TOPIC = "clock"
MISSION_STATUS_TOPIC = "mission_status"
#: The world's heartbeat (``uav_coop_msgs/Heartbeat``), signed, every HEARTBEAT_PERIOD_S.
WORLD_ALIVE_TOPIC = "world/alive"
LINK_STATS_TOPIC = "link_stats"
#: The mission's health (``diagnostic_msgs/DiagnosticArray``), about once a second:
#: ``/diagnostics`` for the default team, where the ROS diagnostic tools look.
DIAGNOSTICS_TOPIC = "diagnostics"
TRUTH_MARKERS_TOPIC = "world/markers"


def uav_ns(uav_id: int) -> str:
    """UAV N's sub-namespace within its team (its topics' prefix; its node is named the same)."""
    return f"uav{uav_id}"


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

#: Bytes of the ``auth_tag`` every control message ends with (a truncated HMAC-SHA256); the
#: radio's size models charge them, with or without a mission key.
AUTH_TAG_BYTES = 16
#: ``Observation.PHASE_JOIN``: the start-up handshake (the world's probe on a UAV's
#: observation topic, its answer on its command topic), never part of the mission.
PHASE_JOIN = 2
#: Wall seconds between two probes of the world to each UAV that has not answered yet.
JOIN_PROBE_PERIOD_S = 0.25


class _CdrSize:
    """Running offset of a CDR body (XCDR1, as Fast DDS sends ROS 2 messages): each primitive
    aligned to its own size, counted from the start of the body."""

    def __init__(self) -> None:
        self.offset = 0

    def put(self, size: int, count: int = 1) -> None:
        self.offset += -self.offset % size
        self.offset += size * count

    def header(self, frame_id: str) -> None:
        self.put(4)  # stamp.sec
        self.put(4)  # stamp.nanosec
        self.put(4)  # frame_id length
        self.put(1, len(frame_id.encode()) + 1)  # frame_id + NUL

    def sequence(self, size: int, count: int) -> None:
        self.put(4)  # length
        if count:
            self.put(size, count)

    def team_message(self, n_sensed: int, n_plan: int, frame_id: str) -> None:
        self.header(frame_id)
        self.put(2)  # sender
        self.put(4)  # seq
        self.put(4)  # step
        self.put(4, 2)  # cell_x, cell_y
        self.put(2)  # heading_deg
        self.sequence(4, n_sensed)  # sensed_x
        self.sequence(4, n_sensed)  # sensed_y
        self.sequence(2, n_sensed)  # sensed_target
        self.put(4, 2)  # goal_x, goal_y
        self.sequence(4, n_plan)  # plan_x
        self.sequence(4, n_plan)  # plan_y
        self.put(1, AUTH_TAG_BYTES)  # auth_tag


def team_message_size(n_sensed: int, n_plan: int, frame_id: str = FRAME_ID) -> int:
    """Serialized size in bytes of a ``uav_coop_msgs/TeamMessage`` with ``n_sensed`` sensed
    cells and ``n_plan`` plan cells, as DDS sends it: the 4-byte encapsulation header plus
    the CDR body (each field aligned to its own size). The bandwidth and path-loss models
    charge this size, so the in-process runner and the ROS relay charge the same."""
    cdr = _CdrSize()
    cdr.team_message(n_sensed, n_plan, frame_id)
    return 4 + cdr.offset


@dataclass(frozen=True)
class PlanShape:
    """What sizes a ``PlanPacket``: the UAVs in it, their paths' cells in all, and the
    threats it avoids."""

    n_uavs: int
    n_cells: int
    n_threats: int


def ground_report_size(relayed: list[tuple[int, int]], plan: PlanShape | None = None, frame_id: str = FRAME_ID) -> int:
    """Serialized size in bytes of a ``uav_coop_msgs/GroundReport`` repeating one
    ``TeamMessage`` per ``(n_sensed, n_plan)`` in ``relayed`` and carrying ``plan``, if any
    (see :func:`team_message_size`; nested messages align to the body's start, so their
    sizes do not simply add)."""
    cdr = _CdrSize()
    cdr.header(frame_id)
    cdr.put(2)  # sender
    cdr.put(4)  # seq
    cdr.put(4)  # step
    cdr.put(4, 2)  # cell_x, cell_y
    cdr.put(4)  # relayed: length
    for n_sensed, n_plan in relayed:
        cdr.team_message(n_sensed, n_plan, frame_id)
    cdr.put(1)  # phase
    cdr.put(4)  # plan: length
    if plan is not None:
        cdr.put(4)  # revision
        cdr.put(4)  # planned_step
        cdr.put(8)  # planning_ms
        cdr.sequence(2, plan.n_uavs)  # uav_ids
        cdr.sequence(4, plan.n_uavs)  # path_ends
        cdr.sequence(4, plan.n_cells)  # cells_x
        cdr.sequence(4, plan.n_cells)  # cells_y
        cdr.put(4)  # threats: length
        for _ in range(plan.n_threats):
            cdr.put(8, 4)
    cdr.put(1, AUTH_TAG_BYTES)  # auth_tag
    return 4 + cdr.offset


def radio_delivery_messages_offset(frame_id: str = FRAME_ID) -> int:
    """Byte offset, in a serialized ``uav_coop_msgs/RadioDelivery`` (its 4-byte encapsulation
    header included), of the length of its ``messages`` sequence: where the world splices the
    radioed TeamMessages in as bytes (``uav_coop_ros.splice``)."""
    cdr = _CdrSize()
    cdr.header(frame_id)
    cdr.put(4)  # step
    cdr.put(2)  # receiver
    cdr.put(4)  # messages: length
    return 4 + cdr.offset - 4


def transit_report_size(with_threat: bool, frame_id: str = FRAME_ID) -> int:
    """Serialized size in bytes of a ``uav_coop_msgs/TransitReport`` (see
    :func:`team_message_size`)."""
    cdr = _CdrSize()
    cdr.header(frame_id)
    cdr.put(2)  # sender
    cdr.put(4)  # seq
    cdr.put(4)  # step
    cdr.put(8, 3)  # x, y, heading_rad
    cdr.put(1)  # arrived
    cdr.put(4)  # threat: length
    if with_threat:
        cdr.put(8, 4)
    cdr.put(1, AUTH_TAG_BYTES)  # auth_tag
    return 4 + cdr.offset


def pose_topic(uav_id: int) -> str:
    """Where UAV N is, each step (``geometry_msgs/PoseStamped``, frame ``map``; the world's
    truth, published while someone listens)."""
    return f"{uav_ns(uav_id)}/pose"


def transit_out_topic(uav_id: int) -> str:
    """What UAV N radios in the transit phase (``TransitReport``)."""
    return f"{uav_ns(uav_id)}/transit_out"


def teammates_topic(uav_id: int) -> str:
    return f"{uav_ns(uav_id)}/teammates"


def teammate_markers_topic(uav_id: int) -> str:
    return f"{uav_ns(uav_id)}/teammate_markers"


#: The ground station's namespace; its id on the radio is the team size N (UAVs are 0..N-1).
GROUND_NS = "ground"
GROUND_RADIO_OUT_TOPIC = f"{GROUND_NS}/radio_out"
GROUND_RADIO_IN_TOPIC = f"{GROUND_NS}/radio_in"


def ground_id(n_uavs: int) -> int:
    """The ground station's node id on the radio: the first id after the UAVs'."""
    return n_uavs


#: The ground station's reference paths for the transit phase (latched).
REFERENCE_PLAN_TOPIC = f"{GROUND_NS}/reference_plan"
#: The Pareto set of the offline plan, a λ sweep's non-dominated plans (latched).
PARETO_FRONT_TOPIC = f"{GROUND_NS}/pareto_front"


def reference_curve_topic(uav_id: int) -> str:
    """The curve UAV N flies in the transit: its reference path smoothed for its turn limit."""
    return f"{uav_ns(uav_id)}/reference_curve"


def reference_path_topic(uav_id: int) -> str:
    return f"{uav_ns(uav_id)}/reference_path"
