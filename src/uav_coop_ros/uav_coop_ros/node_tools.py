"""What every uav_coop node shares: the protocol's named QoS specs as rclpy profiles,
simulated time stamps, quiet lock-step endpoints, and the Jazzy ``main()`` of a node.

Pure but for :func:`run_node`, which spins a node: no node state lives here.
"""

from __future__ import annotations

import cProfile
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import rclpy
from builtin_interfaces.msg import Time
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.duration import Duration
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

from uav_coop import protocol
from uav_coop.protocol import QosSpec
from uav_coop.sim.nodes.liveness import WorldLiveness
from uav_coop_msgs.msg import Heartbeat
from uav_coop_ros.auth import STATUS_ROLE, Keyring
from uav_coop_ros.refusals import Refusals

# The lock-step endpoints come in matched pairs with one named profile (uav_coop.protocol),
# so rclpy's default QoS-event handlers would only add waitables: rebuilding the wait set
# with them cost a quarter of every step.
QUIET_PUB = PublisherEventCallbacks(use_default_callbacks=False)
QUIET_SUB = SubscriptionEventCallbacks(use_default_callbacks=False)


def listened(*publishers: Any, always: bool = False) -> bool:
    """Whether any of ``publishers`` has a subscriber (or ``always``): a display message
    nobody reads is not built (at 16 UAVs and more, building them cost more than the step)."""
    return always or any(p.get_subscription_count() > 0 for p in publishers)


def to_listeners(publisher: Any, build: Callable[[], Any], always: bool = False) -> None:
    """``publisher.publish(build())`` if anyone listens (or ``always``)."""
    if listened(publisher, always=always):
        publisher.publish(build())


def lockstep_publisher(node: Node, msg_type: Any, topic: str) -> Any:
    """A publisher of the lock-step exchange: its named profile, no QoS-event handlers."""
    return node.create_publisher(msg_type, topic, qos_profile(protocol.LOCKSTEP), event_callbacks=QUIET_PUB)


def lockstep_subscription(
    node: Node, msg_type: Any, topic: str, callback: Callable[[Any], None], raw: bool = False
) -> Any:
    """A subscription of the lock-step exchange: its named profile, no QoS-event handlers;
    ``raw``: the callback gets the serialized bytes, unchecked (``uav_coop_ros.splice``)."""
    return node.create_subscription(
        msg_type, topic, callback, qos_profile(protocol.LOCKSTEP), event_callbacks=QUIET_SUB, raw=raw
    )


#: The world's node name (start_world.sh, WorldNode): the reader every lock-step writer waits for.
WORLD_NODE = "world_sim"
#: The recorder's node name (start_recorder.sh): a recorded mission's writers wait for it too.
RECORDER_NODE = "recorder"


def reader_names(node: Node, topic: str) -> set[str]:
    """The names of the nodes whose readers on ``topic`` this node has matched."""
    return {info.node_name for info in node.get_subscriptions_info_by_topic(topic)}


class JoinWhenHeard:
    """Subscribe to the lock-step inputs only once every lock-step writer of this node is
    heard by the world's reader (node :data:`WORLD_NODE`). The topics are VOLATILE
    (protocol.LOCKSTEP): a message published before its writer matched would be lost. The
    world starts a mission once it has matched this node's readers, so a node whose readers
    exist has writers the world hears. Readers are told apart by their node's name: a viewer
    (Foxglove, ``ros2 topic echo``) reading the same topics is not the world.

    A recorded mission (``recorded``: ``run_mission.sh --record``) also waits for the
    recorder (node :data:`RECORDER_NODE`) on each lock-step writer and on each of ``others``
    (the node's other writers: maps, plans, markers), so the bag misses nothing from the
    first step. ``reader``: the node to wait for instead of the world's (a benchmark's).
    Polled on the steady clock: it never blocks a callback."""

    def __init__(
        self,
        node: Node,
        writers: Sequence[Any],
        subscribe: Callable[[], None],
        recorded: bool = False,
        others: Sequence[Any] = (),
        reader: str = WORLD_NODE,
    ) -> None:
        from rclpy.clock import Clock, ClockType

        self.node, self.subscribe = node, subscribe
        recorder = {RECORDER_NODE} if recorded else set()
        self.needed = [(w, {reader} | recorder) for w in writers] + [(w, recorder) for w in others if recorder]
        self.joined = False
        self.timer = node.create_timer(0.02, self.check, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.check()

    def check(self) -> None:
        if self.joined or not all(names <= reader_names(self.node, w.topic_name) for w, names in self.needed):
            return
        self.joined = True
        self.timer.cancel()
        self.node.destroy_timer(self.timer)
        self.subscribe()


def qos_profile(spec: QosSpec) -> QoSProfile:
    """The rclpy profile of one of :mod:`uav_coop.protocol`'s named QoS specs."""
    profile = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=spec.depth,
        reliability=ReliabilityPolicy.RELIABLE if spec.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local else DurabilityPolicy.VOLATILE,
    )
    if spec.liveliness_lease_s is not None:
        profile.liveliness = LivelinessPolicy.AUTOMATIC
        profile.liveliness_lease_duration = Duration(nanoseconds=round(spec.liveliness_lease_s * 1e9))
    return profile


def latched_reader() -> QoSProfile:
    """What a node that *acts* on a latched topic subscribes with: the latched profile, but a
    queue deeper than the writer's one sample. A reader keeps its last ``depth`` samples of
    all writers together, so with depth 1 any publisher on the domain could push the honest
    message out before it is taken; a refused forgery must not cost the real one."""
    profile = qos_profile(protocol.LATCHED)
    profile.depth = 16
    return profile


def sim_time(step: int, step_period_s: float) -> Time:
    """Simulated time of step ``k`` (:func:`uav_coop.protocol.sim_time`) as a message."""
    sec, nanosec = protocol.sim_time(step, step_period_s)
    return Time(sec=sec, nanosec=nanosec)


@dataclass(frozen=True)
class Param:
    """One node parameter: its name, typed default, description and (for numbers) the closed
    range it must lie in; rclpy refuses a value of another type or out of the range."""

    name: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None

    def descriptor(self) -> ParameterDescriptor:
        d = ParameterDescriptor(description=self.description)
        if self.low is not None and self.high is not None:
            if isinstance(self.default, int) and not isinstance(self.default, bool):
                d.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high), step=1)]
            else:
                d.floating_point_range = [
                    FloatingPointRange(from_value=float(self.low), to_value=float(self.high), step=0.0)
                ]
        return d


def declare(node: Node, params: Sequence[Param]) -> dict[str, Any]:
    """Declare ``params`` on ``node``; returns their values (overrides applied)."""
    return {p.name: node.declare_parameter(p.name, p.default, p.descriptor()).value for p in params}


def fixed_for_the_mission(params: Sequence[Any]) -> SetParametersResult:
    """A node's parameters callback: every change refused (a mission's nodes must agree)."""
    return SetParametersResult(successful=False, reason="parameters are fixed for the mission")


def refuse_renamed(node: Node, renamed: dict[str, str]) -> None:
    """Parameters that now have another name: each old name is declared (so that a value given
    for it is seen, not silently ignored) and refused with ``ValueError`` naming the new one."""
    for old, new in renamed.items():
        value = node.declare_parameter(old, "", ParameterDescriptor(description=f"renamed: {new}")).value
        if value != "":
            raise ValueError(f"parameter {old}: renamed {new} (one name per concept)")


N = TypeVar("N", bound=Node)

#: A folder: each node process profiles its spin (cProfile) into ``NAME-PID.prof`` there.
#: For the benchmarks (tests/bench/ros/bench_distribution.py --profile); off when unset.
PROFILE_ENV = "UAV_COOP_PROFILE"


class _profiled:
    """The spin under cProfile when ``$UAV_COOP_PROFILE`` names a folder; else nothing."""

    def __init__(self, name: str) -> None:
        folder = os.environ.get(PROFILE_ENV, "")
        if folder and not os.path.isdir(folder):  # a mistake in a debugging aid: said, never fatal
            print(f"{name}: {PROFILE_ENV}={folder} is not a folder; not profiling", file=sys.stderr)
            folder = ""
        self.path = os.path.join(folder, f"{name}-{os.getpid()}.prof") if folder else ""
        self.profile = cProfile.Profile(time.process_time) if self.path else None  # CPU, not waits

    def __enter__(self) -> None:
        if self.profile is not None:
            self.profile.enable()

    def __exit__(self, *exc: object) -> None:
        if self.profile is not None:
            self.profile.disable()
            try:
                self.profile.dump_stats(self.path)
            except OSError as error:
                print(f"{PROFILE_ENV}: could not write {self.path}: {error.strerror or error}", file=sys.stderr)


def run_node(
    name: str,
    make: Callable[[], N],
    finished: Callable[[N], bool],
    user_errors: tuple[type[BaseException], ...] = (ValueError,),
    args: list[str] | None = None,
    spin_timeout_s: float = 0.1,
    on_stop: Callable[[N], None] | None = None,
) -> int:
    """The Jazzy ``main()`` of a node: :func:`run_nodes` with one."""
    return run_nodes(name, [make], finished, user_errors, args, spin_timeout_s, on_stop)


def run_nodes(
    name: str,
    makes: Sequence[Callable[[], N]],
    finished: Callable[[N], bool],
    user_errors: tuple[type[BaseException], ...] = (ValueError,),
    args: list[str] | None = None,
    spin_timeout_s: float = 0.1,
    on_stop: Callable[[N], None] | None = None,
) -> int:
    """The Jazzy ``main()`` of one or several nodes in one process: init, build them, spin
    them on one rclpy EventsExecutor (C++, no wait-set rebuild per callback: it doubles the
    lock-step rate of the Python SingleThreadedExecutor) until ``finished`` holds for every
    one, then destroy them and shut down.

    A user's mistake (a parameter of the wrong type or range, or one of ``user_errors``:
    a bad scenario, option or value) exits 2 with one line naming it, never a traceback.
    ``on_stop(node)`` runs for each node stopped (SIGINT, SIGTERM, a shutdown) before it
    has finished: what it must leave behind, it leaves then."""
    rclpy.init(args=args)
    nodes: list[N] = []
    try:
        for make in makes:
            nodes.append(make())
        executor = EventsExecutor()
        for node in nodes:
            executor.add_node(node)
        with _profiled(name):
            while rclpy.ok() and not all(finished(n) for n in nodes):
                executor.spin_once(timeout_sec=spin_timeout_s)
        for node in nodes:
            if not finished(node) and on_stop is not None:
                on_stop(node)  # rclpy's signal handler shut the context down between callbacks
            elif getattr(node, "recorded", False):
                wait_until_heard(node)
        return 0
    except ParameterException as exc:  # a parameter of the wrong type or out of its range
        print(f"{name}: bad parameter: {exc}", file=sys.stderr)
        return 2
    except user_errors as exc:
        print(f"{name}: {exc.args[0] if exc.args else exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        for node in nodes:
            if on_stop is not None and not finished(node):
                on_stop(node)
        return 0
    except _rclpy.RCLError:
        # A signal shut the context down while a callback was publishing ("publisher's
        # context is invalid"): a stop like any other, and what must be left is left.
        if rclpy.ok():
            raise
        for node in nodes:
            if on_stop is not None and not finished(node):
                on_stop(node)
        return 0
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()


#: Wall seconds a recorded node waits at its end for its last messages to be acknowledged.
ACK_WAIT_S = 5.0


def wait_until_heard(node: Node, timeout_s: float = ACK_WAIT_S) -> bool:
    """At a recorded node's end (after its spin, never in a callback): wait until every
    reliable reader, the recorder's too, has acknowledged each of its writers' messages. A
    node that left at once could take its last messages with it: a reliable sample a reader
    has not taken yet is resent only by a writer that still exists."""
    from rclpy.duration import Duration

    deadline = Duration(nanoseconds=round(timeout_s * 1e9))
    return all(p.wait_for_all_acked(deadline) for p in node.publishers)


class PeerWatch:
    """Notices when the world is gone and calls ``on_gone`` once: no authentic, fresh
    heartbeat (``protocol.WORLD_ALIVE_TOPIC``) for ``protocol.HEARTBEAT_OVERDUE_S``, and
    still none ``grace_s`` wall seconds later
    (:class:`~uav_coop.sim.nodes.liveness.WorldLiveness` decides). A heartbeat without this
    mission's tag is refused and counted; a replayed one is no news. A node started before
    its world simply waits for it."""

    #: Wall seconds between two looks.
    CHECK_PERIOD_S = 0.5
    #: The default ``grace_s``.
    GRACE_S = 3.0

    def __init__(
        self, node: Node, keys: Keyring, refusals: Refusals, on_gone: Callable[[], None], grace_s: float = GRACE_S
    ) -> None:
        from rclpy.clock import Clock, ClockType

        self.node, self.keys, self.refusals, self.on_gone = node, keys, refusals, on_gone
        self.topic = protocol.WORLD_ALIVE_TOPIC
        self.liveness = WorldLiveness(grace_s, protocol.HEARTBEAT_OVERDUE_S)
        self.fired = False
        self._clock = Clock(clock_type=ClockType.STEADY_TIME)
        self.subscription = node.create_subscription(
            Heartbeat, self.topic, self._on_heartbeat, qos_profile(protocol.WORLD_ALIVE)
        )
        self.timer = node.create_timer(self.CHECK_PERIOD_S, self.check, clock=self._clock)

    def _now(self) -> float:
        return self._clock.now().nanoseconds * 1e-9

    def _on_heartbeat(self, msg: Heartbeat) -> None:
        if not self.keys.verify(msg, STATUS_ROLE):
            self.refusals.refuse(self.topic, "auth_tag: not this mission's world")
            return
        self.liveness.heartbeat(self._now(), msg.started_ns, msg.sequence)

    def check(self) -> None:
        if self.liveness.check(self._now()) and not self.fired:
            self.fired = True
            self.on_gone()


class TwinWatch:
    """Watches ``topic`` (a node's own lock-step output) for another node flying its UAV.

    Proof is a message there (its bytes, as they came) that ``authentic(raw)`` (the mission's
    tag) and that this node did not send: every message it publishes through :meth:`own`
    (bytes, as :meth:`Keyring.sign_bytes` makes them) is noted while it is young,
    so its own, come back (or replayed by anyone), prove nothing. Heard while the node is
    younger than ``grace_s`` wall seconds: ``on_twin(topic, True)``, once. A second
    publisher of the node's name in the graph proves nothing (anyone can take any name): it
    only gets ``on_twin(topic, False)``, once, for a warning. Past the grace the watch reads
    and notes no more (its own messages would cost it a decode each)."""

    def __init__(
        self,
        node: Node,
        topic: str,
        msg_type: Any,
        grace_s: float,
        authentic: Callable[[bytes], bool],
        on_twin: Callable[[str, bool], None],
    ) -> None:
        from rclpy.clock import Clock, ClockType

        self.node, self.topic, self.grace_s, self.authentic, self.on_twin = node, topic, grace_s, authentic, on_twin
        self.clock = Clock(clock_type=ClockType.STEADY_TIME)
        self.born = self.clock.now().nanoseconds
        self.proven = self.named = False
        self.sent: set[bytes] = set()
        self.subscription: Any = lockstep_subscription(node, msg_type, topic, self._on_message, raw=True)
        node.create_timer(0.5, self.check, clock=self.clock)

    @property
    def young(self) -> bool:
        return (self.clock.now().nanoseconds - self.born) * 1e-9 < self.grace_s

    def own(self, publisher: Any) -> NotedPublisher:
        """``publisher`` (of ``topic``), each message it publishes noted as this node's."""
        return NotedPublisher(publisher, self)

    def _on_message(self, raw: bytes) -> None:
        if self.proven or not self.young or raw in self.sent or not self.authentic(raw):
            return
        self.proven = True
        self.on_twin(self.topic, True)

    def check(self) -> None:
        if self.subscription is not None and not self.young:
            self.node.destroy_subscription(self.subscription)
            self.subscription, self.sent = None, set()
        if self.named or self.proven:
            return
        name = self.node.get_name()
        if sum(1 for i in self.node.get_publishers_info_by_topic(self.topic) if i.node_name == name) > 1:
            self.named = True
            self.on_twin(self.topic, False)


class NotedPublisher:
    """A publisher whose messages a :class:`TwinWatch` notes (while it still reads its topic)
    before they go out; everything else is the publisher's."""

    def __init__(self, publisher: Any, watch: TwinWatch) -> None:
        self.publisher, self.watch = publisher, watch

    def publish(self, raw: bytes) -> None:
        if self.watch.subscription is not None:
            self.watch.sent.add(raw)
        self.publisher.publish(raw)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.publisher, name)


#: The parameter of every node that watches its world (UAV, station): PeerWatch's grace.
WORLD_GRACE = Param(
    "world_grace_s",
    PeerWatch.GRACE_S,
    "wall seconds a world once heard may stay without a fresh, authentic heartbeat before this node leaves",
    0.1,
    3600.0,
)
