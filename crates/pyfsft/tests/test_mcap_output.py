"""The Foxglove MCAP that `aeuav-cli track -o x.mcap` writes, read by the Python `mcap` library:
every channel with its schema, the message counts the summary states, decodable JSON messages."""

from __future__ import annotations

import base64
import json
import subprocess
from pathlib import Path

import pytest

from conftest import CLI

make_reader = pytest.importorskip("mcap.reader").make_reader


def test_track_mcap_reads_in_the_python_mcap_library(scene: Path, tmp_path: Path) -> None:
    out = tmp_path / "track.mcap"
    subprocess.run(
        [str(CLI), "track", str(scene), "--init-from", str(scene.with_suffix(".keyframes.csv")), "-o", str(out)],
        check=True, capture_output=True,
    )
    with open(out, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        channels = {c.topic: (summary.schemas[c.schema_id].name, c.message_encoding) for c in summary.channels.values()}
        assert channels == {
            "/event_camera/events": ("event_camera_msgs/msg/EventPacket", "cdr"),
            "/aeuav/image": ("foxglove.CompressedImage", "json"),
            "/aeuav/annotations": ("foxglove.ImageAnnotations", "json"),
            "/aeuav/estimate": ("aeuav.Estimate", "json"),
        }
        stated = {summary.channels[i].topic: n for i, n in summary.statistics.channel_message_counts.items()}
        # The scene is 1 s: 120 packets of estimates, frames (and their boxes) at 15 Hz.
        assert stated["/aeuav/estimate"] == 120
        assert stated["/aeuav/image"] == stated["/aeuav/annotations"] == 15
        seen: dict[str, int] = {}
        for _, channel, message in reader.iter_messages():
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
            if channel.topic == "/aeuav/annotations":
                boxes = json.loads(message.data)["points"]
                assert boxes and boxes[0]["type"] == 2 and len(boxes[0]["points"]) == 4
            elif channel.topic == "/aeuav/image" and seen[channel.topic] == 1:
                image = json.loads(message.data)
                assert image["format"] == "png" and base64.b64decode(image["data"])[:8] == b"\x89PNG\r\n\x1a\n"
            elif channel.topic == "/aeuav/estimate":
                assert json.loads(message.data)["status"] in ("initializing", "tracking", "coasting", "lost")
        assert seen == stated
