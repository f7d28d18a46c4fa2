"""Issue 23, item 7: ``pyfsft.info`` as ``aeuav-cli info --json`` reports a file, the geometry
and triggers on what ``read`` returns, and ``DtypeError`` (a ``TypeError``) for arrays of the
wrong dtype."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

import pyfsft

from conftest import CLI

REAL = Path(__file__).resolve().parents[3].parent / "shared" / "data" / "real"
MCAP_WITH_TRIGGERS = REAL / "event_camera_py" / "test_events_1.mcap"


def cli_info(path: Path) -> dict:
    out = subprocess.run(
        [str(CLI), "info", "--json", str(path)], check=True, capture_output=True, text=True
    )
    return json.loads(out.stdout)


@pytest.mark.parametrize(
    "relative",
    [
        "event_camera_py/test_events_1.mcap",
        "event_camera_codecs/evt3_trigger.mcap",
        "faery/evt3.raw",
        "faery/evt2.raw",
        "faery/gen4.dat",
        "faery/davis346.aedat4",
        "expelliarmus/NCARS_obj_004397_td.dat",
    ],
)
def test_info_is_what_the_cli_reports(relative):
    path = REAL / relative
    ours = pyfsft.info(path)
    theirs = cli_info(path)
    theirs.pop("imu", None)  # the CLI's own additions, documented as not part of info()
    theirs.pop("hdf5_objects", None)
    assert ours.to_dict() == theirs
    assert ours.events == theirs["events"] > 0
    assert ours.first_micros is not None and ours.last_micros is not None
    assert ours.duration_micros >= abs(ours.last_micros - ours.first_micros)
    if theirs["geometry"] is not None:
        width, height = (int(v) for v in theirs["geometry"].split("x"))
        assert ours.geometry == (width, height)


def test_info_of_a_known_recording_and_its_errors(tmp_path):
    report = pyfsft.info(MCAP_WITH_TRIGGERS)
    assert (report.events, report.triggers, report.geometry) == (343_474, 4_157, (640, 480))
    assert report.format == "mcap"
    assert report.topics[0]["topic"] == "/event_camera/events"
    assert report.topics[0]["messages"] == 517
    with pytest.raises(AttributeError):
        report.events = 0  # type: ignore[misc]  # frozen, as the other results
    with pytest.raises(FileNotFoundError, match="missing.raw"):
        pyfsft.info(tmp_path / "missing.raw")
    noise = tmp_path / "noise.bin"
    noise.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(pyfsft.FormatError, match="noise.bin"):
        pyfsft.info(noise)


def test_read_carries_the_geometry_and_the_triggers():
    events = pyfsft.read(MCAP_WITH_TRIGGERS)
    assert isinstance(events, np.ndarray) and isinstance(events, pyfsft.Events)
    assert events.dtype == pyfsft.EVENTS_DTYPE and len(events) == 343_474
    assert events.geometry == (640, 480)
    triggers = events.triggers
    assert triggers.dtype == pyfsft.TRIGGERS_DTYPE and len(triggers) == 4_157
    assert set(np.unique(triggers["value"])) <= {0, 1}
    # The triggers fall inside the recording's clock, as the events do.
    assert events["t"].min() - 1_000_000 <= triggers["t"].min() <= triggers["t"].max()
    assert triggers["t"].max() <= events["t"].max() + 1_000_000
    # Slices and field views describe the same recording; the plain array is one call away.
    assert events[:10].geometry == (640, 480) and len(events[:10].triggers) == 4_157
    assert type(np.asarray(events)) is np.ndarray

    no_triggers = pyfsft.read(REAL / "faery" / "evt3.raw")
    assert no_triggers.geometry == (1280, 720)
    assert len(no_triggers.triggers) == pyfsft.info(REAL / "faery" / "evt3.raw").triggers


def test_write_takes_the_geometry_read_carries(tmp_path):
    events = pyfsft.read(MCAP_WITH_TRIGGERS)[:5_000]
    out = tmp_path / "small.npy"
    assert pyfsft.write(out, events) == 5_000  # no sensor=: the events' 640x480
    back = pyfsft.read(out)
    assert back.geometry == (640, 480)
    np.testing.assert_array_equal(back["t"], events["t"])
    # A plain array (no geometry) still writes with the documented default, EVK4 HD.
    plain = tmp_path / "plain.csv"
    pyfsft.write(plain, np.asarray(events))
    assert pyfsft.info(plain).geometry == pyfsft.EVK4_HD


def test_wrong_dtypes_are_type_errors(tmp_path):
    assert issubclass(pyfsft.DtypeError, TypeError)
    assert issubclass(pyfsft.DtypeError, pyfsft.PyfsftError)
    tracker = pyfsft.Tracker(init_box=(640.0, 360.0, 40.0, 40.0))
    x = np.arange(10, dtype=np.uint16)
    t = np.arange(10, dtype=np.int64)
    p = np.ones(10, dtype=np.uint8)
    with pytest.raises(pyfsft.DtypeError, match="x must be an array of dtype uint16, not float32"):
        tracker.process(x.astype(np.float32), x, t, p)
    with pytest.raises(pyfsft.DtypeError, match="t must be an array of dtype int64, not int32"):
        tracker.process(x, x, t.astype(np.int32), p)
    with pytest.raises(TypeError, match="y must be a numpy array of dtype uint16, not a list"):
        tracker.process(x, list(range(10)), t, p)
    with pytest.raises(ValueError, match="x must be 1-D, not 2-D") as caught:
        tracker.process(x.reshape(2, 5), x, t, p)
    assert not isinstance(caught.value, TypeError)  # a shape, not a type
    with pytest.raises(pyfsft.DtypeError, match="x must be an array of dtype uint16"):
        tracker.track(x.astype(np.int32), x, t, p)

    out = tmp_path / "out.raw"
    with pytest.raises(pyfsft.DtypeError, match="structured array .* not an array of float64"):
        pyfsft.write(out, np.zeros((10, 4)))
    floats = np.zeros(10, dtype=[("x", "<f4"), ("y", "<u2"), ("t", "<i8"), ("p", "u1")])
    with pytest.raises(pyfsft.DtypeError, match="'x' must hold integers, not float32"):
        pyfsft.write(out, floats)
    with pytest.raises(pyfsft.DtypeError, match="no 'p' field"):
        pyfsft.write(out, np.zeros(10, dtype=[("x", "<u2"), ("y", "<u2"), ("t", "<i8")]))
    with pytest.raises(pyfsft.DtypeError, match="not a list"):
        pyfsft.write(out, [(1, 2, 3, 1)])
    with pytest.raises(pyfsft.DtypeError, match="p must be an array of dtype uint8, not bool"):
        pyfsft._pyfsft.write_columns(str(out), x, x, t, p.astype(bool), sensor=(1280, 720))
    with pytest.raises(pyfsft.DtypeError, match="x must be an array of dtype uint16, not int64"):
        pyfsft._pyfsft.write_hdf5(str(tmp_path / "o.h5"), t, x, t, p, sensor=(1280, 720))
    assert not out.exists() and not (tmp_path / "o.h5").exists()
    # The layouts in use still go through: bool polarity, signed coordinates of tonic.
    tonic = np.zeros(10, dtype=[("x", "<i2"), ("y", "<i2"), ("t", "<i8"), ("p", "?")])
    tonic["t"] = np.arange(10)
    assert pyfsft.write(out, tonic) == 10
