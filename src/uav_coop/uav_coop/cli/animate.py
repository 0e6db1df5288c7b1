"""``uavcoop animate``: a mission (its results.json or its bag) as an animated GIF or MP4,
or one frame of it as a PNG."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from uav_coop.cli.common import UsageError

#: Frames of an animation when --every is not given: a long mission stays a short file.
MAX_FRAMES = 150


def _scenario(name: str | None, source_name: str) -> Any:
    from uav_coop.scenario import ScenarioError, load_scenario

    if name:
        return load_scenario(name)  # the user's: a bad one is their mistake, named
    try:
        return load_scenario(source_name) if source_name else None
    except (ScenarioError, OSError):
        return None  # a file scenario of another machine: no background maps


def command(args: argparse.Namespace) -> int:
    from uav_coop.studies import animate

    source = Path(args.source)
    out = Path(args.out)
    if out.suffix.lower() not in (".gif", ".mp4", ".png"):
        raise UsageError(f"--out {out}: name a .gif, .mp4 (an animation) or .png (one frame) file")
    if args.every is not None and args.every < 1:
        raise UsageError(f"--every: must be at least 1, got {args.every}")
    if source.is_dir():
        from uav_coop.bag.rosbag2 import BagError, read_info

        try:
            name = read_info(source).custom_data.get("scenario", "")
            mission = animate.frames_from_bag(source, _scenario(args.scenario, name))
        except BagError as exc:
            raise UsageError(str(exc)) from None
    else:
        try:
            doc = json.loads(source.read_text())
        except OSError as exc:
            raise UsageError(f"{source}: cannot read it ({exc.strerror or exc})") from None
        except ValueError as exc:
            raise UsageError(f"{source}: not a results.json (not JSON: {exc})") from None
        if not isinstance(doc, dict) or "vehicles" not in doc:
            raise UsageError(f"{source}: not a results.json (no vehicles)")
        mission = animate.frames_from_results(doc, _scenario(args.scenario, str(doc.get("scenario", ""))))
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        if out.suffix.lower() == ".png":
            written = animate.still(mission, out, args.step)
        else:
            every = args.every or max(1, -(-len(mission.frames) // MAX_FRAMES))
            written = animate.animate(mission, out, every=every, fps=args.fps)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    print(f"  wrote {written} ({len(mission.frames)} steps)")
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    an = sub.add_parser(
        "animate",
        help="a mission as an animated GIF/MP4 (or one frame as a PNG)",
        description="Animate a mission from its results.json or its bag (run_mission.sh --record, uavcoop run "
        "--record): the UAVs and their tracks, the targets, the belief map; from a bag also each step's radio "
        "links (green: delivered, dashed red: not); an ingress's transit over its risk map with the pop-up threat.",
    )
    an.add_argument("source", help="a results.json file or a bag folder")
    an.add_argument("--out", required=True, help="FILE.gif or FILE.mp4 (needs ffmpeg), or FILE.png for one frame")
    an.add_argument("--scenario", help="the mission's scenario (file or name) for the maps, if not a built-in one")
    an.add_argument(
        "--every", type=int, help=f"animate every N-th step (default: enough for at most {MAX_FRAMES} frames)"
    )
    an.add_argument("--fps", type=int, default=10, help="frames per second (default: %(default)s)")
    an.add_argument("--step", type=int, help="with a .png: the search step to draw (default: the last)")
    an.set_defaults(func=command)
