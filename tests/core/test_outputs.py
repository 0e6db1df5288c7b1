"""Outputs are never lost: a bad --out fails before the work, a full disk leaves the previous
file and no partial one, two runs cannot share one folder, and a rerun replaces a result only
once the new one is complete."""

from __future__ import annotations

import errno
import json
import os
import re
from pathlib import Path

import pytest

from uav_coop import outputs
from uav_coop.cli import main


def no_space(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_a_full_disk_keeps_the_previous_file_and_leaves_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "results.json"
    target.write_text("the previous result\n")
    monkeypatch.setattr(outputs.os, "fsync", no_space)
    with pytest.raises(outputs.OutputError, match="No space left on device"):
        outputs.write_text(target, "the new one\n")
    assert target.read_text() == "the previous result\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.json"]


def test_a_figure_is_written_whole_or_not_at_all(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    png = outputs.save_figure(fig, tmp_path / "plot.png")
    assert png.read_bytes().startswith(b"\x89PNG")
    monkeypatch.setattr(outputs.os, "fsync", no_space)
    with pytest.raises(outputs.OutputError):
        outputs.save_figure(fig, tmp_path / "other.png")
    plt.close(fig)
    assert not (tmp_path / "other.png").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plot.png"]


@pytest.mark.parametrize("command", [["run", "default"], ["transit", "transit"], ["montecarlo", "--configs", "1"]])
def test_a_bad_out_fails_before_any_work_with_one_line(tmp_path, capsys, command):
    a_file = tmp_path / "file"
    a_file.write_text("")
    for bad, why in ((a_file, "is a file, not a folder"), ("/proc/uav_coop", "cannot write there")):
        assert main([*command, "--out", str(bad)]) == 2
        err = capsys.readouterr().err
        assert why in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_a_full_disk_during_a_run_exits_2_and_keeps_the_previous_results(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    assert main(["run", "default", "--out", str(out), "--no-plot"]) == 0
    before = (out / "results.json").read_text()
    capsys.readouterr()
    monkeypatch.setattr(outputs.os, "fsync", no_space)
    assert main(["run", "default", "--seed", "3", "--out", str(out), "--no-plot"]) == 2
    err = capsys.readouterr().err
    assert "No space left on device" in err and "nothing was changed there" in err
    assert (out / "results.json").read_text() == before
    assert json.loads(before)["seed"] == 0
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


def test_two_runs_cannot_share_one_out(tmp_path, capsys):
    out = outputs.prepare_out(tmp_path / "out")
    with outputs.out_lock(out):  # another run holds it
        assert main(["run", "default", "--out", str(out), "--no-plot"]) == 2
    assert "another run is writing into it" in capsys.readouterr().err
    assert not (out / "results.json").exists()
    assert main(["run", "default", "--out", str(out), "--no-plot"]) == 0  # once it is free


def test_a_rerun_of_another_scenario_leaves_no_stale_plot(tmp_path):
    out = tmp_path / "out"
    (out).mkdir()
    (out / "transit.png").write_bytes(b"\x89PNG from an ingress run")
    assert main(["run", "default", "--out", str(out)]) == 0
    assert not (out / "transit.png").exists()
    assert (out / "trajectories.png").read_bytes().startswith(b"\x89PNG")


#: Every name an earlier version wrote in an --out folder (probe, lock, temporaries) and the
#: final names: a link planted at any of them must not be written through.
PLANTED = [".lock", ".write-test-{pid}", ".results.json.{pid}.tmp", "results.json", "trajectories.png"]


def test_links_planted_in_out_are_never_written_through(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("keep me\n")
    out = tmp_path / "out"
    out.mkdir()
    for name in PLANTED:
        (out / name.format(pid=os.getpid())).symlink_to(victim)
    assert main(["run", "default", "--out", str(out)]) == 0
    assert victim.read_text() == "keep me\n"
    assert not (out / "results.json").is_symlink() and json.loads((out / "results.json").read_text())["seed"] == 0
    assert (out / "trajectories.png").read_bytes().startswith(b"\x89PNG")
    planted = {name.format(pid=os.getpid()) for name in PLANTED}
    assert not [p for p in out.iterdir() if p.name not in planted and p.name.startswith(".")]  # no temporary left


def test_a_rerun_keeps_the_umask_s_file_mode(tmp_path):
    outputs.write_text(tmp_path / "a.json", "{}\n")
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == outputs.FILE_MODE


def test_a_new_bag_is_written_beside_no_planted_link(tmp_path):
    from uav_coop.bag.rosbag2 import BagError, BagWriter

    victim = tmp_path / "victim"
    victim.write_text("keep me\n")
    (tmp_path / "bag").symlink_to(tmp_path / "elsewhere")  # a link at the bag's own name
    with pytest.raises(BagError):
        BagWriter(tmp_path / "bag")
    assert victim.read_text() == "keep me\n" and not (tmp_path / "elsewhere").exists()


def test_an_animation_is_written_through_no_planted_link(tmp_path):
    """`uavcoop animate`: links planted at the output's name and at the temporary name an
    earlier version used beside it are never written through."""
    victim = tmp_path / "victim"
    victim.write_text("keep me\n")
    assert main(["run", "default", "--out", str(tmp_path / "run"), "--no-plot"]) == 0
    out = tmp_path / "anim"
    out.mkdir()
    for name in ("mission.gif", ".mission.gif.tmp.gif", "frame.png"):
        (out / name).symlink_to(victim)
    results = str(tmp_path / "run" / "results.json")
    assert main(["animate", results, "--out", str(out / "mission.gif"), "--every", "20"]) == 0
    assert main(["animate", results, "--out", str(out / "frame.png")]) == 0
    assert victim.read_text() == "keep me\n"
    assert (out / "mission.gif").read_bytes().startswith(b"GIF8") and not (out / "mission.gif").is_symlink()
    assert (out / "frame.png").read_bytes().startswith(b"\x89PNG")


#: Where the project's own code may create a file other than through uav_coop.outputs: each
#: with O_CREAT | O_EXCL (a planted link, dangling or not, is refused) and, for the bag,
#: O_NOFOLLOW, in a folder it has just made.
OWN_OPENERS = {
    "src/uav_coop/uav_coop/outputs.py",
    "src/uav_coop/uav_coop/bag/rosbag2.py",  # BagWriter: its new MCAP file
    "src/uav_coop_ros/uav_coop_ros/keyfile.py",  # new_key_file
}
WRITERS = re.compile(r"\.write_text\(|\.write_bytes\(|\bopen\([^)]*['\"][wax]b?['\"]|\.savefig\(|os\.open\(")


def test_every_file_the_code_writes_goes_through_the_link_safe_writers():
    """A new writer that opens a final name directly (Path.write_text, open(..., "w"),
    savefig to a path) would follow a link planted there: the source is walked for them."""
    repo = Path(__file__).resolve().parents[2]
    found = []
    for path in sorted((repo / "src").rglob("*.py")):
        rel = path.relative_to(repo).as_posix()
        if rel in OWN_OPENERS:
            continue
        for k, line in enumerate(path.read_text().splitlines(), 1):
            code = line.split("#", 1)[0]
            if WRITERS.search(code) and "os.devnull" not in code and "BytesIO" not in code:
                found.append(f"{rel}:{k}: {line.strip()}")
    assert found == [], "write through uav_coop.outputs (write_bytes, write_text, save_figure):\n" + "\n".join(found)
