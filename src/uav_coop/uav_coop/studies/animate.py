"""A mission as an animation (GIF, or MP4 where ffmpeg is installed), from its
``results.json`` or its bag.

Each frame is one step (every ``every``-th, so that a long mission stays a short file): the
UAVs with their recent track, the targets (red, green once found), the belief map the UAVs
search (the prior; from a bag, the newest map a UAV published), and, from a bag, each
directed radio link of the step: green if the step's delivery to the receiver held the
sender's report, dashed red if it did not (dropped or still delayed). An ingress is
animated too: the transit over its risk map with the hostile areas and the pop-up threat
once it has appeared, then the search. Paper coordinates (1-based cells).
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uav_coop.model import Scenario

__all__ = ["Frame", "MissionFrames", "animate", "frames_from_bag", "frames_from_results", "still"]

TRACK = 12  # steps of track drawn behind each UAV


@dataclass
class Frame:
    phase: str  # "transit" or "search"
    step: int
    #: each UAV's pose: x, y (1-based cells), heading (rad)
    poses: dict[int, tuple[float, float, float]]
    found: frozenset[int] = frozenset()
    #: (sender, receiver, delivered) of the step's radio (a bag only)
    links: tuple[tuple[int, int, bool], ...] = ()
    #: the newest belief map published by then, shape (width, height), 0..100 (a bag only)
    belief: np.ndarray | None = None
    popup_active: bool = False


@dataclass
class MissionFrames:
    name: str
    width: int
    height: int
    frames: list[Frame]
    targets: dict[int, tuple[int, int]]  # id -> cell (1-based)
    prior: np.ndarray | None = None  # (width, height)
    risk: np.ndarray | None = None  # the transit's known hazard, (width, height)
    hostile: list[tuple[float, float, float]] = field(default_factory=list)  # x, y, radius (1-based)
    popup: tuple[float, float, float] | None = None
    station: tuple[int, tuple[float, float]] | None = None  # the ground station's radio id and cell


def _scenario_maps(scenario: Scenario | None) -> dict[str, Any]:
    if scenario is None:
        return {}
    from uav_coop.search.maps import prior_map

    pub = scenario.public
    out: dict[str, Any] = {"prior": prior_map(pub.peaks, pub.width, pub.height)}
    if scenario.ground is not None:
        cell = scenario.ground.cell
        out["station"] = (len(pub.vehicles), (cell[0] + 1.0, cell[1] + 1.0))
    if scenario.transit is not None:
        from uav_coop.sim.transit.planning import known_hazard

        out["risk"] = known_hazard(scenario)
        out["hostile"] = [(c[0] + 1.0, c[1] + 1.0, r) for c, _, r in scenario.transit.hostile]
    return out


def frames_from_results(doc: dict[str, Any], scenario: Scenario | None) -> MissionFrames:
    """Frames from a ``results.json`` document (its scenario, if given, for the maps)."""
    frames: list[Frame] = []
    transit = doc.get("transit")
    popup = None
    if transit:
        p = transit.get("popup") or {}
        appears = p.get("appears_step")
        if p.get("centre") is not None:
            popup = (float(p["centre"][0]), float(p["centre"][1]), float(p.get("radius", 0.0)))
        trajectories = transit.get("trajectories") or []
        for k in range(max((len(t) for t in trajectories), default=0)):
            poses = {
                i: (float(t[k][0]), float(t[k][1]), math.radians(float(t[k][2])))
                for i, t in enumerate(trajectories)
                if k < len(t)
            }
            frames.append(Frame("transit", k, poses, popup_active=appears is not None and k >= appears))
    targets = {int(t["id"]): (int(t["cell"][0]), int(t["cell"][1])) for t in doc.get("targets", [])}
    found_at = {int(t["id"]): t["found_step"] for t in doc.get("targets", []) if t.get("found_step") is not None}
    vehicles = [v["trajectory"] for v in doc.get("vehicles", [])]
    for k in range(max((len(t) for t in vehicles), default=0)):
        poses = {
            i: (float(t[k][0]), float(t[k][1]), math.radians(t[k][2])) for i, t in enumerate(vehicles) if k < len(t)
        }
        found = frozenset(i for i, s in found_at.items() if s <= k)
        frames.append(Frame("search", k, poses, found))
    width = scenario.public.width if scenario else max((c[0] for c in targets.values()), default=1)
    height = scenario.public.height if scenario else max((c[1] for c in targets.values()), default=1)
    maps = _scenario_maps(scenario)
    return MissionFrames(str(doc.get("scenario", "")), width, height, frames, targets, popup=popup, **maps)


def frames_from_bag(path: str | Path, scenario: Scenario | None) -> MissionFrames:
    """Frames from a mission's bag: the observations, deliveries, beliefs and markers."""
    from uav_coop.bag.rosbag2 import read_info, read_messages

    info = read_info(path)
    ns = info.custom_data.get("namespace", "/").rstrip("/") + "/"
    by_step: dict[tuple[int, int], Frame] = {}  # (phase, step)
    radioed: dict[tuple[int, int], set[int]] = {}  # (phase, step) -> senders
    heard: dict[tuple[int, int], dict[int, set[int]]] = {}  # (phase, step) -> receiver -> senders
    found: set[int] = set()
    targets: dict[int, tuple[int, int]] = {}
    hostile: dict[int, tuple[float, float, float]] = {}
    popup = None
    belief = None
    width = height = 0
    for m in read_messages(path):
        name, msg = (m.topic[len(ns) :] if m.topic.startswith(ns) else m.topic), m.message
        if name.endswith("/observation"):
            phase = int(msg.phase)
            key = (phase, int(msg.step))
            frame = by_step.setdefault(key, Frame("transit" if phase else "search", int(msg.step), {}))
            if msg.mission_over and (phase or int(msg.uav_id) in frame.poses):
                continue  # a farewell repeats the last pose (a transit's: where the UAV gave up)
            if phase:
                frame.poses[int(msg.uav_id)] = (float(msg.x), float(msg.y), float(msg.heading_rad))
                frame.popup_active = popup is not None
            else:
                frame.poses[int(msg.uav_id)] = (float(msg.cell_x), float(msg.cell_y), math.radians(msg.heading_deg))
                if msg.found_target >= 0:
                    found.add(int(msg.found_target))
            frame.found = frozenset(found)
            frame.belief = belief
        elif name.endswith(("/radio_out", "/transit_out")):
            phase = 1 if name.endswith("transit_out") else 0
            radioed.setdefault((phase, int(msg.step)), set()).add(int(msg.sender))
        elif name.endswith("/radio_in"):  # a UAV's or the station's
            reports = (*msg.messages, *msg.transit_reports, *msg.ground_reports)
            # the step's own reports (a ground report is for the step it is delivered in)
            senders = {int(r.sender) for r in reports if r.step == msg.step}
            heard.setdefault((int(msg.phase), int(msg.step)), {})[int(msg.receiver)] = senders
        elif name.endswith("/belief") and name.startswith("uav0"):
            width, height = int(msg.info.width), int(msg.info.height)
            belief = np.asarray(msg.data, dtype=float).reshape(height, width).T
        elif name == "world/markers":
            for mk in msg.markers:
                x, y = float(mk.pose.position.x), float(mk.pose.position.y)
                if mk.ns == "targets":
                    targets[int(mk.id)] = (round(x), round(y))
                elif mk.ns == "hostile":
                    hostile[int(mk.id)] = (x, y, float(mk.scale.x) / 2)
                elif mk.ns == "popup":
                    popup = (x, y, float(mk.scale.x) / 2)
    for key, frame in by_step.items():
        for receiver, senders in heard.get(key, {}).items():
            links = [(s, receiver, s in senders) for s in sorted(radioed.get(key, set()) - {receiver})]
            frame.links += tuple(links)
    frames = [by_step[k] for k in sorted(by_step, key=lambda k: (-k[0], k[1]))]  # transit (1) first
    frames = [f for f in frames if f.poses]
    maps = _scenario_maps(scenario)
    if scenario is not None:
        width, height = scenario.public.width, scenario.public.height
    name = scenario.name if scenario else info.custom_data.get("scenario", "")
    known = maps.pop("hostile", [])
    maps["hostile"] = list(hostile.values()) or known  # the markers' (what was flown), else the scenario's
    return MissionFrames(name, width, height, frames, targets, popup=popup, **maps)


class _Painter:
    """Draws frame ``k`` of ``picks`` on ``ax`` (the tracks carried from frame to frame)."""

    def __init__(self, mission: MissionFrames, picks: list[Frame], ax: Any) -> None:
        import matplotlib.pyplot as plt

        self.mission, self.picks, self.ax = mission, picks, ax
        n = max((max(f.poses, default=0) for f in picks), default=0) + 1
        self.colors = [plt.get_cmap("tab10")(i % 10) for i in range(n)]
        self.history: dict[int, list[tuple[float, float]]] = {}

    def __call__(self, k: int) -> None:
        from matplotlib.patches import Circle

        mission, ax, frame = self.mission, self.ax, self.picks[k]
        w, h = max(mission.width, 1), max(mission.height, 1)
        extent = (0.5, w + 0.5, 0.5, h + 0.5)
        ax.clear()
        if frame.phase == "transit":
            if mission.risk is not None:
                ax.imshow(mission.risk.T, origin="lower", extent=extent, cmap="Oranges")
            for x, y, r in mission.hostile:
                ax.add_patch(Circle((x, y), r, fill=False, ec="tab:orange", lw=1))
            if frame.popup_active and mission.popup is not None:
                x, y, r = mission.popup
                ax.add_patch(Circle((x, y), r, color="red", alpha=0.35))
        else:
            grid = frame.belief if frame.belief is not None else mission.prior
            if grid is not None:
                ax.imshow(grid.T, origin="lower", extent=extent, cmap="Greens")
            for ident, (x, y) in mission.targets.items():
                found = ident in frame.found
                ax.plot(x, y, "*" if found else "X", ms=14, color="limegreen" if found else "red", mec="k")
        where = {uav: (x, y) for uav, (x, y, _) in frame.poses.items()}
        if mission.station is not None:
            ident, (x, y) = mission.station
            where[ident] = (x, y)
            ax.plot(x, y, "s", ms=10, color="tab:purple", mec="k")
        for s, r, ok in frame.links:
            if s in where and r in where:
                (x0, y0), (x1, y1) = where[s], where[r]
                style, color = ("-", "tab:green") if ok else ("--", "tab:red")
                ax.plot([x0, x1], [y0, y1], style, color=color, lw=0.8, alpha=0.7)
        for uav, (x, y, theta) in frame.poses.items():
            track = self.history.setdefault(uav, [])
            if k == 0 or frame.phase != self.picks[k - 1].phase:
                track.clear()
            track.append((x, y))
            del track[:-TRACK]
            ax.plot([p[0] for p in track], [p[1] for p in track], "-", color=self.colors[uav], lw=1.5)
            ax.plot(x, y, marker=(3, 0, math.degrees(theta) - 90), ms=11, color=self.colors[uav], mec="k")
        ax.set_xlim(0.5, w + 0.5)
        ax.set_ylim(0.5, h + 0.5)
        ax.set_aspect("equal")
        delivered = sum(ok for *_, ok in frame.links)
        radio = f", links {delivered}/{len(frame.links)} delivered" if frame.links else ""
        ax.set_title(f"{mission.name}: {frame.phase} step {frame.step}{radio}")


def _pick(mission: MissionFrames, every: int) -> list[Frame]:
    picks = mission.frames[::every]
    if mission.frames and picks[-1] is not mission.frames[-1]:
        picks.append(mission.frames[-1])
    if not picks:
        raise ValueError("nothing to animate: the mission has no steps")
    return picks


def animate(mission: MissionFrames, out: Path, every: int = 1, fps: int = 10, dpi: int = 80) -> Path:
    """Render the frames (every ``every``-th, and the last) to ``out`` (.gif, or .mp4 with
    ffmpeg), written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter

    from uav_coop.outputs import OutputError, write_bytes

    picks = _pick(mission, every)
    if out.suffix.lower() == ".mp4" and not FFMpegWriter.isAvailable():
        raise OutputError(f"{out}: an MP4 needs ffmpeg, which is not installed here; write a .gif")
    fig, ax = plt.subplots(figsize=(6.0, 6.0))
    anim = FuncAnimation(fig, _Painter(mission, picks, ax), frames=len(picks))
    try:
        # The writers open a file by name: in a private folder of its own (mode 700), never
        # next to ``out``, where a planted link would be written through.
        with tempfile.TemporaryDirectory(prefix="uavcoop-animate-") as private:
            tmp = Path(private) / f"animation{out.suffix}"
            writer = FFMpegWriter(fps=fps) if out.suffix.lower() == ".mp4" else PillowWriter(fps=fps)
            anim.save(str(tmp), writer=writer, dpi=dpi)
            data = tmp.read_bytes()
    except OSError as exc:
        raise OutputError(f"{out}: cannot write it ({exc.strerror or exc})") from None
    finally:
        plt.close(fig)
    return write_bytes(out, data)


def still(mission: MissionFrames, out: Path, step: int | None = None, dpi: int = 80) -> Path:
    """One frame as a PNG: the search's step ``step`` (its last if ``None``), tracks included."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from uav_coop.outputs import save_figure

    frames = mission.frames
    search = [k for k, f in enumerate(frames) if f.phase == "search"] or list(range(len(frames)))
    if not search:
        raise ValueError("nothing to draw: the mission has no steps")
    at = search[-1] if step is None else next((k for k in search if frames[k].step == step), None)
    if at is None:
        raise ValueError(f"--step {step}: the search has steps 0..{frames[search[-1]].step}")
    picks = frames[max(0, at - TRACK) : at + 1]
    fig, ax = plt.subplots(figsize=(6.0, 6.0))
    paint = _Painter(mission, picks, ax)
    for k in range(len(picks)):
        paint(k)
    try:
        return save_figure(fig, out, dpi=dpi)
    finally:
        plt.close(fig)
