"""The world node: owns the truth, integrates kinematics, senses, keeps lock-step time and
relays the radio through the scenario's channel models (a thin adapter over
:class:`uav_coop.sim.world.World` and :class:`uav_coop.sim.relay.Relay`).

The step cycle is in :mod:`uav_coop.protocol`. Everything is driven by callbacks and one
short timer that checks deadlines: nothing blocks. A UAV that misses ``max_missed``
deadlines in a row is marked lost and the mission goes on without it; a command for an
old step is counted and never applied.
"""

from __future__ import annotations

import sys
import time
from enum import Enum
from pathlib import Path

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from visualization_msgs.msg import MarkerArray

from uav_coop import protocol
from uav_coop.scenario import ScenarioError, load_scenario
from uav_coop.sim.ingress import search_scenario, search_starts
from uav_coop.sim.relay import Relay
from uav_coop.sim.runner import MissionResult, build_result, place, record_states, relay_summary
from uav_coop.sim.transit import TransitResult, TransitWorld, offline_plan, transit_foraging, transit_result
from uav_coop.sim.world import World
from uav_coop_msgs.msg import (
    Command,
    GroundReport,
    LinkStats,
    MissionStatus,
    Observation,
    RadioDelivery,
    TeamMessage,
    TransitReport,
)
from world_sim import conversions as conv

# The lock-step endpoints come in matched pairs with one named profile (uav_coop.protocol),
# so rclpy's default QoS-event handlers would only add waitables: rebuilding the wait set
# with them cost a quarter of every step.
QUIET_PUB = PublisherEventCallbacks(use_default_callbacks=False)
QUIET_SUB = SubscriptionEventCallbacks(use_default_callbacks=False)


class Phase(Enum):
    WAITING = "waiting for UAVs"
    PACING = "pacing to pace_s"
    RADIO = "collecting radio"
    COMMAND = "collecting commands"
    DONE = "done"


def _seconds(descr: str, low: float, high: float) -> ParameterDescriptor:
    return ParameterDescriptor(
        description=descr, floating_point_range=[FloatingPointRange(from_value=low, to_value=high, step=0.0)]
    )


class WorldNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__("world_sim", **kwargs)
        self.declare_parameter(
            "scenario", "default", ParameterDescriptor(description="scenario file (YAML) or built-in name")
        )
        self.declare_parameter(
            "seed",
            -1,
            ParameterDescriptor(
                description="seed of the channel models; -1: the scenario's",
                integer_range=[IntegerRange(from_value=-1, to_value=2**31 - 1, step=1)],
            ),
        )
        self.declare_parameter(
            "algorithm",
            "",
            ParameterDescriptor(description="the UAVs' planner, recorded in results.json; empty: the scenario's"),
        )
        self.declare_parameter(
            "teammates",
            "",
            ParameterDescriptor(
                description="the UAVs' teammate policy (naive, olfo), recorded in results.json; empty: the scenario's"
            ),
        )
        self.declare_parameter(
            "out_dir", "", ParameterDescriptor(description="folder for results.json at the end; empty: write nothing")
        )
        self.declare_parameter(
            "step_deadline_s",
            2.0,
            _seconds(
                "wall seconds to wait for each phase of a step before going on without the late UAVs", 0.01, 3600.0
            ),
        )
        self.declare_parameter(
            "max_missed",
            3,
            ParameterDescriptor(
                description="deadlines a UAV may miss in a row before it is marked lost",
                integer_range=[IntegerRange(from_value=1, to_value=1000, step=1)],
            ),
        )
        self.declare_parameter(
            "startup_timeout_s",
            60.0,
            _seconds("wall seconds to wait for every UAV to connect before step 0", 0.1, 3600.0),
        )
        self.declare_parameter("step_period_s", 1.0, _seconds("simulated seconds per step (/clock)", 1e-6, 3600.0))
        self.declare_parameter(
            "stats_every",
            10,
            ParameterDescriptor(
                description="publish per-link stats and ground-truth markers every N steps (and at the end)",
                integer_range=[IntegerRange(from_value=1, to_value=100000, step=1)],
            ),
        )
        self.declare_parameter(
            "pace_s",
            0.0,
            _seconds(
                "least wall seconds per step, to watch a mission live; 0: as fast as the UAVs answer", 0.0, 3600.0
            ),
        )
        self.declare_parameter(
            "stay_up",
            False,
            ParameterDescriptor(description="keep the node (and its latched topics) up after the mission ends"),
        )

        self.scenario = load_scenario(self.get_parameter("scenario").value)
        seed = int(self.get_parameter("seed").value)
        if seed >= 0:
            from dataclasses import replace

            self.scenario = replace(self.scenario, seed=seed)
        self.algorithm = (self.get_parameter("algorithm").value or self.scenario.algorithm).lower()
        self.teammates = self.get_parameter("teammates").value or self.scenario.teammates.policy
        out_dir = self.get_parameter("out_dir").value
        self.out_dir = Path(out_dir) if out_dir else None
        self.deadline_s = float(self.get_parameter("step_deadline_s").value)
        self.max_missed = int(self.get_parameter("max_missed").value)
        self.startup_timeout_s = float(self.get_parameter("startup_timeout_s").value)
        self.step_period = float(self.get_parameter("step_period_s").value)
        self.stay_up = bool(self.get_parameter("stay_up").value)
        self.pace_s = float(self.get_parameter("pace_s").value)
        self.stats_every = int(self.get_parameter("stats_every").value)

        # An ingress mission (scenario transit:) flies the transit phase first; the search
        # starts where it ended (uav_coop.sim.ingress).
        spec = self.scenario.transit
        self.transit: TransitWorld | None = None
        self.search = self.scenario
        if spec is not None:
            if self.scenario.ground is None:
                raise ScenarioError(
                    self.scenario.source,
                    [
                        "ground: is required with transit: in the ROS system (the ground station replans "
                        "after a pop-up threat and radios the new plan); `uavcoop transit` flies it without one"
                    ],
                )
            self.transit = TransitWorld(self.scenario, transit_foraging(spec))
            self.search = search_scenario(self.scenario)
            t0 = time.perf_counter()
            self.transit_plan = offline_plan(self.scenario)  # the record's reference paths (the station's revision 0)
            self.transit_plan_s = time.perf_counter() - t0
        self.transit_result: TransitResult | None = None
        self.adopted: list[int | None] = [None] * len(self.scenario.public.vehicles)
        self.station_plan = None  # the first plan the station radioed (transit)
        self.clock_offset = 0  # the search's step 0 comes after the transit's steps on /clock
        pub = self.search.public
        self.n = len(pub.vehicles)
        self.world = World(pub, self.scenario.truth)
        ground = self.scenario.ground
        self.relay: Relay[TeamMessage | TransitReport | GroundReport] = Relay(
            self.scenario.comms, self.scenario.seed, self.n, None if ground is None else ground.comms
        )
        self.ground_id = self.relay.ground_id  # None: no ground station in this scenario
        self.trajectories: list[list[list[int]]] = [[] for _ in range(self.n)]
        if self.transit is None:
            record_states(self.world, self.trajectories)

        lockstep = conv.qos_profile(protocol.LOCKSTEP)
        latched = conv.qos_profile(protocol.LATCHED)
        self.observation_pubs = [
            self.create_publisher(Observation, protocol.observation_topic(i), lockstep, event_callbacks=QUIET_PUB)
            for i in range(self.n)
        ]
        self.radio_in_pubs = [
            self.create_publisher(RadioDelivery, protocol.radio_in_topic(i), lockstep, event_callbacks=QUIET_PUB)
            for i in range(self.n)
        ]
        for i in range(self.n):
            self.create_subscription(
                TeamMessage, protocol.radio_out_topic(i), self._on_radio, lockstep, event_callbacks=QUIET_SUB
            )
            self.create_subscription(
                Command, protocol.command_topic(i), self._on_command, lockstep, event_callbacks=QUIET_SUB
            )
            if self.transit is not None:
                self.create_subscription(
                    TransitReport,
                    protocol.transit_out_topic(i),
                    self._on_transit_radio,
                    lockstep,
                    event_callbacks=QUIET_SUB,
                )
        if self.ground_id is not None:
            self.ground_in_pub = self.create_publisher(
                RadioDelivery, protocol.GROUND_RADIO_IN_TOPIC, lockstep, event_callbacks=QUIET_PUB
            )
            self.create_subscription(
                GroundReport,
                protocol.GROUND_RADIO_OUT_TOPIC,
                self._on_ground_radio,
                lockstep,
                event_callbacks=QUIET_SUB,
            )
        self.clock_pub = self.create_publisher(Clock, protocol.CLOCK_TOPIC, conv.qos_profile(protocol.CLOCK))
        self.status_pub = self.create_publisher(MissionStatus, protocol.MISSION_STATUS_TOPIC, latched)
        self.link_pub = self.create_publisher(LinkStats, protocol.LINK_STATS_TOPIC, conv.qos_profile(protocol.STATS))
        self.marker_pub = self.create_publisher(MarkerArray, protocol.TRUTH_MARKERS_TOPIC, latched)

        self.phase = Phase.WAITING
        self.started = time.monotonic()
        self.deadline = self.started + self.startup_timeout_s
        self.readings: dict[int, object] = {}
        self.radios: dict[int, TeamMessage | TransitReport] = {}
        self.commands: dict[int, int | float] = {}
        self.missed_in_a_row = dict.fromkeys(range(self.n), 0)
        # The ground station's report for each coming step, sent when it got the previous
        # step's delivery; it misses deadlines and is marked lost like a UAV.
        self.ground_reports: dict[int, GroundReport] = {}
        self.ground_missed = 0
        self.ground_lost = False
        self.ground_transmissions = 0
        self.ground_repeated = 0
        self.answered: set[int] = set()
        self.late_commands = 0
        self.late_radio = 0
        self.step_started = 0.0
        self.cpu_at_step0 = time.process_time()
        self.step_seconds: list[float] = []
        self.result: MissionResult | None = None
        self.done = False
        self.timer = self.create_timer(0.01, self._tick)
        self.get_logger().info(f"world ready: scenario {self.scenario.name}, {self.n} UAVs, waiting for them")

    # --- lock-step machine -----------------------------------------------------------------
    @property
    def live(self) -> set[int]:
        return set(range(self.n)) - self.world.lost

    def _mark_lost(self, uav: int) -> None:
        self.world.mark_lost(uav)
        if self.transit is not None and self.in_transit:
            self.transit.mark_lost(uav)

    @property
    def in_transit(self) -> bool:
        return self.transit is not None and self.transit_result is None

    @property
    def step(self) -> int:
        """The current phase's step (the transit counts from 1, the search from 0)."""
        return self.transit.step if self.in_transit and self.transit is not None else self.world.step

    @property
    def phase_code(self) -> int:
        return Observation.PHASE_TRANSIT if self.in_transit else Observation.PHASE_SEARCH

    def _stamp(self, step: int):
        return conv.sim_time(self.clock_offset + step, self.step_period)

    def _connected(self, i: int) -> bool:
        return (
            self.observation_pubs[i].get_subscription_count() > 0
            and self.radio_in_pubs[i].get_subscription_count() > 0
            and self.count_publishers(protocol.command_topic(i)) > 0
            and self.count_publishers(protocol.radio_out_topic(i)) > 0
            and (self.transit is None or self.count_publishers(protocol.transit_out_topic(i)) > 0)
        )

    def _ground_connected(self) -> bool:
        return (
            self.ground_in_pub.get_subscription_count() > 0
            and self.count_publishers(protocol.GROUND_RADIO_OUT_TOPIC) > 0
        )

    @property
    def _ground_due(self) -> bool:
        """Step k's radio phase waits for the station's report for k (it sends none for a
        phase's first step: it has heard nothing of the phase yet)."""
        first = 1 if self.in_transit else 0
        return self.ground_id is not None and not self.ground_lost and self.step > first

    def _tick(self) -> None:
        now = time.monotonic()
        if self.phase is Phase.WAITING:
            ready = [i for i in range(self.n) if self._connected(i)]
            ground_ready = self.ground_id is None or self._ground_connected()
            if (len(ready) == self.n and ground_ready) or now > self.deadline:
                for i in set(range(self.n)) - set(ready):
                    self.get_logger().warning(f"UAV {i} did not connect within {self.startup_timeout_s} s: lost")
                    self._mark_lost(i)
                if not ground_ready:
                    self.get_logger().warning(
                        f"the ground station did not connect within {self.startup_timeout_s} s: lost"
                    )
                    self.ground_lost = True
                station = "" if self.ground_id is None else f" and the ground station{'' if ground_ready else ' not'}"
                self.get_logger().info(f"{len(ready)} of {self.n} UAVs{station} connected; starting")
                self._begin_step()
        elif self.phase is Phase.RADIO and now > self.deadline:
            self._relay()
        elif self.phase is Phase.COMMAND and now > self.deadline:
            self._advance()
        elif self.phase is Phase.PACING and now >= self.deadline:
            self._begin_step()

    def _mission_over(self) -> bool:
        return self.world.all_found or self.world.step >= self.scenario.public.k_max or not self.live

    def _begin_step(self) -> None:
        if self.in_transit:
            assert self.transit is not None
            if not self.transit.done:
                self._begin_transit_step()
                return
            self._end_transit()
        k = self.world.step
        self.step_started = time.monotonic()
        if k == 0:  # the search's own CPU per step (a transit's is in its timing)
            self.cpu_at_step0 = time.process_time()
        self.readings = {r.vehicle_id: r for r in self.world.sense()}
        over = self._mission_over()
        stamp = self._stamp(k)
        # The observations first: they start the UAVs' work; the bookkeeping below overlaps it.
        for i in sorted(self.live):
            msg = conv.observation_to_msg(self.world.states[i], self.readings.get(i), k, over, stamp)
            self.observation_pubs[i].publish(msg)
        self.clock_pub.publish(conv.clock_to_msg(self.clock_offset + k, self.step_period))
        if over:
            self._finish()
            return
        self.radios = {}
        self.answered = set()
        self.phase = Phase.RADIO
        self.deadline = time.monotonic() + self.deadline_s
        self.status_pub.publish(conv.mission_status_to_msg(self.scenario, self.world, False, self.late_commands, stamp))
        if k > 0 and k % self.stats_every == 0:
            self._publish_stats(stamp)

    # --- transit (ingress) phase --------------------------------------------------------------
    def _begin_transit_step(self) -> None:
        assert self.transit is not None
        k = self.transit.step
        self.step_started = time.monotonic()
        if k == 1:
            self.cpu_at_step0 = time.process_time()
        sensed = self.transit.sense()
        stamp = self._stamp(k)
        for i in sorted(self.live):
            msg = conv.transit_observation_to_msg(
                i, k, self.transit.poses[i], self.transit.arrived[i], sensed[i], stamp
            )
            self.observation_pubs[i].publish(msg)
        self.clock_pub.publish(conv.clock_to_msg(k, self.step_period))
        self.radios = {}
        self.answered = set()
        self.phase = Phase.RADIO
        self.deadline = time.monotonic() + self.deadline_s
        live, lost = sorted(self.live), sorted(self.world.lost)
        self.status_pub.publish(conv.transit_status_to_msg(self.scenario, k, live, lost, self.late_commands, stamp))
        if k % self.stats_every == 0:
            self._publish_stats(stamp)

    def _on_transit_radio(self, msg: TransitReport) -> None:
        sender = int(msg.sender)
        if not self.in_transit or self.phase is not Phase.RADIO or msg.step != self.step or sender not in self.live:
            self.late_radio += 1
            return
        self.radios[sender] = msg
        if self.transit is not None:
            self.transit.radioed(sender, int(msg.step), len(msg.threat) > 0)
        self._relay_if_complete()

    def _end_transit(self) -> None:
        """The transit is over: record it, place the UAVs at their ingress points and start
        the search with a fresh relay (a UAV that did not arrive is out of the search)."""
        assert self.transit is not None
        t = self.transit
        replanned = None
        replan_ms = 0.0
        planned_step = None
        if self.station_plan is not None:
            replanned = conv.paths_from_packet(self.station_plan)
            replan_ms = float(self.station_plan.planning_ms)
            planned_step = int(self.station_plan.planned_step)
        self.transit_result = transit_result(
            t,
            self.transit_plan,
            replanned,
            list(self.adopted),
            planned_step,
            self.teammates,
            {k: int(v) for k, v in self.relay.totals().items()},
            {"offline_plan_s": round(self.transit_plan_s, 4), "replan_ms": round(replan_ms, 3)},
        )
        self.transit_step_seconds = list(self.step_seconds)
        cpu_ms = 1e3 * (time.process_time() - self.cpu_at_step0) / max(len(self.transit_step_seconds), 1)
        self.transit_result.timing["world_cpu_ms_per_step"] = round(cpu_ms, 3)
        before = set(self.world.lost)
        place(self.world, search_starts(t))
        stamp = self._stamp(t.step)
        for i in sorted(self.world.lost - before):
            self.get_logger().warning(f"UAV {i} did not reach its ingress point in {t.spec.max_steps} steps: out")
            msg = conv.transit_observation_to_msg(i, t.step, t.poses[i], False, None, stamp)
            msg.mission_over = True
            self.observation_pubs[i].publish(msg)
        survival = ", ".join(f"{s:.3f}" for s in self.transit_result.survival)
        popup = self.transit_result.popup
        self.get_logger().info(
            f"transit over after {self.transit_result.steps} steps: arrived {sum(t.arrived)}/{t.n}, survival "
            f"{survival}, turn-limit violations {self.transit_result.turn_violations}, pop-up "
            f"{'avoided' if popup.get('avoided') else 'not avoided' if popup.get('scheduled') else 'none'}; "
            "search begins"
        )
        ground = self.scenario.ground
        self.relay = Relay(self.scenario.comms, self.scenario.seed, self.n, None if ground is None else ground.comms)
        self.ground_reports = {}
        self.ground_missed = 0
        self.clock_offset = t.step
        record_states(self.world, self.trajectories)

    # --- radio -------------------------------------------------------------------------------
    def _on_radio(self, msg: TeamMessage) -> None:
        sender = int(msg.sender)
        if self.in_transit or self.phase is not Phase.RADIO or msg.step != self.world.step or sender not in self.live:
            self.late_radio += 1
            return
        self.radios[sender] = msg
        self._relay_if_complete()

    def _on_ground_radio(self, msg: GroundReport) -> None:
        step = int(msg.step)
        if msg.phase != self.phase_code:
            return  # its answer to the transit's last delivery: the search has begun
        # It answers step k's delivery with its report for k + 1, usually while the UAVs
        # are still planning step k.
        if self.ground_lost or msg.sender != self.ground_id or not self.step <= step <= self.step + 1:
            self.late_radio += 1
            return
        if step == self.step and self.phase in (Phase.COMMAND, Phase.DONE):
            self.late_radio += 1  # that step's radio phase is over
            return
        self.ground_reports[step] = msg
        if self.phase is Phase.RADIO:
            self._relay_if_complete()

    def _relay_if_complete(self) -> None:
        if self.live <= set(self.radios) and (not self._ground_due or self.step in self.ground_reports):
            self._relay()

    def _relay(self) -> None:
        k = self.step
        transit = self.in_transit
        if transit and self.transit is not None:
            positions = self.transit.positions()
        else:
            positions = {vid: state.cell for vid, state in self.world.states.items()}
        lost = set(self.world.lost)
        if self.ground_id is not None:
            assert self.scenario.ground is not None
            positions[self.ground_id] = self.scenario.ground.cell
            self._ground_deadline(k)
            if self.ground_lost:
                lost.add(self.ground_id)
        gone = frozenset(lost)
        for sender in sorted(self.radios):
            msg = self.radios[sender]
            if isinstance(msg, TransitReport):
                size = protocol.transit_report_size(len(msg.threat) > 0)
            else:
                size = protocol.team_message_size(len(msg.sensed_x), len(msg.plan_x))
            self.relay.offer(sender, k, positions, self.relay.nodes, msg, gone, size, seq=int(msg.seq))
        beacon = self.ground_reports.pop(k, None)
        # In the transit the station radios only once it has a plan (its first packet).
        if beacon is not None and (not transit or beacon.plan):
            size = protocol.ground_report_size(
                [(len(m.sensed_x), len(m.plan_x)) for m in beacon.relayed], conv.plan_shape(beacon)
            )
            self.relay.offer(self.ground_id, k, positions, range(self.n), beacon, gone, size, seq=int(beacon.seq))
            self.ground_transmissions += 1
            self.ground_repeated += len(beacon.relayed)
            if beacon.plan and self.station_plan is None:
                self.station_plan = beacon.plan[0]
        delivered = self.relay.collect(k, gone)  # this step's and delayed earlier ones
        stamp = self._stamp(k)
        phase = self.phase_code
        for i in sorted(self.live):  # one delivery per live UAV, even an empty one: it closes the step
            self.radio_in_pubs[i].publish(conv.radio_delivery_to_msg(k, i, delivered.get(i, []), stamp, phase))
        if self.ground_id is not None and not self.ground_lost:
            uplink = [m for m in delivered.get(self.ground_id, []) if not isinstance(m, GroundReport)]
            self.ground_in_pub.publish(conv.radio_delivery_to_msg(k, self.ground_id, uplink, stamp, phase))
        self.answered = set(self.radios)
        self.commands = {}
        self.phase = Phase.COMMAND
        self.deadline = time.monotonic() + self.deadline_s

    def _ground_deadline(self, k: int) -> None:
        """The station's report for ``k`` is due now; it misses ``max_missed`` in a row: lost."""
        if not self._ground_due:
            return
        if k in self.ground_reports:
            self.ground_missed = 0
            return
        self.ground_missed += 1
        if self.ground_missed >= self.max_missed:
            self.get_logger().warning(f"the ground station missed {self.max_missed} deadlines in a row: marked lost")
            self.ground_lost = True

    def _on_command(self, msg: Command) -> None:
        try:
            if self.in_transit:
                step, uav, turn, revision = conv.transit_command_from_msg(msg)
            else:
                step, uav, heading = conv.command_from_msg(msg)
        except ValueError as exc:
            self.get_logger().error(f"ignored a malformed command: {exc}")
            return
        if self.phase is not Phase.COMMAND or msg.phase != self.phase_code or step != self.step or uav not in self.live:
            self.late_commands += 1  # never applied to another step
            return
        if self.in_transit:
            self.commands[uav] = turn
            if revision > 0 and self.adopted[uav] is None:
                self.adopted[uav] = step  # it took the station's plan in this step's radio
        else:
            self.commands[uav] = heading
        if self.live <= set(self.commands):
            self._advance()

    def _advance(self) -> None:
        for i in sorted(self.live):
            if i in self.commands and i in self.answered:
                self.missed_in_a_row[i] = 0
                continue
            self.missed_in_a_row[i] += 1
            if self.missed_in_a_row[i] >= self.max_missed:
                self.get_logger().warning(f"UAV {i} missed {self.max_missed} deadlines in a row: marked lost")
                self._mark_lost(i)
        if self.in_transit and self.transit is not None:
            self.transit.advance({i: float(c) for i, c in self.commands.items()})
        else:
            self.world.advance({i: int(c) for i, c in self.commands.items()})
            record_states(self.world, self.trajectories)
        self.step_seconds.append(time.monotonic() - self.step_started)
        if self.pace_s > 0:  # the timer starts the next step when its time has come
            self.phase = Phase.PACING
            self.deadline = self.step_started + self.pace_s
        else:
            self._begin_step()

    def _publish_stats(self, stamp) -> None:
        for (s, r), counts in sorted(self.relay.counts.items()):
            self.link_pub.publish(conv.link_stats_to_msg(s, r, self.step, counts, stamp))
        if self.in_transit and self.transit is not None:
            self.marker_pub.publish(conv.transit_markers(self.transit, stamp))
        else:
            self.marker_pub.publish(conv.truth_markers(self.search, self.world, stamp))

    def _finish(self) -> None:
        cpu_s = time.process_time() - self.cpu_at_step0  # before the bounds in build_result
        self.phase = Phase.DONE
        stamp = self._stamp(self.world.step)
        self.status_pub.publish(conv.mission_status_to_msg(self.scenario, self.world, True, self.late_commands, stamp))
        self._publish_stats(stamp)
        messages = {
            **relay_summary(self.relay, self.world.step),
            "late_commands": self.late_commands,
            "late_radio": self.late_radio,
            "lost_uavs": sorted(self.world.lost),
        }
        if self.ground_id is not None:
            assert self.scenario.ground is not None
            cell = self.scenario.ground.cell
            messages["ground"] = {
                "id": self.ground_id,
                "cell": [cell[0] + 1, cell[1] + 1],
                "transmissions": self.ground_transmissions,
                "repeated": self.ground_repeated,
                "lost": self.ground_lost,
            }
        result = build_result(self.search, self.algorithm, self.world, self.trajectories, [], True, None, messages)
        result.teammates = self.teammates
        if self.transit_result is not None:
            result.transit = self.transit_result.to_dict()
            search_steps = len(self.step_seconds) - len(self.transit_step_seconds)
            transit_wall = sum(self.transit_step_seconds)
            result.transit["timing"]["steps_per_s"] = (
                round(len(self.transit_step_seconds) / transit_wall, 2) if transit_wall > 0 else 0.0
            )
            self.step_seconds = self.step_seconds[-search_steps:] if search_steps > 0 else []
        wall = sum(self.step_seconds)
        result.timing = {
            "wall_s": round(wall, 3),
            "steps": len(self.step_seconds),
            "steps_per_s": round(len(self.step_seconds) / wall, 2) if wall > 0 else 0.0,
            "world_cpu_ms_per_step": round(1e3 * cpu_s / max(len(self.step_seconds), 1), 3),
        }
        self.result = result
        if self.out_dir is not None:
            result.write(self.out_dir / "results.json")
        self.get_logger().info(
            f"mission over at step {self.world.step}: {len(self.world.found_step)}/{len(self.scenario.truth.targets)}"
            f" targets, credits {self.world.credits}, lost UAVs {sorted(self.world.lost) or 'none'}"
        )
        self.done = not self.stay_up


def main(args: list[str] | None = None) -> int:
    rclpy.init(args=args)
    node = None
    try:
        node = WorldNode()
        # rclpy's EventsExecutor (C++, no wait-set rebuild per callback) doubles the lock-step
        # rate of the Python SingleThreadedExecutor (tests/bench/results/lockstep.md).
        executor = EventsExecutor()
        executor.add_node(node)
        while rclpy.ok() and not node.done:
            executor.spin_once(timeout_sec=0.1)
        return 0
    except ScenarioError as exc:
        print(f"world_sim: {exc}", file=sys.stderr)
        return 2
    except ParameterException as exc:  # a parameter of the wrong type or out of its range
        print(f"world_sim: bad parameter: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
