"""``uavcoop bag``: a mission's recording (a rosbag2 folder, MCAP storage): what it holds,
the mission it recorded, and its replay onto a ROS domain."""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from pathlib import Path

from uav_coop.cli.common import UsageError


def _info(args: argparse.Namespace) -> int:
    from uav_coop.bag.rosbag2 import BagError, read_info

    try:
        info = read_info(args.bag)
    except BagError as exc:
        raise UsageError(str(exc)) from None
    for line in info.lines():
        print(line)
    return 0


def _check_target(args: argparse.Namespace) -> int:
    from uav_coop.bag.rosbag2 import BagError, check_bag_target

    try:
        check_bag_target(args.bag, args.option)
    except BagError as exc:
        raise UsageError(str(exc)) from None
    return 0


def _report(args: argparse.Namespace) -> int:
    from uav_coop.bag.mission import load_result
    from uav_coop.bag.rosbag2 import BagError
    from uav_coop.cli.report import mission_summary_lines

    try:
        result = load_result(args.bag)
    except BagError as exc:
        raise UsageError(str(exc)) from None
    for line in mission_summary_lines(result.to_dict(), source=str(args.bag), targets=True):
        print(line)
    return 0


def _replay(args: argparse.Namespace) -> int:
    from uav_coop.bag.rosbag2 import BagError, read_info

    try:
        read_info(args.bag)  # a bad bag is refused here, before ROS starts
    except BagError as exc:
        raise UsageError(str(exc)) from None
    if not args.rate > 0 or args.rate == float("inf"):
        raise UsageError(f"--rate: must be a positive number, got {args.rate}")
    import importlib.util

    if importlib.util.find_spec("uav_coop_ros") is None:  # found, not imported: the core imports no ROS
        raise UsageError("the replay is a ROS node: run it with ros2_ws/uavcoop.sh, or after `source ros2_ws/env.sh`")
    # The replay is a ROS node (uav_coop_ros.replay); the core never imports rclpy.
    python = shutil.which("python3", path=os.path.dirname(sys.executable)) or sys.executable
    argv = [python, "-m", "uav_coop_ros.replay", str(Path(args.bag).resolve()), "--rate", str(args.rate)]
    if args.team:
        argv += ["--ros-args", "-r", f"__ns:=/{args.team}", "-r", f"/clock:=/{args.team}/clock"]
    try:
        os.execv(argv[0], argv)
    except OSError as exc:
        raise UsageError(f"cannot start the replay node ({exc.strerror}); run it from ros2_ws/env.sh") from None
    return 1  # not reached


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    bag = sub.add_parser(
        "bag",
        help="a recorded mission (rosbag2, MCAP): info, report, replay",
        description="A mission recorded by `run_mission.sh --record BAG` or `uavcoop run --record BAG`: a "
        "rosbag2 folder (MCAP storage and metadata.yaml) that ros2 bag, rosbags and Foxglove read too.",
    )
    verbs = bag.add_subparsers(dest="bag_command", required=True, metavar="VERB")
    info = verbs.add_parser("info", help="topics, types, message counts, duration (as ros2 bag info)")
    info.add_argument("bag", help="the bag folder")
    info.set_defaults(func=_info)
    rep = verbs.add_parser("report", help="the mission the bag recorded, summarised as `uavcoop report` does")
    rep.add_argument("bag", help="the bag folder")
    rep.set_defaults(func=_report)
    play = verbs.add_parser(
        "replay",
        help="publish the bag again on the current ROS domain, in sim time, with /clock",
        description="Publish every recorded message on its topic with its recorded QoS (latched topics stay "
        "latched), paced by the recorded sim time divided by --rate, and /clock with it (unless the bag has "
        "its own). Needs the ROS environment (ros2_ws/env.sh); ROS_DOMAIN_ID and "
        "ROS_AUTOMATIC_DISCOVERY_RANGE apply.",
    )
    play.add_argument("bag", help="the bag folder")
    play.add_argument("--rate", type=float, default=1.0, help="speed factor: 2 plays twice as fast (default: 1)")
    play.add_argument("--team", help="replay into namespace /TEAM (its topics and its /TEAM/clock)")
    play.set_defaults(func=_replay)
    chk = verbs.add_parser("check-target", help="exit 2 naming the problem if BAG cannot be recorded into")
    chk.add_argument("bag", help="the bag folder to be (it must not exist; its parent must be writable)")
    chk.add_argument("--option", default="--record", help=argparse.SUPPRESS)
    chk.set_defaults(func=_check_target)
