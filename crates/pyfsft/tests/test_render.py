"""``pyfsft.render`` against ``aeuav-cli render`` on a small synthetic scene: the same GIF, PNG
frames (time surface, a span) and Foxglove MCAP, byte for byte, whether the recording, track and
truth come as files or as arrays; and its errors."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

import pyfsft
from conftest import CLI


def _cli(*args: str) -> None:
    subprocess.run([str(CLI), *args], check=True, capture_output=True)


@pytest.fixture(scope="module")
def tracked(scene: Path, tmp_path_factory) -> Path:
    """The CLI's track CSV of the scene at 60 Hz."""
    out = tmp_path_factory.mktemp("track") / "track.csv"
    _cli("track", str(scene), "--init-from", str(scene.with_suffix(".keyframes.csv")), "--hz", "60", "-o", str(out))
    return out


def _gt(scene: Path) -> Path:
    return scene.with_suffix(".gt.csv")


def test_gif_from_files_is_the_clis(scene: Path, tracked: Path, tmp_path: Path) -> None:
    cli, py = tmp_path / "cli.gif", tmp_path / "py.gif"
    _cli("render", str(scene), "--track", str(tracked), "--gt", str(_gt(scene)), "--hz", "30", "-o", str(cli))
    frames = pyfsft.render(scene, py, track=tracked, truth=_gt(scene), hz=30)
    assert frames == 30
    assert py.read_bytes() == cli.read_bytes()


def test_png_frames_from_arrays_are_the_clis(scene: Path, tracked: Path, tmp_path: Path) -> None:
    cli, py = tmp_path / "cli", tmp_path / "py"
    _cli(
        "render", str(scene), "--track", str(tracked), "--gt", str(_gt(scene)), "--hz", "30",
        "--surface-ms", "20", "--from", "0.2", "--to", "0.6", "-o", str(cli),
    )
    table = np.genfromtxt(tracked, delimiter=",", names=True, dtype=None, encoding="utf-8")
    rows = np.column_stack([table[k] for k in ("t_us", "cx", "cy", "w", "h", "confidence")])
    truth = np.loadtxt(_gt(scene), delimiter=",", skiprows=1)
    frames = pyfsft.render(
        pyfsft.read(scene), py, track=(rows, list(table["status"])), truth=truth, hz=30,
        surface_ms=20, start_s=0.2, end_s=0.6,
    )
    names = sorted(p.name for p in cli.iterdir())
    assert frames == len(names) == 12
    assert sorted(p.name for p in py.iterdir()) == names
    for name in names:
        assert (py / name).read_bytes() == (cli / name).read_bytes(), name


def test_foxglove_mcap_is_the_clis(scene: Path, tracked: Path, tmp_path: Path) -> None:
    cli, py = tmp_path / "cli.mcap", tmp_path / "py.mcap"
    _cli("render", str(scene), "--track", str(tracked), "--hz", "30", "--to", "0.3", "-o", str(cli))
    assert pyfsft.render(scene, py, track=tracked, hz=30, end_s=0.3) == 9
    assert py.read_bytes() == cli.read_bytes()


def test_a_box_array_without_statuses_is_drawn_as_tracking(tmp_path: Path) -> None:
    x = np.array([100, 101], dtype=np.uint16)
    y = np.array([50, 50], dtype=np.uint16)
    t = np.array([0, 40_000], dtype=np.int64)
    p = np.array([1, 0], dtype=np.uint8)
    track = np.array([[33_333, 100.5, 50.5, 10.0, 10.0]])
    plain, labelled = tmp_path / "plain", tmp_path / "labelled"
    assert pyfsft.render((x, y, t, p), plain, track=track, hz=30, sensor=(320, 240)) == 2
    rows = np.array([[33_333, 100.5, 50.5, 10.0, 10.0, np.nan]])
    pyfsft.render((x, y, t, p), labelled, track=(rows, ["tracking"]), hz=30, sensor=(320, 240))
    names = sorted(f.name for f in plain.iterdir())
    assert names == ["000000.png", "000001.png"]
    for name in names:
        assert (plain / name).read_bytes() == (labelled / name).read_bytes(), name


def test_bad_inputs_are_errors_that_say_what(scene: Path, tracked: Path, tmp_path: Path) -> None:
    rows = np.array([[33_333, 100.0, 50.0, 10.0, 10.0, 0.5]])
    with pytest.raises(ValueError, match='unknown status "flying"'):
        pyfsft.render(scene, tmp_path / "a.gif", track=(rows, ["flying"]))
    with pytest.raises(ValueError, match="hz must be positive"):
        pyfsft.render(scene, tmp_path / "b.gif", hz=0)
    with pytest.raises(ValueError, match=r"scale must be in \(0, 4\]"):
        pyfsft.render(scene, tmp_path / "c.gif", scale=5)
    with pytest.raises(ValueError, match="no packets in the chosen span"):
        pyfsft.render(scene, tmp_path / "d", start_s=100)
    with pytest.raises(pyfsft.FormatError):
        pyfsft.render(tmp_path / "missing.raw", tmp_path / "e.gif")
    assert not (tmp_path / "a.gif").exists()
