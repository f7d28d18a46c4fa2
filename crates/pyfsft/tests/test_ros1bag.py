"""ROS 1 bags written by an independent writer, the pure-Python ``rosbags`` package, read by our
reader (``pyfsft.read``, ``aeuav-cli info``) and converted by ``aeuav-cli convert x.bag x.mcap``:
exactly the events written come back. The bags are made here, at test time, in a temporary
folder; none is committed.

``rosbags`` writes the records (bag header, chunks with their connections and messages, index
data, chunk infos) and serializes the messages from their definitions; the events go in as
``dvs_msgs/Event`` / ``prophesee_event_msgs/Event`` (``uint16 x, uint16 y, time ts,
bool polarity``) and come back as µs since the epoch, ``s·10⁶ + ns // 1000``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pyfsft
from conftest import CLI

WIDTH, HEIGHT = 640, 480
EVENT_MSG = "uint16 x\nuint16 y\ntime ts\nbool polarity\n"


def _rosbags():
    """The ``rosbags`` package, installed into this interpreter when missing (as
    ``scripts/test-all`` installs the other packages the tests compare with); the tests skip
    only when the package registry cannot be reached."""
    try:
        import rosbags  # noqa: F401
    except ImportError:
        done = subprocess.run(
            [sys.executable, "-m", "pip", "install", "--quiet", "rosbags"],
            capture_output=True, text=True,
        )
        if done.returncode != 0:
            pytest.skip(f"rosbags is not installed and pip cannot install it (registry unreachable?): {done.stderr.strip()[-300:]}")
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    for package in ("dvs_msgs", "prophesee_event_msgs"):
        store.register(get_types_from_msg(EVENT_MSG, f"{package}/msg/Event"))
        store.register(get_types_from_msg(
            f"std_msgs/Header header\nuint32 height\nuint32 width\n{package}/Event[] events\n",
            f"{package}/msg/EventArray",
        ))
    return Writer, store


def _messages(seed: int, count: int, per_message: int) -> list[np.ndarray]:
    """``count`` messages of ``per_message`` events each, in time order, with nanoseconds that
    are not whole microseconds (the reader truncates them) and times across whole seconds."""
    rng = np.random.default_rng(seed)
    start_ns = 1_700_000_000 * 10**9 + 999_000_123
    steps = rng.integers(0, 50_000, size=count * per_message)
    t_ns = start_ns + np.cumsum(steps)
    out = []
    for m in range(count):
        sl = slice(m * per_message, (m + 1) * per_message)
        n = per_message
        out.append(np.rec.fromarrays(
            [rng.integers(0, WIDTH, n).astype(np.uint16), rng.integers(0, HEIGHT, n).astype(np.uint16),
             t_ns[sl].astype(np.int64), rng.integers(0, 2, n).astype(np.uint8)],
            names="x,y,t_ns,p",
        ))
    return out


def write_bag(path: Path, package: str, messages: list[np.ndarray], *, compression: str = "none",
              chunk_bytes: int | None = None, topic: str = "/dvs/events") -> None:
    """A ROS 1 bag of ``package``/EventArray messages on ``topic`` (chunks ``none``, ``lz4`` or
    ``bz2``; at most about ``chunk_bytes`` of messages per chunk)."""
    Writer, store = _rosbags()
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    Event = store.types[f"{package}/msg/Event"]
    EventArray = store.types[f"{package}/msg/EventArray"]
    msgtype = f"{package}/msg/EventArray"
    writer = Writer(path)
    if compression != "none":
        writer.set_compression({"lz4": Writer.CompressionFormat.LZ4, "bz2": Writer.CompressionFormat.BZ2}[compression])
    if chunk_bytes is not None:
        writer.chunk_threshold = chunk_bytes
    with writer:
        connection = writer.add_connection(topic, msgtype, typestore=store)
        for seq, events in enumerate(messages):
            stamp_ns = int(events["t_ns"][-1])
            stamp = Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
            message = EventArray(
                header=Header(seq=seq, stamp=stamp, frame_id="camera"),
                height=HEIGHT,
                width=WIDTH,
                events=[
                    Event(x=int(x), y=int(y), ts=Time(sec=int(t) // 10**9, nanosec=int(t) % 10**9), polarity=bool(p))
                    for x, y, t, p in zip(events["x"], events["y"], events["t_ns"], events["p"])
                ],
            )
            writer.write(connection, stamp_ns, store.serialize_ros1(message, msgtype))


def expected(messages: list[np.ndarray]) -> np.ndarray:
    """The events as ``pyfsft.read`` should return them."""
    allm = np.concatenate(messages)
    out = np.zeros(len(allm), dtype=pyfsft.EVENTS_DTYPE)
    out["x"], out["y"], out["p"] = allm["x"], allm["y"], allm["p"]
    out["t"] = allm["t_ns"] // 1000
    return out


def info(path: Path) -> dict:
    done = subprocess.run([str(CLI), "info", "--json", str(path)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


CASES = [
    ("dvs_msgs", "none", None),
    ("prophesee_event_msgs", "none", None),
    ("dvs_msgs", "lz4", None),
    ("prophesee_event_msgs", "lz4", 4096),  # several lz4 chunks
    ("dvs_msgs", "none", 4096),  # several plain chunks
]


@pytest.mark.parametrize(("package", "compression", "chunk_bytes"), CASES)
def test_bags_written_by_rosbags_read_back_exactly(tmp_path: Path, package: str, compression: str,
                                                    chunk_bytes: int | None) -> None:
    messages = _messages(seed=len(package) + len(compression), count=12, per_message=257)
    bag = tmp_path / "events.bag"
    write_bag(bag, package, messages, compression=compression, chunk_bytes=chunk_bytes)
    want = expected(messages)

    got = pyfsft.read(bag)
    assert got.dtype == pyfsft.EVENTS_DTYPE
    np.testing.assert_array_equal(got, want)

    report = info(bag)
    assert report["format"] == "bag"
    assert report["geometry"] == f"{WIDTH}x{HEIGHT}"
    assert report["events"] == len(want)
    assert report["on_events"] == int(want["p"].sum())
    assert (report["first_micros"], report["last_micros"]) == (int(want["t"][0]), int(want["t"][-1]))
    assert report["event_topic"] == "/dvs/events"
    assert [(t["topic"], t["schema"], t["messages"], t["events"]) for t in report["topics"]] == [
        ("/dvs/events", f"{package}/EventArray", len(messages), True),
    ]


def test_a_bag_converts_to_mcap_that_info_and_read_give_back_unchanged(tmp_path: Path) -> None:
    messages = _messages(seed=7, count=9, per_message=300)
    bag, mcap = tmp_path / "x.bag", tmp_path / "x.mcap"
    write_bag(bag, "dvs_msgs", messages, compression="lz4", chunk_bytes=8192)
    want = expected(messages)
    done = subprocess.run([str(CLI), "convert", str(bag), str(mcap)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    report = info(mcap)
    assert report["format"] == "mcap"
    assert report["geometry"] == f"{WIDTH}x{HEIGHT}"
    assert report["events"] == len(want)
    assert (report["first_micros"], report["last_micros"]) == (int(want["t"][0]), int(want["t"][-1]))
    np.testing.assert_array_equal(pyfsft.read(mcap), want)


def test_a_bz2_bag_is_refused_with_the_decompress_hint(tmp_path: Path) -> None:
    bag = tmp_path / "bz2.bag"
    write_bag(bag, "dvs_msgs", _messages(seed=3, count=2, per_message=10), compression="bz2")
    done = subprocess.run([str(CLI), "info", str(bag)], capture_output=True, text=True)
    assert done.returncode == 1, done.stderr
    assert "bz2" in done.stderr and "rosbag decompress" in done.stderr and str(bag) in done.stderr
    with pytest.raises(pyfsft.FormatError, match="bz2"):
        pyfsft.read(bag)
