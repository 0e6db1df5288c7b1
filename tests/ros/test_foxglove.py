"""The live view (run_mission.sh --foxglove PORT): a WebSocket client of the Foxglove
protocol sees the mission's channels advertised with their ROS 2 schemas, subscribes, and
decodes what it gets."""

from __future__ import annotations

import asyncio
import json
import socket
import struct
import subprocess
import time
from pathlib import Path

import pytest
import websockets
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from uav_coop import protocol

pytestmark = pytest.mark.processes  # every test here starts processes (tests/conftest.py: tiers)

WS = Path(__file__).resolve().parents[2] / "ros2_ws"
SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA, TIME = 0x01, 0x02  # binary opcodes of the server


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def watch(port: int, wanted: set[str], deadline_s: float) -> dict:
    """Connect (retrying while the server starts), collect the advertised channels until
    ``wanted`` are all there, subscribe to them, and gather a message of each and the time."""
    end = time.monotonic() + deadline_s
    while True:
        try:
            ws = await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], open_timeout=2)
            break
        except OSError:
            if time.monotonic() > end:
                raise
            await asyncio.sleep(0.2)
    channels: dict[int, dict] = {}
    server_info = None
    got: dict[str, tuple[int, bytes]] = {}
    times: list[int] = []
    subscribed: dict[int, str] = {}
    async with ws:
        while time.monotonic() < end and (set(got) < wanted or not times):
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=max(0.1, end - time.monotonic()))
            except TimeoutError:
                break
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg["op"] == "serverInfo":
                    server_info = msg
                elif msg["op"] == "advertise":
                    for ch in msg["channels"]:
                        channels[ch["id"]] = ch
                    new = [c for c in channels.values() if c["topic"] in wanted and c["id"] not in subscribed.values()]
                    subs = []
                    for ch in new:
                        sub_id = len(subscribed) + 1
                        subscribed[sub_id] = ch["topic"]
                        subs.append({"id": sub_id, "channelId": ch["id"]})
                    if subs:
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                continue
            if frame[0] == MESSAGE_DATA:
                sub_id, log_time = struct.unpack_from("<IQ", frame, 1)
                topic, data = subscribed[sub_id], bytes(frame[13:])
                channel = next(c for c in channels.values() if c["topic"] == topic)
                if topic.endswith("/observation") and decode(channel, data).phase == protocol.PHASE_JOIN:
                    continue  # the world's start-up probe: no step of the mission yet
                got.setdefault(topic, (log_time, data))
            elif frame[0] == TIME:
                times.append(struct.unpack_from("<Q", frame, 1)[0])
    return {"server_info": server_info, "channels": channels, "got": got, "times": times}


def decode(channel: dict, data: bytes):
    text = channel["schema"].encode()
    schema = Schema(id=1, name=channel["schemaName"], encoding=channel["schemaEncoding"], data=text)
    decoder = DecoderFactory().decoder_for(channel["encoding"], schema)
    assert decoder is not None
    return decoder(data)


def test_a_websocket_client_sees_the_mission_live(tmp_path):
    port = free_port()
    mission = subprocess.Popen(
        [
            str(WS / "run_mission.sh"),
            "--scenario",
            "default",
            "--pace",
            "0.1",
            "--foxglove",
            str(port),
            "--out",
            str(tmp_path / "out"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wanted = {"/mission_status", "/uav0/observation", "/uav1/pose", "/world/markers", "/uav0/belief"}
        seen = asyncio.run(watch(port, wanted, deadline_s=90))
    finally:
        _, err = mission.communicate(timeout=300)
    assert mission.returncode == 0, err[-3000:]
    assert f"ws://localhost:{port}" in err
    assert seen["server_info"] is not None and "time" in seen["server_info"]["capabilities"]
    by_topic = {c["topic"]: c for c in seen["channels"].values()}
    for topic, type_name in [
        ("/mission_status", "uav_coop_msgs/msg/MissionStatus"),
        ("/uav0/observation", "uav_coop_msgs/msg/Observation"),
        ("/uav1/pose", "geometry_msgs/msg/PoseStamped"),
        ("/world/markers", "visualization_msgs/msg/MarkerArray"),
        ("/uav0/belief", "nav_msgs/msg/OccupancyGrid"),
    ]:
        assert by_topic[topic]["schemaName"] == type_name
        assert by_topic[topic]["encoding"] == "cdr" and by_topic[topic]["schemaEncoding"] == "ros2msg"
    assert not any(t.endswith(("/rosout", "/parameter_events")) for t in by_topic)
    assert set(seen["got"]) == wanted
    log_time, data = seen["got"]["/mission_status"]
    status = decode(by_topic["/mission_status"], data)
    assert status.scenario == "default"
    assert log_time == status.header.stamp.sec * 10**9 + status.header.stamp.nanosec  # sim time
    obs = decode(by_topic["/uav0/observation"], seen["got"]["/uav0/observation"][1])
    assert obs.uav_id == 0 and 1 <= obs.cell_x <= 50
    pose = decode(by_topic["/uav1/pose"], seen["got"]["/uav1/pose"][1])
    assert pose.header.frame_id == "map"
    grid = decode(by_topic["/uav0/belief"], seen["got"]["/uav0/belief"][1])  # latched: given on subscribing
    assert (grid.info.width, grid.info.height, len(grid.data)) == (50, 50, 2500)
    assert seen["times"] and seen["times"] == sorted(seen["times"])  # the mission's sim time, broadcast


def test_a_bad_port_exits_2_before_any_node_starts(tmp_path):
    proc = subprocess.run(
        [str(WS / "run_mission.sh"), "--foxglove", "70000", "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "--foxglove must be a TCP port" in proc.stderr and "world +" not in proc.stderr
