"""A protocol-only UAV for the lock-step floor measurement (bench_lockstep.py): it answers
the world's messages exactly as a uav_agent does (same topics, types, QoS, executor) but
without a belief or a planner. ``python null_uav.py ID``; runs until killed."""

import sys

import rclpy
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor

from uav_coop import protocol
from uav_coop_msgs.msg import Command, Observation, RadioDelivery, TeamMessage
from uav_coop_ros.node_tools import JoinWhenHeard, qos_profile

PLAN_CELLS = 20  # a typical announced plan: the radio message has its usual size

QUIET_PUB = PublisherEventCallbacks(use_default_callbacks=False)
QUIET_SUB = SubscriptionEventCallbacks(use_default_callbacks=False)


def main() -> None:
    uav = int(sys.argv[1])
    rclpy.init()
    node = rclpy.create_node(f"null_uav{uav}")
    qos = qos_profile(protocol.LOCKSTEP)
    radio_pub = node.create_publisher(TeamMessage, protocol.radio_out_topic(uav), qos, event_callbacks=QUIET_PUB)
    command_pub = node.create_publisher(Command, protocol.command_topic(uav), qos, event_callbacks=QUIET_PUB)
    seq = iter(range(1 << 31))

    def on_observation(obs: Observation) -> None:
        radio = TeamMessage(sender=uav, seq=next(seq), step=obs.step, cell_x=obs.cell_x, cell_y=obs.cell_y)
        radio.header.stamp = obs.header.stamp
        radio.sensed_x, radio.sensed_y, radio.sensed_target = [obs.cell_x], [obs.cell_y], [obs.found_target]
        radio.plan_x = list(range(1, PLAN_CELLS + 1))
        radio.plan_y = list(range(1, PLAN_CELLS + 1))
        radio_pub.publish(radio)

    def on_delivery(delivery: RadioDelivery) -> None:
        command = Command(step=delivery.step, uav_id=uav, wanted_heading_deg=0)
        command.header.stamp = delivery.header.stamp
        command_pub.publish(command)

    def subscribe() -> None:  # as a uav_agent does: once its writers are heard (VOLATILE topics)
        node.create_subscription(
            Observation, protocol.observation_topic(uav), on_observation, qos, event_callbacks=QUIET_SUB
        )
        node.create_subscription(
            RadioDelivery, protocol.radio_in_topic(uav), on_delivery, qos, event_callbacks=QUIET_SUB
        )

    join = JoinWhenHeard(node, [radio_pub, command_pub], subscribe)  # noqa: F841 (its timer must live)
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():  # spin_once, not spin(): the EventsExecutor's spin() ignores SIGTERM
            executor.spin_once(timeout_sec=0.5)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
