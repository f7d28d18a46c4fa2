"""pyfsft: the API on real recordings and synthetic scenes, parity with the CLI, zero copy,
clear errors, and the image operators against OpenCV and scikit-image."""

from __future__ import annotations

import os
import subprocess
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

import pyfsft

ROOT = Path(__file__).resolve().parents[3]
REAL = ROOT.parent / "shared" / "data" / "real"
from conftest import CLI  # noqa: E402  ($AEUAV_CLI or target/release)


def real(relative: str) -> Path:
    path = REAL / relative
    if not path.exists():
        pytest.fail(f"missing real recording {path}")
    return path


def first_keyframe(raw: Path):
    rows = (raw.parent / "scene.keyframes.csv").read_text().splitlines()
    values = [float(v) for v in rows[1].split(",")]
    return tuple(values[1:5])


# --- readers ---------------------------------------------------------------------------


def test_read_matches_the_published_counts():
    events = pyfsft.read(real("faery/evt3.raw"))
    assert events.dtype == pyfsft.EVENTS_DTYPE and events.dtype.itemsize == 16
    assert len(events) == 1_218_618
    assert events["t"][0] == 11_200_224 and events["t"][-1] == 21_968_221
    aedat = pyfsft.read(real("faery/davis346.aedat4"))
    assert len(aedat) == 78_830 and int((aedat["p"] > 0).sum()) == 41_257


def test_iter_packets_covers_every_event_in_order():
    path = real("faery/evt3.raw")
    total, last_end = 0, None
    for events, start, end in pyfsft.iter_packets(path, hz=120):
        assert start < end and (last_end is None or start == last_end)
        if len(events):
            assert events["t"].min() >= start and events["t"].max() < end
        total += len(events)
        last_end = end
    assert total == 1_218_618
    counts = [len(e) for e, _, _ in pyfsft.iter_packets(path, n_events=100_000)]
    assert sum(counts) == 1_218_618 and max(counts) == 100_000


def test_bad_files_raise_format_errors(tmp_path):
    bad = tmp_path / "junk.raw"
    bad.write_bytes(b"% evt 3.0\n% end\n" + bytes([0xFF, 0xFF]) * 3 + b"\x01")
    with pytest.raises(pyfsft.FormatError):
        pyfsft.read(tmp_path / "missing.raw")
    unknown = tmp_path / "noise.bin"
    unknown.write_bytes(os.urandom(64))
    with pytest.raises(pyfsft.FormatError, match="noise.bin"):
        pyfsft.read(unknown)
    assert issubclass(pyfsft.FormatError, pyfsft.PyfsftError)


# --- tracker ---------------------------------------------------------------------------


def test_tracker_matches_the_cli_box_for_box(scene, tmp_path):
    track_csv = tmp_path / "track.csv"
    subprocess.run(
        [
            str(CLI), "track", str(scene), "--init-from",
            str(scene.parent / "scene.keyframes.csv"), "--hz", "120", "--imu", "none",
            "-o", str(track_csv),
        ],
        check=True,
        capture_output=True,
    )
    cli = np.loadtxt(track_csv, delimiter=",", skiprows=1, usecols=range(6))
    rows, statuses = pyfsft.track(pyfsft.read(scene), first_keyframe(scene), hz=120)
    assert rows.shape == cli.shape
    np.testing.assert_allclose(rows, cli, atol=2e-3)
    assert set(statuses) <= set(pyfsft.STATUSES) and "tracking" in statuses


def test_the_imu_feeds_the_tracker_as_the_cli_feeds_it(tmp_path):
    # A daylight city (the ego-motion stage sets events aside there): the CLI takes the scene's
    # x.imu.csv by default (`--imu auto`); Python is handed the same samples.
    scene = tmp_path / "scene.raw"
    subprocess.run(
        [
            str(CLI), "sim", "--background", "urban", "--light", "day", "--duration", "1",
            "--seed", "5", "-o", str(scene),
        ],
        check=True,
        capture_output=True,
    )
    track_csv = tmp_path / "track.csv"
    subprocess.run(
        [
            str(CLI), "track", str(scene), "--init-from",
            str(scene.parent / "scene.keyframes.csv"), "--hz", "120", "-o", str(track_csv),
        ],
        check=True,
        capture_output=True,
    )
    cli = np.loadtxt(track_csv, delimiter=",", skiprows=1, usecols=range(6))
    imu = np.loadtxt(scene.parent / "scene.imu.csv", delimiter=",", skiprows=1)
    t, gyro = imu[:, 0].astype(np.int64), np.ascontiguousarray(imu[:, 1:4], dtype=np.float32)
    tracker = pyfsft.Tracker(init_box=first_keyframe(scene))
    x, y, tt, p = pyfsft.columns(pyfsft.read(scene))
    with pytest.raises(ValueError, match="set_imu"):
        tracker.track(x, y, tt, p, hz=120, imu=(t, gyro))
    tracker.set_imu()
    rows, _ = tracker.track(x, y, tt, p, hz=120, imu=(t, gyro))
    assert rows.shape == cli.shape
    np.testing.assert_allclose(rows, cli, atol=2e-3)
    # The gyro changed what the tracker saw: without it the track differs.
    events_only, _ = pyfsft.Tracker(init_box=first_keyframe(scene)).track(x, y, tt, p, hz=120)
    assert not np.array_equal(rows, events_only)


def test_bad_imu_samples_are_value_errors():
    tracker = pyfsft.Tracker(init_box=(640.0, 360.0, 40.0, 30.0))
    gyro = np.zeros((3, 3), np.float32)
    with pytest.raises(ValueError, match="no IMU calibration"):
        tracker.push_imu(np.array([0, 5000, 10000], np.int64), gyro)
    tracker.set_imu(focal_px=1000.0, camera_from_imu=[[1, 0, 0], [0, 1, 0], [0, 0, 1]])
    tracker.push_imu(np.array([0, 5000, 10000], np.int64), gyro)
    with pytest.raises(ValueError, match="IMU sample 0: .* not after"):
        tracker.push_imu(np.array([10000], np.int64), gyro[:1])
    gyro[1, 2] = np.nan
    with pytest.raises(ValueError, match="IMU sample 1: .*not finite"):
        tracker.push_imu(np.array([20000, 25000, 30000], np.int64), gyro)
    with pytest.raises(ValueError, match=r"gyro must be \(2, 3\)"):
        tracker.push_imu(np.array([40000, 45000], np.int64), gyro)
    with pytest.raises(ValueError, match="not a rotation"):
        tracker.set_imu(camera_from_imu=[[2, 0, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(ValueError, match="focal_px"):
        tracker.set_imu(focal_px=float("nan"))


def test_process_per_packet_agrees_with_track(scene):
    events = pyfsft.read(scene)
    x, y, t, p = pyfsft.columns(events)
    init = first_keyframe(scene)
    whole, _ = pyfsft.Tracker(init_box=init).track(x, y, t, p, hz=120)
    structured, _ = pyfsft.Tracker(init_box=init).track(events, hz=120)
    np.testing.assert_array_equal(whole, structured)
    tracker = pyfsft.Tracker(init_box=init)
    for k, (packet, start, end) in enumerate(pyfsft.iter_packets(scene, hz=120)):
        px, py_, pt, pp = pyfsft.columns(packet)
        estimate = tracker.process(px, py_, pt, pp, start_us=start, end_us=end)
        assert estimate.t_us == end
        np.testing.assert_allclose(estimate.box, whole[k, 1:5], atol=1e-4)
    with pytest.raises(AttributeError):
        estimate.confidence = 1.0  # frozen


def test_process_borrows_the_arrays():
    n = 2_000_000
    rng = np.random.default_rng(1)
    x = rng.integers(600, 680, n).astype(np.uint16)
    y = rng.integers(320, 400, n).astype(np.uint16)
    t = np.sort(rng.integers(0, 8_000, n)).astype(np.int64)
    p = rng.integers(0, 2, n).astype(np.uint8)
    tracker = pyfsft.Tracker(init_box=(640.0, 360.0, 40.0, 40.0))
    tracker.process(x[:10], y[:10], t[:10], p[:10])
    tracemalloc.start()
    tracker.process(x, y, t, p, start_us=0, end_us=8_000)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    # The columns hold 26 MB; a copy of any of them would show here.
    assert peak < 1_000_000, f"{peak} bytes allocated while processing"


def test_wrong_arrays_are_clear_errors():
    tracker = pyfsft.Tracker(init_box=(640.0, 360.0, 40.0, 40.0))
    x = np.arange(10, dtype=np.uint16)
    t = np.arange(10, dtype=np.int64)
    p = np.ones(10, dtype=np.uint8)
    with pytest.raises(TypeError):
        tracker.process(x.astype(np.float32), x, t, p)
    with pytest.raises(ValueError, match="contiguous"):
        tracker.process(np.arange(20, dtype=np.uint16)[::2], x, t, p)
    with pytest.raises(ValueError, match="length"):
        tracker.process(x, x[:5], t, p)
    with pytest.raises(ValueError, match="empty packet"):
        empty = np.empty(0, dtype=np.uint16)
        tracker.process(empty, empty, np.empty(0, dtype=np.int64), np.empty(0, dtype=np.uint8))
    with pytest.raises(ValueError, match="integers or bools"):
        tracker.process(x, x, t, p.astype(np.float64))
    with pytest.raises(ValueError, match="structured array"):
        tracker.track(x, x)
    # Other polarity conventions are accepted: -1/+1 and bool.
    tracker.process(x, x, t, np.where(p > 0, 1, -1).astype(np.int16))
    tracker.process(x, x, t, p.astype(bool))


def test_config_round_trips_and_bad_values_are_config_errors():
    config = pyfsft.TrackerConfig()
    d = config.to_dict()
    assert d["fast_path"]["match_threshold"] == pytest.approx(0.3)
    d["slow_path"]["interval_packets"] = 3
    again = pyfsft.TrackerConfig.from_dict(d)
    assert again.to_dict()["slow_path"]["interval_packets"] == 3
    assert pyfsft.TrackerConfig.from_toml(again.to_toml()).to_dict() == again.to_dict()
    assert pyfsft.TrackerConfig("origin").to_dict()["ablation"]["kalman"] is False
    d["fast_path"]["match_threshold"] = float("nan")
    with pytest.raises(pyfsft.ConfigError, match="match_threshold"):
        pyfsft.TrackerConfig.from_dict(d)
    with pytest.raises(pyfsft.ConfigError, match="unknown"):
        pyfsft.TrackerConfig.from_dict({"fast_path": {"no_such_knob": 1}})
    with pytest.raises(pyfsft.ConfigError, match="outside"):
        pyfsft.Tracker(init_box=(5000.0, 10.0, 20.0, 20.0))


# --- image operators against OpenCV and scikit-image -------------------------------------


def test_scharr_matches_opencv():
    cv2 = pytest.importorskip("cv2")
    rng = np.random.default_rng(2)
    image = rng.random((48, 64), dtype=np.float32)
    dx, dy = pyfsft.scharr(image)
    np.testing.assert_allclose(dx, cv2.Scharr(image, cv2.CV_32F, 1, 0), atol=1e-4)
    np.testing.assert_allclose(dy, cv2.Scharr(image, cv2.CV_32F, 0, 1), atol=1e-4)


def test_canny_agrees_with_opencv_on_scharr_gradients():
    cv2 = pytest.importorskip("cv2")
    # A bright disc and a square on a dark ground, 8-bit, as OpenCV's Canny wants it.
    yy, xx = np.mgrid[0:96, 0:96]
    image = np.zeros((96, 96), dtype=np.uint8)
    image[(xx - 40) ** 2 + (yy - 44) ** 2 < 20**2] = 200
    image[60:85, 62:90] = 120
    dx = cv2.Scharr(image, cv2.CV_16S, 1, 0)
    dy = cv2.Scharr(image, cv2.CV_16S, 0, 1)
    low, high = 800.0, 2000.0
    theirs = cv2.Canny(dx, dy, low, high, L2gradient=True)
    ours = pyfsft.canny(image.astype(np.float32), low, high)
    # OpenCV skips the 1-pixel image border in its suppression as we do; the quantisation of
    # directions and the tie rule agree, so edges should too (allow a handful of pixels).
    a, b = ours > 0, theirs > 0
    assert a.sum() > 100
    assert (a ^ b).sum() <= 0.02 * (a | b).sum(), f"{(a ^ b).sum()} of {(a | b).sum()} differ"


def test_skeleton_matches_scikit_image():
    morphology = pytest.importorskip("skimage.morphology")
    mask = np.zeros((40, 60), dtype=np.uint8)
    mask[8:30, 10:50] = 1
    mask[20:36, 25:35] = 1
    ours = pyfsft.skeletonize(mask) > 0
    theirs = morphology.skeletonize(mask.astype(bool), method="zhang")
    assert ours.sum() > 10
    # Definitional difference: scikit-image's table-driven Zhang-Suen keeps up to two more
    # pixels at the end of each branch; the medial lines themselves are the same pixels.
    assert not (ours & ~theirs).any(), "our skeleton is a subset of theirs"
    padded = np.pad(theirs, 1)
    neighbours = sum(
        np.roll(np.roll(padded, dy, 0), dx, 1)
        for dy in (-1, 0, 1)
        for dx in (-1, 0, 1)
        if (dy, dx) != (0, 0)
    )[1:-1, 1:-1]
    ends = int((theirs & (neighbours == 1)).sum())
    assert (theirs & ~ours).sum() <= 2 * ends, f"{(theirs & ~ours).sum()} extra, {ends} ends"
    np.testing.assert_array_equal(pyfsft.skeletonize(ours.astype(np.uint8)) > 0, ours)
