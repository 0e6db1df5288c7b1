"""The real nodes as separate processes, started by the project's own shell scripts."""

import json
import os
import re
import signal
import subprocess
import sys
import threading
from dataclasses import dataclass, replace
from pathlib import Path

import processes
import pytest
import yaml
from shared_runs import load_completed, once, save_completed
from status_watch import StatusWatch
from waiting import wait_for

from uav_coop.cli import main as cli_main
from uav_coop.comms.channels import CommsSpec, DelaySpec, GilbertElliottSpec
from uav_coop.scenario import load_scenario, scenario_to_dict
from uav_coop.sim.results import comparable
from uav_coop.sim.runner import run_mission
from uav_coop_msgs.msg import MissionStatus
from uav_coop_ros.domains import claim_domain

pytestmark = pytest.mark.processes  # every test here starts processes (tests/conftest.py: tiers)

WS = Path(__file__).resolve().parents[2] / "ros2_ws"


def run_mission_sh(*args, timeout=300):
    return processes.run([WS / "run_mission.sh", *args], timeout=timeout)


def write(tmp_path, scenario, name="scenario.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(scenario_to_dict(scenario)))
    return str(path)


def in_process(tmp_path, *args):
    """The same mission as ``uavcoop run`` writes it (in process, no ROS): its results.json."""
    out = tmp_path / "in_process"
    assert cli_main(["run", *args, "--out", str(out), "--no-plot"]) == 0
    return json.loads((out / "results.json").read_text())


def assert_same_mission(ros_doc, core_doc):
    """The whole results.json, but for the documented timing keys (uav_coop.sim.results)."""
    ros, core = comparable(ros_doc), comparable(core_doc)
    for key in sorted(set(ros) | set(core)):
        assert ros.get(key) == core.get(key), f"results.json differs at {key!r}"
    assert ros == core


@dataclass(frozen=True)
class Flight:
    """One run_mission.sh of a parity case: its scenario, options and UAV layout."""

    scenario: str
    args: tuple[str, ...] = ()
    per_process: str = "auto"  # --uavs-per-process
    team: str | None = None
    sim_time: bool = False
    #: Options of the ROS run alone (--pace, --chaos): when things happen, never what.
    timing: tuple[str, ...] = ()

    def command(self, out: Path, domain: int | None) -> list[str]:
        cmd = ["--scenario", self.scenario, *self.args, *self.timing, "--uavs-per-process", self.per_process]
        cmd += ["--out", str(out)]
        if self.team is not None:
            cmd += ["--team", self.team]
        if domain is not None:
            cmd += ["--domain", str(domain)]
        return cmd + (["--sim-time"] if self.sim_time else [])


#: The parity cases, each flown once (shared_runs.once) and asserted on by several tests
#: below. Between them they cover every scenario with a ground station or without, both new
#: and seed planners, every UAV layout (auto, a process per UAV, 2, 3 + 1, all in one), two
#: teams sharing a domain and sim time: each mission must equal `uavcoop run` whatever the
#: layout, namespace or clock, so one mission can stand for several of those settings.
CASES: dict[str, tuple[Flight, ...]] = {
    "ingress": (Flight("ingress"),),  # the main job as the README runs it
    # Paced (a step at least 0.05 s) and under callback chaos: the same mission.
    "ingress-horizon": (Flight("ingress", ("--planner", "horizon"), "2", timing=("--pace", "0.05", "--chaos", "10")),),
    # All four UAVs in one process, the horizon planner (its own view, OLFO teammates), chaos.
    "lossy-all-in-one": (
        Flight("lossy", ("--planner", "horizon"), per_process="4", timing=("--chaos", "20", "--chaos-seed", "3")),
    ),
    "transit": (Flight("transit", timing=("--chaos", "20")),),
    # Two missions forced onto one domain (--domain), each in its team's namespace (--team):
    # each equals its own in-process run, so neither team heard the other (and each ran under
    # its own mission key).
    "two-teams": (
        Flight("default", per_process="3", team="red", timing=("--pace", "1.0")),  # a step a second
        Flight("relay", ("--planner", "ppp"), per_process="1", team="blue", sim_time=True),
    ),
}


@dataclass
class Flown:
    flight: Flight
    proc: subprocess.CompletedProcess[str]
    out: Path
    doc: dict
    core: dict  # `uavcoop run`'s results.json of the same mission


@pytest.fixture(scope="module")
def flown(request, tmp_path_factory):
    """The case's missions (the test's parameter names the case), each as the ROS system
    (run_mission.sh) and in process."""
    flights = CASES[request.param]

    def fly(folder: Path) -> None:
        claim = claim_domain() if len(flights) > 1 else None  # the teams share one domain
        try:
            procs: dict[int, subprocess.CompletedProcess[str]] = {}

            def go(i: int) -> None:
                domain = None if claim is None else claim[0]
                procs[i] = run_mission_sh(*flights[i].command(folder / f"ros{i}", domain), timeout=500)

            threads = [threading.Thread(target=go, args=(i,)) for i in range(len(flights))]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
        finally:
            if claim is not None:
                claim[1].close()
        for i, flight in enumerate(flights):
            save_completed(folder, f"ros{i}", procs[i])
            assert procs[i].returncode == 0, procs[i].stderr[-3000:]
            in_process(folder / f"core{i}", flight.scenario, *flight.args)

    folder = once(tmp_path_factory, f"parity-{request.param}", fly)
    return [
        Flown(
            flight,
            load_completed(folder, f"ros{i}"),
            folder / f"ros{i}",
            json.loads((folder / f"ros{i}" / "results.json").read_text()),
            json.loads((folder / f"core{i}" / "in_process" / "results.json").read_text()),
        )
        for i, flight in enumerate(flights)
    ]


def cases(*names: str):
    """Parametrise a test over the named parity cases (each flown once, shared). Every test of
    one case runs on the worker that flies it (tests/conftest.py: SharedRunScheduling), so
    no other worker sits waiting for that flight."""
    return pytest.mark.parametrize("flown", names or sorted(CASES), indirect=True)


@cases()
def test_the_ros_system_writes_the_in_process_results_json_whole(flown):
    """One mission, two transports: run_mission.sh (world, the UAV processes, the ground
    node where the scenario needs one) and `uavcoop run` write the same results.json,
    compared whole but for TIMING_KEYS."""
    for run in flown:
        assert_same_mission(run.doc, run.core)


@cases()
def test_each_uav_layout_starts_the_processes_it_names(flown):
    """--uavs-per-process K: K UAV nodes to a process on one executor (start_uavs.sh), the
    last process taking what is left; auto spreads them over as many processes as cores."""
    for run in flown:
        n = len(run.doc["vehicles"])
        per = run.flight.per_process
        k = int(per) if per != "auto" else -(-n // min(n, len(os.sched_getaffinity(0))))  # as nproc counts
        expected = [f"uav{i}-{min(i + k, n) - 1}.log" if k > 1 and i + 1 < n else f"uav{i}.log" for i in range(0, n, k)]
        assert sorted(p.name for p in (run.out / "logs").glob("uav*.log")) == sorted(expected)
        assert f"world + {n} UAVs in {len(expected)} process" in run.proc.stderr


@cases("two-teams")
def test_two_teams_on_one_domain_each_in_its_namespace(flown):
    teams = [run for run in flown if run.flight.team is not None]
    assert len(teams) == 2
    domains = {re.search(r"run_mission.sh: domain (\d+),", run.proc.stderr).group(1) for run in teams}
    assert len(domains) == 1  # both on the one domain
    for run in teams:
        assert f"team /{run.flight.team}" in run.proc.stderr


@cases("two-teams")
def test_the_station_relays_and_logs_the_mission_end(flown):
    relays = [run for run in flown if run.flight.scenario == "relay"]
    assert relays
    for run in relays:
        assert run.doc["messages"]["ground"]["repeated"] > 0 and not run.doc["messages"]["ground"]["lost"]
        assert "mission over" in (run.out / "logs" / "ground.log").read_text()


@cases("ingress", "ingress-horizon", "transit")
def test_a_transit_arrives_avoids_the_popup_and_finds_every_target(flown):
    """`transit` has no ground station: its pop-up news is the engine's broadcast replan, in
    both transports; `ingress` has one, which hears of the threat and replans."""
    for run in flown:
        doc = run.doc
        transit = doc["transit"]
        assert all(transit["arrived"]) and transit["turn_violations"] == 0 and transit["popup"]["avoided"]
        assert doc["all_found"] and doc["credits"] == doc["max_credits"]
        assert (run.out / "transit.png").exists() and "avoided: yes" in run.proc.stdout
        if run.flight.scenario == "ingress":
            assert "pop-up threat reported" in (run.out / "logs" / "ground.log").read_text()
            # the search's station count starts afresh after the transit (once 240 against 122)
            assert doc["messages"]["ground"]["transmissions"] == doc["steps"] - 1
        else:
            assert "+ ground node" in run.proc.stderr  # it plans the reference paths; no station to wait for
            assert "and the ground station" not in (run.out / "logs" / "world.log").read_text()
            assert transit["popup"]["replanned_step"] == transit["popup"]["detected_step"]


def test_a_ground_link_that_drops_the_first_replan_message(tmp_path):
    """Seed 2 of the ingress: the station's first packet with the replan (one step after it
    replanned: the links have no delay) is lost on its way to UAVs 0 and 1. The next packets
    carry the same plan; every UAV flies it, the pop-up is avoided, as in the core."""
    proc = run_mission_sh("--seed", "2", "--out", str(tmp_path / "ros"))
    assert proc.returncode == 0, proc.stderr[-3000:]
    doc = json.loads((tmp_path / "ros" / "results.json").read_text())
    popup = doc["transit"]["popup"]
    first_packet = popup["replanned_step"] + 1
    assert popup["adopted_step"][0] > first_packet and popup["adopted_step"][1] > first_packet  # lost
    assert all(step is not None for step in popup["adopted_step"]) and popup["avoided"]
    assert_same_mission(doc, in_process(tmp_path, "ingress", "--seed", "2"))
    log = next((tmp_path / "ros" / "logs").glob("uav0*.log")).read_text()  # uav0.log, or uav0-1.log packed
    assert f"step {popup['adopted_step'][0]}: took the station's plan revision 1" in log


def test_range_limited_links_match_the_core_and_two_missions_run_apart(tmp_path):
    """Two missions at once (each run_mission.sh takes its own domain): each equals its own
    in-process run, so neither heard the other; with a 12-cell disk no message crossed a
    longer link (the core run checks every delivery's distance)."""
    limited = replace(load_scenario("default"), comms=CommsSpec(range=12.0))
    bursty = GilbertElliottSpec(p_good_to_bad=0.1, p_bad_to_good=0.3, loss_good=0.0, loss_bad=0.9)
    lossy = replace(
        load_scenario("default"), comms=CommsSpec(range=25.0, gilbert_elliott=bursty, delay=DelaySpec(0, 2)), seed=9
    )
    runs = {}

    def go(name, scenario):
        out = tmp_path / name
        runs[name] = (run_mission_sh("--scenario", write(tmp_path, scenario, f"{name}.yaml"), "--out", str(out)), out)

    threads = [threading.Thread(target=go, args=a) for a in (("limited", limited), ("lossy", lossy))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for name, scenario in (("limited", limited), ("lossy", lossy)):
        proc, out = runs[name]
        assert proc.returncode == 0, proc.stderr[-3000:]
        doc = json.loads((out / "results.json").read_text())
        assert_same_mission(doc, run_mission(scenario).to_dict())
    limited_doc = json.loads((tmp_path / "limited" / "results.json").read_text())
    assert limited_doc["messages"]["totals"]["dropped_range"] > 0
    lossy_totals = json.loads((tmp_path / "lossy" / "results.json").read_text())["messages"]["totals"]
    assert lossy_totals["dropped_loss"] > 0 and lossy_totals["dropped_range"] > 0


def test_topic_echo_shows_link_truth_and_predictor_state_during_a_lossy_mission(tmp_path):
    """What the issue's reviewer does: a paced lossy mission with a ground station, watched
    with topic.sh on the domain run_mission.sh prints."""
    mission = subprocess.Popen(
        [
            str(WS / "run_mission.sh"),
            "--scenario",
            "relay",
            "--planner",
            "ppp",
            "--pace",
            "0.1",
            "--out",
            str(tmp_path),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        domain = None
        for line in mission.stderr:
            if line.startswith("run_mission.sh: domain "):
                domain = line.split()[2].rstrip(",")
                break
        assert domain is not None, "run_mission.sh did not say its domain"
        env = {**os.environ, "ROS_DOMAIN_ID": domain, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
        topics = ("/link_stats", "/uav0/teammates", "/ground/radio_out")
        echoes = [
            subprocess.Popen(
                [str(WS / "topic.sh"), "echo", name, "--once"],
                env=env,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            )
            for name in topics
        ]
        out = {name: e.communicate(timeout=120) for name, e in zip(topics, echoes, strict=True)}
        assert mission.wait(timeout=300) == 0
    finally:
        processes.stop_session(mission)  # SIGTERM first: run_mission.sh stops its nodes
    for name, expected in (
        ("/link_stats", ("sender:", "receiver:", "delivered:", "dropped_range:", "dropped_loss:")),
        ("/uav0/teammates", ("observer: 0", "predicted_interval:", "markov_order:", "state_probabilities:")),
        ("/ground/radio_out", ("sender: 4", "relayed:")),
    ):
        stdout, stderr = out[name]
        for field in expected:
            assert field in stdout, f"{name}: {field!r} not in\n{stdout}\n{stderr}"


def test_the_ground_process_publishes_the_transit_plan_for_late_joiners(domain):
    """start_ground.sh on the transit scenario, then topic.sh as a late joiner: the latched
    plan, a UAV's reference path and the Pareto set arrive."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    ground = subprocess.Popen(
        [str(WS / "start_ground.sh"), "--scenario", "transit"],
        env=env,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )

    def echo_once(topic):
        return subprocess.run(
            [str(WS / "topic.sh"), "echo", topic, "--once"], env=env, capture_output=True, text=True, timeout=120
        )

    try:
        plan = echo_once("/ground/reference_plan")
        path = echo_once("/uav3/reference_path")
        front = echo_once("/ground/pareto_front")
    finally:
        os.killpg(ground.pid, signal.SIGTERM)
        ground.wait(timeout=30)
    assert plan.returncode == 0, plan.stderr
    for field in ("revision: 0", "lambdas:", "objectives:", "survival:", "potential:", "paths:"):
        assert field in plan.stdout, plan.stdout[:2000]
    assert path.returncode == 0 and "poses:" in path.stdout, path.stderr
    assert front.returncode == 0 and "sweep_size: 8" in front.stdout and "solutions:" in front.stdout, front.stderr


def test_a_killed_uav_is_marked_lost_and_the_mission_still_ends(tmp_path, domain):
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    doc = scenario_to_dict(load_scenario("default"))
    doc["k_max"] = 200
    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump(doc))
    out = tmp_path / "out"

    def start(*cmd):
        return subprocess.Popen(
            [str(c) for c in cmd], env=env, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )

    # Paced (>= 0.05 s per step) so that the kill lands mid-mission however fast the nodes are.
    world = start(
        WS / "start_world.sh",
        "--scenario",
        scenario,
        "--out",
        out,
        "--deadline",
        "0.3",
        "--max-missed",
        "2",
        "--pace",
        "0.05",
    )
    uavs = [start(WS / "start_uav.sh", i, "--scenario", scenario) for i in range(4)]
    try:
        with StatusWatch(domain) as watch:
            status = watch.wait_for_step(10, timeout=60)
        assert status.state == MissionStatus.STATE_RUNNING, "the mission ended before the kill"
        os.killpg(uavs[2].pid, signal.SIGKILL)
        assert world.wait(timeout=120) == 0
    finally:
        for p in (world, *uavs):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
    result = json.loads((out / "results.json").read_text())
    assert result["messages"]["lost_uavs"] == [2]
    trajectory = result["vehicles"][2]["trajectory"]
    assert trajectory[-1] == trajectory[-2]  # frozen once lost
    assert result["steps"] <= 200


def test_bad_scenario_exits_2_and_starts_no_node(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "grid: {width: 50, height: 50}\nvehicles: [{start: [51, 3]}]\n"
        "prior: {peaks: [{centre: [6, 46], height: 3}]}\ntargets: [{cell: [7, 46]}]\n"
    )
    proc = run_mission_sh("--scenario", str(bad), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert "vehicles[0].start: (51, 3) is outside the 50x50 grid" in proc.stderr
    assert not (tmp_path / "out").exists()
    assert run_mission_sh("--scenario", str(tmp_path / "missing.yaml")).returncode == 2
    assert run_mission_sh("--planner", "nope", "--out", str(tmp_path / "o2")).returncode == 2
    # a ground node for a scenario without a station: named, exit 2
    ground = subprocess.run(
        [str(WS / "start_ground.sh"), "--scenario", "default"], capture_output=True, text=True, timeout=120
    )
    assert ground.returncode == 2
    assert "scenario default (<builtin default>) has neither a ground: nor a transit: section" in ground.stderr


def processes_mentioning(text):
    out = subprocess.run(["pgrep", "-f", text], capture_output=True, text=True).stdout.split()
    return [int(p) for p in out if int(p) != os.getpid()]


#: Moments of the start-up, each a condition on what the script has left in --out so far.
MOMENTS = {
    "at once": lambda out: True,  # set-up, the claim's re-run, the checks
    "claimed": lambda out: any(out.glob(".run.*")),  # the domain claimed, the mission's folder made
    "nodes starting": lambda out: any(out.glob(".run.*/logs/world.log")),
}


@pytest.mark.parametrize("moment", list(MOMENTS))
def test_a_ctrl_c_at_any_moment_is_honoured(tmp_path, moment):
    """SIGINT at a moment of the start-up: the script always stops, never with a shell parse
    error, never ignoring it; no node of it is left."""
    scenario = write(tmp_path, load_scenario("default"), "ctrl_c_moment.yaml")
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [str(WS / "run_mission.sh"), "--scenario", scenario, "--out", str(out), "--pace", "0.05"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # as in the test below
    )
    wait_for(lambda: MOMENTS[moment](out) or proc.poll() is not None, 120, f"the moment '{moment}'")
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    # 130 and the line from the script's trap; or, in the few milliseconds before bash has
    # set it (or while the interpreter of the claim starts), SIGINT's own end: stopped either way.
    assert proc.returncode in (130, -signal.SIGINT), stderr
    assert "syntax error" not in stderr and (proc.returncode != 130 or "interrupted" in stderr)
    wait_for(lambda: not processes_mentioning(f"scenario:={scenario}"), 30, "every node of the mission to stop")


def test_ctrl_c_stops_every_child(tmp_path):
    scenario = write(tmp_path, load_scenario("default"), "ctrl_c.yaml")  # a path only these nodes name
    args = ["--scenario", scenario, "--out", str(tmp_path / "out"), "--pace", "0.05"]
    proc = subprocess.Popen(
        [str(WS / "run_mission.sh"), *args, "--uavs-per-process", "1"],  # a process per UAV, as asked
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # A shell cannot trap a signal ignored when it started: restore SIGINT in case the
        # suite itself runs as a background job (which ignores it), as a terminal's Ctrl-C would.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )

    def started() -> bool:  # the mission runs in a fresh folder of its own inside --out
        return any("starting" in log.read_text() for log in (tmp_path / "out").glob(".run.*/logs/world.log"))

    wait_for(started, 60, "the mission to start")
    assert len(processes_mentioning(f"scenario:={scenario}")) == 5  # the world and 4 UAVs are up
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 130
    wait_for(lambda: not processes_mentioning(f"scenario:={scenario}"), 10, "every node of the mission to stop")
    assert "interrupted" in proc.stderr.read()
    assert not (tmp_path / "out" / "results.json").exists()  # an interrupted mission is no result


#: A passive viewer: a node that reads every lock-step topic of every UAV (as `ros2 topic
#: echo` or a dashboard would), started before the mission's nodes, on their domain.
VIEWER = """
import sys, rclpy
from rclpy.executors import ExternalShutdownException
from uav_coop import protocol
from uav_coop_msgs.msg import Command, Observation, RadioDelivery, TeamMessage
from uav_coop_ros.node_tools import qos_profile
rclpy.init()
node = rclpy.create_node("viewer")
lock = qos_profile(protocol.LOCKSTEP)
for i in range(int(sys.argv[1])):
    for kind, topic in ((Observation, protocol.observation_topic(i)), (RadioDelivery, protocol.radio_in_topic(i)),
                        (Command, protocol.command_topic(i)), (TeamMessage, protocol.radio_out_topic(i))):
        node.create_subscription(kind, topic, lambda m: None, lock)
print("viewing", flush=True)
try:
    rclpy.spin(node)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
"""


def test_a_viewer_reading_every_uav_topic_before_the_start_changes_nothing(tmp_path):
    """The viewer is up (and matched) before the world: the mission still starts only when
    the UAVs answer, and its results.json equals the in-process run's, whole."""
    domain, claim = claim_domain()
    scenario = load_scenario("default")
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    viewer = subprocess.Popen(
        [sys.executable, "-c", VIEWER, str(len(scenario.public.vehicles))],
        env=env,
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        assert viewer.stdout.readline().strip() == "viewing"
        out = tmp_path / "ros"
        proc = run_mission_sh("--scenario", write(tmp_path, scenario), "--out", str(out), "--domain", str(domain))
        assert proc.returncode == 0, proc.stderr[-3000:]
    finally:
        processes.stop_session(viewer)
        claim.close()
    assert_same_mission(json.loads((out / "results.json").read_text()), in_process(tmp_path, "default"))
