"""pyfsft on HDF5 and the AE-UAV layout: the provided HDF5 files read to their published values
(and agree with h5py where it can read them: deflate, no filter), our writer round-trips through
pyfsft and h5py, per-event labels survive, a ROS 2 bag folder reads as its MCAP, a miniature
AE-UAV tree made by the CLI is read, annotated and tracked from Python, and a pickled spline
is opened only when trusted and then compared with our fit."""

from __future__ import annotations

import json
import pickle
import subprocess
from pathlib import Path

import h5py
import numpy as np
import pytest
from scipy.interpolate import make_smoothing_spline

import pyfsft
from pyfsft import annotate

ROOT = Path(__file__).resolve().parents[3]
from conftest import CLI  # noqa: E402  ($AEUAV_CLI or target/release)
SHARED = ROOT.parent / "shared" / "data"
HDF5 = SHARED / "derived" / "hdf5"


def expected() -> list:
    return json.loads((HDF5 / "expected.json").read_text())


@pytest.mark.parametrize("entry", expected(), ids=lambda e: e["file"])
def test_provided_files_read_to_their_published_values(entry: dict) -> None:
    events = pyfsft.read(HDF5 / entry["file"])
    assert len(events) == entry["events"]
    assert int(events["t"].sum()) == entry["sum_t"]
    assert int(events["x"].astype(np.int64).sum()) == entry["sum_x"]
    assert int(events["y"].astype(np.int64).sum()) == entry["sum_y"]
    assert int((events["p"] == 1).sum()) == entry["on"]
    assert (int(events["t"][0]), int(events["t"][-1])) == (entry["t_first"], entry["t_last"])
    # The same through read_hdf5, with no labels in these files.
    again, labels = pyfsft.read_hdf5(HDF5 / entry["file"])
    assert labels is None
    np.testing.assert_array_equal(again, events)


def test_h5py_reads_the_same_events() -> None:
    # Both files use deflate, which h5py reads without plugins (ECF would need Prophesee's).
    ours = pyfsft.read(HDF5 / "evk4_gzip.hdf5")
    with h5py.File(HDF5 / "evk4_gzip.hdf5", "r") as f:
        cd = f["/CD/events"][:]
    for field in ("x", "y", "p", "t"):
        np.testing.assert_array_equal(cd[field], ours[field])
    with h5py.File(HDF5 / "evk4_dsec.h5", "r") as f:
        t = f["/events/t"][:].astype(np.int64) + int(f["/t_offset"][()])
        x = f["/events/x"][:]
    dsec = pyfsft.read(HDF5 / "evk4_dsec.h5")
    np.testing.assert_array_equal(dsec["t"], t)
    np.testing.assert_array_equal(dsec["x"], x)


@pytest.mark.parametrize("compression", ["ecf", "gzip", "none"])
def test_write_hdf5_round_trips_with_labels(tmp_path: Path, compression: str) -> None:
    events = pyfsft.read(HDF5 / "gen3_sparklers_ecf.hdf5")
    labels = ((events["x"] > 320) & (np.arange(len(events)) % 5 == 0)).astype(np.uint8)
    out = tmp_path / f"copy_{compression}.hdf5"
    written = pyfsft.write_hdf5(
        out, events, sensor=(640, 480), compression=compression, labels=labels,
        attributes={"source": "pytest"},
    )
    assert written == len(events)
    back, back_labels = pyfsft.read_hdf5(out)
    np.testing.assert_array_equal(back, events)
    np.testing.assert_array_equal(back_labels, labels)
    # Named explicitly, as for a file whose layout is not guessed.
    named = pyfsft.read(out, hdf5_layout="events=/CD/events,labels=/CD/labels")
    np.testing.assert_array_equal(named, events)
    if compression != "ecf":
        with h5py.File(out, "r") as f:
            np.testing.assert_array_equal(f["/CD/events"]["t"], events["t"])
            np.testing.assert_array_equal(f["/CD/labels"][:], labels)
            assert f.attrs["source"] in ("pytest", b"pytest")
            assert f.attrs["geometry"] in ("640x480", b"640x480")


def test_write_and_read_errors_are_clear(tmp_path: Path) -> None:
    events = pyfsft.read(HDF5 / "gen3_dot_ecf.hdf5")
    with pytest.raises(ValueError, match="3 labels for 50027 events"):
        pyfsft.write_hdf5(tmp_path / "x.h5", events, labels=np.zeros(3, np.uint8))
    with pytest.raises(ValueError, match="not ecf, gzip or none"):
        pyfsft.write_hdf5(tmp_path / "x.h5", events, compression="lzma")
    with pytest.raises(pyfsft.FormatError, match="outside"):
        pyfsft.write_hdf5(tmp_path / "x.h5", events, sensor=(100, 100))
    with pytest.raises(pyfsft.FormatError, match="no known event layout|path not found"):
        pyfsft.read(HDF5 / "evk4_dsec.h5", hdf5_layout="prophesee")
    with pytest.raises(pyfsft.FormatError, match="unknown layout key"):
        pyfsft.read_hdf5(
            HDF5 / "evk4_dsec.h5", layout="x=/events/x,y=/events/y,t=/events/t,p=/events/p,z=/q"
        )


def test_a_ros2_bag_folder_reads_as_its_mcap_files() -> None:
    folder = SHARED / "real" / "event_camera_py" / "test_events_2"
    mcaps = sorted(folder.glob("*.mcap"))
    assert mcaps, folder
    events = pyfsft.read(folder)
    parts = [pyfsft.read(m) for m in mcaps]
    np.testing.assert_array_equal(events, np.concatenate(parts))


@pytest.fixture(scope="module")
def tree(tmp_path_factory) -> Path:
    """A miniature AE-UAV tree rendered by the CLI."""
    out = tmp_path_factory.mktemp("aeuav") / "AE-UAV"
    subprocess.run(
        [str(CLI), "dataset", "miniature", "-o", str(out), "--duration", "1"],
        check=True,
        capture_output=True,
    )
    return out


def test_a_miniature_record_is_read_annotated_and_tracked_from_python(tree: Path) -> None:
    info = json.loads(
        subprocess.run(
            [str(CLI), "dataset", "info", str(tree), "--json", "--split", "test", "--labels"],
            check=True,
            capture_output=True,
        ).stdout
    )
    (record,) = info["records"]
    events, labels = pyfsft.read_hdf5(record["events_file"])
    assert len(events) == record["events"] and labels is not None and len(labels) == len(events)
    # The keyframes on the event clock: frame 0 at the first event (the default assumption).
    txt = Path(record["events_file"]).with_suffix(".txt")
    rows, _ = annotate.read_keyframes(txt, origin_us=int(events["t"][0]))
    assert [int(rows[0, 0]), int(rows[-1, 0])] == record["keyframe_span_us"]
    truth = annotate.fit(rows)
    inside = (events["t"] >= rows[0, 0]) & (events["t"] <= rows[-1, 0])
    ours = truth.labels(events[inside])
    theirs = labels[inside].astype(bool)
    both = int((ours.astype(bool) & theirs).sum())
    iou = both / int((ours.astype(bool) | theirs).sum())
    # The CLI's check of the same record gives the same agreement.
    assert iou == pytest.approx(record["label_agreement"]["iou"], rel=1e-12)
    assert iou > 0.8
    # Track the annotated span from the first keyframe box.
    span = events[inside]
    boxes, statuses = pyfsft.track(span, tuple(rows[0, 1:5]), hz=60, sensor=(640, 360))
    assert len(boxes) > 10
    truth_boxes = truth(boxes[:, 0].astype(np.int64).clip(int(rows[0, 0]), int(rows[-1, 0])))
    centre_error = np.hypot(*(boxes[:, 1:3] - truth_boxes[:, :2]).T)
    assert np.median(centre_error) < 20, centre_error


def _smoothing_splines(rows: np.ndarray) -> dict:
    """AE-UAV-style per-coordinate SciPy splines of keyframes, time in seconds from the first."""
    seconds = (rows[:, 0] - rows[0, 0]) * 1e-6
    return {
        name: make_smoothing_spline(seconds, rows[:, i + 1], lam=annotate.DEFAULT_LAMBDA)
        for i, name in enumerate(("cx", "cy", "w", "h"))
    }


class _Marker:
    """Unpickling this writes a file: what an untrusted pickle can do."""

    def __init__(self, path: str) -> None:
        self.path = path

    def __reduce__(self):
        return (Path.write_text, (Path(self.path), "ran"))


def test_pickled_splines_load_only_when_trusted_and_match_our_fit(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    n = 30
    t = 5_000_000 + np.round(np.arange(n) * 1e6 / 15).astype(np.int64)
    s = (t - t[0]) * 1e-6
    rows = np.column_stack(
        [t, 300 + 40 * np.sin(2 * s) + rng.normal(0, 0.6, n), 200 + 10 * s,
         30 + rng.normal(0, 0.4, n), 18 + rng.normal(0, 0.4, n)]
    ).astype(np.float64)
    ours = annotate.fit(rows)
    splines = _smoothing_splines(rows)
    path = tmp_path / "r_interpolation_functions.pkl"
    for content in (splines, [splines[k] for k in ("cx", "cy", "w", "h")]):
        path.write_bytes(pickle.dumps(content))
        with pytest.raises(annotate.UntrustedPickleError, match="trust_pickle=True"):
            annotate.load_pickle(path)
        loaded = annotate.load_pickle(path, trust_pickle=True, time_origin_us=int(t[0]))
        report = loaded.compare(ours, hz=120)
        assert report["frames"] > 200
        assert max(report["max_abs_px"]) < 1e-6, report
        assert report["mean_iou"] == pytest.approx(1.0, abs=1e-9)
    # A wrong time origin shows in the comparison.
    shifted = annotate.load_pickle(path, trust_pickle=True, time_origin_us=int(t[0]) - 200_000)
    assert shifted.compare(ours)["mean_iou"] < 0.99
    # A pickle that would run code is never unpickled by default.
    marker = tmp_path / "ran.txt"
    evil = tmp_path / "evil.pkl"
    evil.write_bytes(pickle.dumps(_Marker(str(marker))))
    for not_true in (False, "yes", 1):
        with pytest.raises(annotate.UntrustedPickleError, match="not unpickled"):
            annotate.load_pickle(evil, trust_pickle=not_true)  # type: ignore[arg-type]
    assert not marker.exists()
    # Refused before the file is opened: a missing file gives the same error, not OSError.
    with pytest.raises(annotate.UntrustedPickleError, match="missing.pkl"):
        annotate.load_pickle(tmp_path / "missing.pkl")
    # The gate is what stands between the file and its code: trusted, it runs (and what it
    # returns, write_text's count, is then refused as not splines).
    with pytest.raises(ValueError, match="an int, not splines"):
        annotate.load_pickle(evil, trust_pickle=True)
    assert marker.read_text() == "ran"
    # Something else than splines is refused after loading, with what it held.
    path.write_bytes(pickle.dumps({"x": 1}))
    with pytest.raises(ValueError, match="no callable cx"):
        annotate.load_pickle(path, trust_pickle=True)
