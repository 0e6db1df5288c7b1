"""Damaged bags (uav_coop.bag.rosbag2's reader): every damage is one BagError naming the
file, never another exception, a hang on a special file, a read outside the bag folder or a
decompression that fills the memory. The readers (`uavcoop bag report`, `animate`, the
replay's check) all read through read_info and read_messages, and turn a BagError into one
line and exit 2 (tests/core/test_bag.py: test_bag_verbs_name_a_missing_bag)."""

from __future__ import annotations

import os
import shutil
import struct
import threading
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uav_coop.bag.rosbag2 import MAX_CHUNK_BYTES, METADATA, BagError, BagWriter, read_info, read_messages

TOPICS = {"/status": "std_msgs/msg/String", "/clock": "rosgraph_msgs/msg/Clock"}


def small_bag(folder: Path) -> Path:
    """A whole bag of 60 messages on two topics, in more than one zstd chunk."""
    from mcap_ros2._dynamic import serialize_dynamic

    from uav_coop.bag.msgdefs import complete_definition

    writer = BagWriter(folder)
    for name, type_name in TOPICS.items():
        writer.add_topic(name, type_name)
    string = serialize_dynamic("std_msgs/msg/String", complete_definition("std_msgs/msg/String"))
    encode = string["std_msgs/msg/String"]
    for k in range(30):
        writer.write("/status", k * 10**9, encode({"data": f"step {k} " + "x" * (k * 40)}))
        writer.write_dict("/clock", k * 10**9, {"clock": {"sec": k, "nanosec": 0}})
    return writer.close()


@pytest.fixture(scope="module")
def whole(tmp_path_factory) -> Path:
    return small_bag(tmp_path_factory.mktemp("whole") / "bag")


def read_all(bag: Path) -> int:
    read_info(bag)
    return sum(1 for _ in read_messages(bag))


def copy_of(whole: Path, tmp: Path) -> tuple[Path, Path]:
    bag = tmp / "bag"
    shutil.copytree(whole, bag)
    return bag, bag / read_info(bag).files[0]


def set_files(bag: Path, files: list[str]) -> None:
    meta = yaml.safe_load((bag / METADATA).read_text())
    meta["rosbag2_bagfile_information"]["relative_file_paths"] = files
    (bag / METADATA).write_text(yaml.safe_dump(meta))


def test_the_whole_bag_reads(whole):
    assert read_all(whole) == 60


@pytest.mark.parametrize("name", ["../outside.mcap", "/etc/hostname", "", "sub/../../outside.mcap"])
def test_a_file_path_out_of_the_bag_folder_is_refused_and_not_read(whole, tmp_path, name):
    bag, mcap = copy_of(whole, tmp_path)
    shutil.copy(mcap, tmp_path / "outside.mcap")  # readable, had the reader gone there
    set_files(bag, [name])
    with pytest.raises(BagError, match="not a file inside the bag folder"):
        read_all(bag)


def test_a_link_out_of_the_bag_folder_is_refused(whole, tmp_path):
    bag, mcap = copy_of(whole, tmp_path)
    outside = tmp_path / "outside.mcap"
    mcap.rename(outside)
    mcap.symlink_to(outside)
    with pytest.raises(BagError, match="a link"):
        read_all(bag)
    (bag / METADATA).rename(tmp_path / "meta.yaml")
    (bag / METADATA).symlink_to(tmp_path / "meta.yaml")
    with pytest.raises(BagError, match="a link"):
        read_info(bag)


def test_a_fifo_as_the_bag_file_or_its_metadata_is_refused_without_blocking(whole, tmp_path):
    """Opened without a writer, a FIFO would block a reader forever: read in a thread with a
    bound, so that a regression fails the test instead of hanging the suite."""
    bag, mcap = copy_of(whole, tmp_path)
    mcap.unlink()
    os.mkfifo(mcap)
    other = tmp_path / "other"
    other.mkdir()
    os.mkfifo(other / METADATA)
    said: list[str] = []

    def read() -> None:
        for folder, reader in ((bag, read_all), (other, read_info)):
            try:
                reader(folder)
            except BagError as exc:
                said.append(str(exc))

    thread = threading.Thread(target=read, daemon=True)
    thread.start()
    thread.join(30)
    assert not thread.is_alive(), "a reader blocked on a FIFO"
    assert len(said) == 2 and all("not a regular file" in s for s in said), said


def chunk_offsets(data: bytes) -> list[int]:
    """Where the chunks of an MCAP file start, walked on the records' framing."""
    at, out = 8, []
    while at + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, at)
        if opcode == 0x06:
            out.append(at)
        if opcode == 0x02:
            break
        at += 9 + length
    return out


def test_a_decompression_bomb_is_refused_before_it_is_decompressed(whole, tmp_path):
    """A chunk declaring 2 TiB uncompressed (zstd would allocate what the chunk declares)."""
    bag, mcap = copy_of(whole, tmp_path)
    data = bytearray(mcap.read_bytes())
    first = chunk_offsets(bytes(data))[0]
    struct.pack_into("<Q", data, first + 9 + 16, 2**41)
    mcap.write_bytes(bytes(data))
    with pytest.raises(BagError, match=f"at most {MAX_CHUNK_BYTES}"):
        read_all(bag)


def test_a_chunk_index_pointing_into_another_record_is_refused(whole, tmp_path):
    """A bomb hidden where the record walk sees no chunk, pointed at by the summary."""
    from mcap.reader import make_reader

    bag, mcap = copy_of(whole, tmp_path)
    data = bytearray(mcap.read_bytes())
    with mcap.open("rb") as fh:
        index = make_reader(fh).get_summary().chunk_indexes[0]
    # Every chunk index record holds its chunk_start_offset first (after opcode, length,
    # message start and end times): move the first index one byte on.
    needle = struct.pack("<Q", index.chunk_start_offset)
    summary_at = len(data) // 2
    where = data.index(needle, max(summary_at, chunk_offsets(bytes(data))[-1] + 9))
    struct.pack_into("<Q", data, where, index.chunk_start_offset + 1)
    mcap.write_bytes(bytes(data))
    with pytest.raises(BagError):
        read_all(bag)


def test_a_schema_that_names_itself_is_refused(tmp_path):
    """``pkg/msg/Loop`` holding a ``Loop``: a decoder built from it recurses without end."""
    from mcap.writer import Writer

    bag = tmp_path / "bag"
    small_bag(bag)
    mcap = bag / read_info(bag).files[0]
    mcap.unlink()
    with mcap.open("wb") as fh:
        writer = Writer(fh)
        writer.start(profile="ros2")
        schema = writer.register_schema("pkg/msg/Loop", "ros2msg", b"int32 a\npkg/Loop next\n")
        channel = writer.register_channel("/status", "cdr", schema)
        writer.add_message(channel, log_time=0, data=b"\0\1\0\0" + b"\0" * 8, publish_time=0)
        writer.finish()
    with pytest.raises(BagError, match="not a readable MCAP file"):
        read_all(bag)


def test_truncations_at_every_record_boundary_are_named(whole, tmp_path):
    bag, mcap = copy_of(whole, tmp_path)
    data = mcap.read_bytes()
    for cut in sorted({*chunk_offsets(data), 4, 8, 9, 20, len(data) // 3, len(data) - 30, len(data) - 1}):
        mcap.write_bytes(data[:cut])
        with pytest.raises(BagError):
            read_all(bag)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_any_truncation_or_corruption_is_a_bag_error_or_a_read(whole, tmp_path_factory, data):
    """Hypothesis over cuts, overwritten bytes and flipped bits of the MCAP file and of
    metadata.yaml: each read either gives messages or one BagError, nothing else."""
    tmp = tmp_path_factory.mktemp("damaged")
    bag, mcap = copy_of(whole, tmp)
    target = data.draw(st.sampled_from([mcap, bag / METADATA]), label="file")
    raw = bytearray(target.read_bytes())
    damage = data.draw(st.sampled_from(["cut", "overwrite", "flip"]), label="damage")
    if damage == "cut":
        raw = raw[: data.draw(st.integers(0, len(raw) - 1), label="cut at")]
    else:
        for _ in range(data.draw(st.integers(1, 8), label="places")):
            at = data.draw(st.integers(0, len(raw) - 1), label="at")
            if damage == "flip":
                raw[at] ^= 1 << data.draw(st.integers(0, 7), label="bit")
            else:
                raw[at] = data.draw(st.integers(0, 255), label="byte")
    target.write_bytes(bytes(raw))
    try:
        read_all(bag)
    except BagError as exc:
        assert str(exc)
