"""What a ROS user follows a mission by: each UAV's pose every step (geometry_msgs/PoseStamped
in frame map, REP 103) and the mission's health on /diagnostics."""

from __future__ import annotations

import math

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from test_nodes_inprocess import fly, ros_context  # noqa: F401 (the fixture)
from waiting import spin_until

from uav_coop import protocol
from uav_coop_ros.node_tools import qos_profile


def viewer(ctx):
    node = rclpy.create_node("viewer", context=ctx)
    poses: dict[int, list[PoseStamped]] = {i: [] for i in range(4)}
    diagnostics: list[DiagnosticArray] = []
    for i in range(4):
        node.create_subscription(PoseStamped, protocol.pose_topic(i), poses[i].append, qos_profile(protocol.NEWEST))
    node.create_subscription(DiagnosticArray, protocol.DIAGNOSTICS_TOPIC, diagnostics.append, 10)
    return node, poses, diagnostics


def done(array: DiagnosticArray) -> bool:
    return any(s.name == "world_sim: mission" and "(done)" in s.message for s in array.status)


def take_the_rest(ctx, node, diagnostics) -> None:
    """The world's last diagnostics go out as it finishes: take what reached the viewer."""
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    try:
        spin_until(executor, lambda: diagnostics and done(diagnostics[-1]), 10.0, "the world's final diagnostics")
    finally:
        executor.remove_node(node)


def test_each_uav_s_pose_is_its_trajectory_in_frame_map(ros_context):  # noqa: F811
    node, poses, diagnostics = viewer(ros_context)
    try:
        result, _ = fly(ros_context, "default", 4, extra_nodes=[node])
        take_the_rest(ros_context, node, diagnostics)
        check_poses_and_diagnostics(result, poses, diagnostics)
    finally:
        node.destroy_node()


def check_poses_and_diagnostics(result, poses, diagnostics) -> None:
    for uav, trajectory in enumerate(result.trajectories):
        got = poses[uav]
        assert len(got) >= 0.8 * len(trajectory), f"UAV {uav}: {len(got)} poses for {len(trajectory)} steps"
        for pose in got:
            step = pose.header.stamp.sec  # step_period_s 1: the stamp is the step
            x, y, heading_deg = trajectory[step]
            assert pose.header.frame_id == "map"
            assert (pose.pose.position.x, pose.pose.position.y) == (float(x), float(y))
            yaw = 2 * math.atan2(pose.pose.orientation.z, pose.pose.orientation.w)
            assert math.isclose(math.remainder(yaw - math.radians(heading_deg), 2 * math.pi), 0.0, abs_tol=1e-9)
    final = diagnostics[-1]
    by_name = {s.name: s for s in final.status}
    assert "(done)" in by_name["world_sim: mission"].message
    assert all(by_name[f"world_sim: uav{i}"].level == DiagnosticStatus.OK for i in range(4))
    links = [s for s in final.status if s.name.startswith("world_sim: link ")]
    assert links and all(dict((kv.key, kv.value) for kv in s.values)["delivery_ratio"] == "1.0" for s in links)


def test_a_lost_uav_is_an_error_on_diagnostics(ros_context):  # noqa: F811
    node, _, diagnostics = viewer(ros_context)
    try:
        # UAV 3 never starts: lost once the start-up wait is over.
        fly(ros_context, "default", 3, world_params=[Parameter("startup_timeout_s", value=2.0)], extra_nodes=[node])
        take_the_rest(ros_context, node, diagnostics)
        by_name = {s.name: s for s in diagnostics[-1].status}
        uav3 = by_name["world_sim: uav3"]
        assert uav3.level == DiagnosticStatus.ERROR and uav3.message == "lost: did not connect within 2 s"
        assert by_name["world_sim: mission"].level == DiagnosticStatus.WARN
        assert all(by_name[f"world_sim: uav{i}"].level == DiagnosticStatus.OK for i in range(3))
    finally:
        node.destroy_node()
