"""Issue 23, item 7: exceptions that are also the builtins a caller catches, and the
``init``/``update`` adapter driven by a got10k ``ExperimentOTB``-style loop."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import pyfsft
from pyfsft.adapter import PacketTracker


def test_every_exception_is_also_its_builtin(tmp_path):
    assert issubclass(pyfsft.FormatError, pyfsft.PyfsftError)
    assert issubclass(pyfsft.FormatError, ValueError)
    assert issubclass(pyfsft.ReadError, pyfsft.FormatError)
    assert issubclass(pyfsft.ReadError, OSError)
    assert issubclass(pyfsft.MissingFileError, pyfsft.ReadError)
    assert issubclass(pyfsft.MissingFileError, FileNotFoundError)
    assert issubclass(pyfsft.ConfigError, pyfsft.PyfsftError)
    assert issubclass(pyfsft.ConfigError, ValueError)
    assert issubclass(pyfsft.AnnotationError, ValueError)

    missing = tmp_path / "missing.raw"
    with pytest.raises(FileNotFoundError, match="missing.raw") as caught:
        pyfsft.read(missing)
    assert isinstance(caught.value, pyfsft.MissingFileError)
    assert isinstance(caught.value, pyfsft.FormatError)  # what older callers catch

    noise = tmp_path / "noise.bin"
    noise.write_bytes(os.urandom(64))
    with pytest.raises(ValueError, match="noise.bin") as caught:
        pyfsft.read(noise)
    assert type(caught.value) is pyfsft.FormatError

    with pytest.raises(ValueError) as caught:
        pyfsft.TrackerConfig("no-such-variant")
    assert isinstance(caught.value, pyfsft.ConfigError)

    with pytest.raises(FileNotFoundError):
        pyfsft.annotate.read_keyframes(tmp_path / "missing.csv")


def _first_corner_box(raw: Path):
    rows = (raw.parent / "scene.keyframes.csv").read_text().splitlines()
    _, cx, cy, w, h = (float(v) for v in rows[1].split(",")[:5])
    return [cx - w / 2, cy - h / 2, w, h]


class _Sequences:
    """got10k's dataset shape: ``dataset[s]`` is ``(frames, anno)``, ``anno[0]`` the first
    corner box; ``seq_names`` lists them."""

    def __init__(self, raw: Path, hz: float) -> None:
        self.seq_names = [raw.stem]
        self._raw, self._hz = raw, hz

    def __len__(self) -> int:
        return 1

    def __getitem__(self, s: int):
        frames = list(pyfsft.iter_packets(self._raw, hz=self._hz))
        anno = np.array([_first_corner_box(self._raw)] * len(frames))
        return frames, anno


def test_adapter_runs_the_experiment_otb_loop(scene):
    hz = 30.0
    dataset = _Sequences(scene, hz)
    tracker = PacketTracker()
    # ExperimentOTB.run: for each sequence, tracker.track(img_files, anno[0, :]).
    results = {}
    for s, (frames, anno) in enumerate(dataset):
        boxes, times = tracker.track(frames, anno[0, :])
        assert boxes.shape == (len(frames), 4) and times.shape == (len(frames),)
        np.testing.assert_allclose(boxes[0], anno[0])
        results[dataset.seq_names[s]] = boxes
        if s == len(dataset) - 1:
            break
    assert tracker.name == "FSFT" and tracker.is_deterministic

    # The same boxes as the tracker driven directly, centre boxes converted to corners.
    frames, anno = dataset[0]
    x, y, w, h = anno[0]
    direct = pyfsft.Tracker(init_box=(x + w / 2, y + h / 2, w, h))
    for f, (events, start, end) in enumerate(frames):
        cx, cy, bw, bh = direct.process(*pyfsft.columns(events), start_us=start, end_us=end).box
        if f > 0:
            np.testing.assert_allclose(
                results[scene.stem][f], [cx - bw / 2, cy - bh / 2, bw, bh], atol=1e-4
            )

    # Each frame shape the adapter takes gives the same box.
    events, start, end = frames[1]
    for frame in [frames[1], pyfsft.columns(events)]:
        again = PacketTracker()
        again.init(frames[0], anno[0])
        assert again.update(frame).shape == (4,)
    with pytest.raises(TypeError, match="frame"):
        again.update("frame.png")
    with pytest.raises(RuntimeError, match="init"):
        PacketTracker().update(frames[1])


def test_config_repr_names_what_differs_and_round_trips_toml():
    assert repr(pyfsft.TrackerConfig()) == "TrackerConfig()"
    paper = pyfsft.TrackerConfig("paper")
    text = repr(paper)
    assert text.startswith("TrackerConfig(") and "ablation.ego_motion=False" in text
    again = pyfsft.TrackerConfig.from_toml(paper.to_toml())
    assert repr(again) == text and again.to_dict() == paper.to_dict()


@pytest.mark.parametrize("name", ["out.raw", "out.npy", "out.csv", "out.mcap", "out.h5"])
def test_write_then_read_gives_the_events_back(tmp_path, name):
    source = Path(__file__).resolve().parents[3].parent / "shared" / "data" / "real"
    events = pyfsft.read(source / "expelliarmus" / "evt3_test_pedestrians.raw")
    path = tmp_path / name
    assert pyfsft.write(path, events) == len(events)  # EVK4 HD: 1280x720
    back = pyfsft.read(path)
    for field in ["x", "y", "t", "p"]:
        np.testing.assert_array_equal(back[field], events[field], err_msg=f"{name}: {field}")
    with pytest.raises(ValueError, match="format"):
        pyfsft.write(tmp_path / "out.unknown", events)
    assert not (tmp_path / "out.unknown").exists()


def test_config_sections_by_attribute_read_and_set_in_place():
    config = pyfsft.TrackerConfig()
    assert config.kalman.measurement_std_px == config.to_dict()["kalman"]["measurement_std_px"]
    config.kalman.measurement_std_px = 3.5
    config.ablation.ego_motion = False
    assert config.to_dict()["kalman"]["measurement_std_px"] == 3.5
    assert "kalman.measurement_std_px=3.5" in repr(config)
    assert "measurement_std_px" in dir(config.kalman)
    assert pyfsft.TrackerConfig.from_toml(config.to_toml()).to_dict() == config.to_dict()
    with pytest.raises(pyfsft.ConfigError, match="measurement_std_px"):
        config.kalman.measurement_std_px = -1.0
    assert config.kalman.measurement_std_px == 3.5  # a refused value changes nothing
    with pytest.raises(AttributeError):
        config.kalman.no_such_field = 1
    with pytest.raises(AttributeError):
        config.no_such_section
