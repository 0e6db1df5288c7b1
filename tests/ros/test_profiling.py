"""UAV_COOP_PROFILE (node_tools._profiled): a node's spin profiled into the folder named,
and a name that is no folder said in one line, the node running on unprofiled."""

from __future__ import annotations

import pstats

from uav_coop_ros.node_tools import PROFILE_ENV, _profiled


def test_a_named_folder_gets_one_profile_per_process(tmp_path, monkeypatch):
    monkeypatch.setenv(PROFILE_ENV, str(tmp_path))
    with _profiled("world_sim"):
        sum(i * i for i in range(1000))
    (written,) = tmp_path.glob("world_sim-*.prof")
    assert pstats.Stats(str(written)).total_calls > 0


def test_a_profile_folder_that_is_none_is_said_and_nothing_breaks(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(PROFILE_ENV, str(tmp_path / "missing"))
    with _profiled("world_sim"):
        pass
    assert "is not a folder; not profiling" in capsys.readouterr().err
    assert not (tmp_path / "missing").exists()


def test_unset_means_no_profile(tmp_path, monkeypatch):
    monkeypatch.delenv(PROFILE_ENV, raising=False)
    monkeypatch.chdir(tmp_path)
    with _profiled("world_sim"):
        pass
    assert list(tmp_path.iterdir()) == []
