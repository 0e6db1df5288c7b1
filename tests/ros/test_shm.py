"""The clean-up of what ``fastdds shm clean`` misses (uav_coop_ros.shm): an ownerless port
nobody maps is removed with its mutex; a port with its owner's lock, or one a live process
holds, is left alone."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from uav_coop_ros.shm import main, mapped_paths, orphan_ports, remove_orphan_ports


def ports(tmp_path, *names: str):
    for name in names:
        (tmp_path / name).write_bytes(b"\0" * 64)


def test_an_ownerless_port_goes_with_its_mutex_and_an_owned_one_stays(tmp_path):
    ports(
        tmp_path,
        "fastrtps_port7411",  # ownerless: its owner left, a killed peer never let go
        "sem.fastrtps_port7411_mutex",
        "fastrtps_port7413",  # owned: fastdds shm clean decides about it
        "fastrtps_port7413_el",
        "sem.fastrtps_port7413_mutex",
        "fastrtps_1f2e3d4c5b6a7988",  # a participant segment: not a port
        "fastrtps_port7415.tmp",  # not a port's name
    )
    removed = remove_orphan_ports(tmp_path)
    assert sorted(p.name for p in removed) == ["fastrtps_port7411", "sem.fastrtps_port7411_mutex"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "fastrtps_1f2e3d4c5b6a7988",
        "fastrtps_port7413",
        "fastrtps_port7413_el",
        "fastrtps_port7415.tmp",
        "sem.fastrtps_port7413_mutex",
    ]


@pytest.mark.processes
def test_a_port_a_live_process_holds_is_never_removed(tmp_path):
    ports(tmp_path, "fastrtps_port7421", "fastrtps_port7423")
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; f = open(sys.argv[1], 'rb'); print('open', flush=True); time.sleep(60)",
            str(tmp_path / "fastrtps_port7421"),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "open\n"
        assert str(tmp_path / "fastrtps_port7421") in mapped_paths()
        assert [p.name for p in remove_orphan_ports(tmp_path)] == ["fastrtps_port7423"]
        assert (tmp_path / "fastrtps_port7421").exists()
    finally:
        holder.kill()
        holder.wait()
    assert [p.name for p in remove_orphan_ports(tmp_path)] == ["fastrtps_port7421"]  # its holder is gone


def test_recent_files_can_be_spared_and_the_command_line_reports(tmp_path, capsys):
    ports(tmp_path, "fastrtps_port7431")
    assert orphan_ports(tmp_path, min_age_s=3600, in_use=set()) == []
    old = time.time() - 7200
    import os

    os.utime(tmp_path / "fastrtps_port7431", (old, old))
    assert [p.name for p in orphan_ports(tmp_path, min_age_s=3600, in_use=set())] == ["fastrtps_port7431"]
    assert main(["--dir", str(tmp_path)]) == 0
    assert "1 orphan Fast DDS port files removed" in capsys.readouterr().out
