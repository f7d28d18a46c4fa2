from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple, Union, final, overload

import numpy as np
import numpy.typing as npt
from typing_extensions import TypeAlias

_Columns: TypeAlias = Tuple[
    npt.NDArray[np.uint16],
    npt.NDArray[np.uint16],
    npt.NDArray[np.int64],
    npt.NDArray[np.uint8],
]

__all__ = [
    "__version__",
    "EVK4_HD",
    "STATUSES",
    "PyfsftError",
    "FormatError",
    "ReadError",
    "MissingFileError",
    "ConfigError",
    "AnnotationError",
    "DtypeError",
    "Annotation",
    "annotate_fit",
    "annotate_linear",
    "read_keyframes",
    "Scores",
    "eval_scores",
    "eval_write_report",
    "render_video",
    "TrackerConfig",
    "ConfigSection",
    "Estimate",
    "Tracker",
    "PacketReader",
    "read_columns",
    "read_events",
    "info_json",
    "write_columns",
    "read_track",
    "read_hdf5",
    "write_hdf5",
    "scharr",
    "canny",
    "skeletonize",
]
__version__: str
EVK4_HD: Tuple[int, int]
STATUSES: List[str]

class PyfsftError(Exception): ...
class FormatError(PyfsftError, ValueError): ...
class ReadError(FormatError, OSError): ...
class MissingFileError(ReadError, FileNotFoundError): ...
class ConfigError(PyfsftError, ValueError): ...
class AnnotationError(PyfsftError, ValueError): ...
class DtypeError(PyfsftError, TypeError): ...

_Times: TypeAlias = Union[int, npt.ArrayLike]

@final
class Annotation:
    @overload
    def __call__(self, t_us: int) -> npt.NDArray[np.float64]: ...
    @overload
    def __call__(self, t_us: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def derivative(self, t_us: _Times, order: int = 1) -> npt.NDArray[np.float64]: ...
    @overload
    def labels(self, events: np.ndarray, /) -> npt.NDArray[np.uint8]: ...
    @overload
    def labels(
        self,
        x: npt.NDArray[np.uint16],
        y: npt.NDArray[np.uint16],
        t: npt.NDArray[np.int64],
        /,
    ) -> npt.NDArray[np.uint8]: ...
    def frames(self, hz: float) -> Tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]: ...
    @property
    def span_us(self) -> Tuple[int, int]: ...
    @property
    def method(self) -> str: ...
    @property
    def control_points(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def breakpoints_s(self) -> Optional[npt.NDArray[np.float64]]: ...

def annotate_fit(
    keyframes_array: npt.NDArray[np.float64],
    weights: Optional[npt.NDArray[np.float64]] = None,
    lam: float = 0.001,
    knots: str = "keyframes",
    knot_spacing_s: Optional[float] = None,
    clamp: bool = False,
) -> Annotation: ...
def annotate_linear(keyframes_array: npt.NDArray[np.float64], clamp: bool = False) -> Annotation: ...
def read_keyframes(
    path: str,
    layout: str = "csv",
    corner: bool = False,
    columns: str = "frame,x,y,w,h",
    fps: float = 15.0,
    origin_us: int = 0,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...

@final
class TrackerConfig:
    def __new__(cls, variant: str = "full") -> "TrackerConfig": ...
    @staticmethod
    def from_dict(values: dict) -> "TrackerConfig": ...
    @staticmethod
    def from_json(text: str) -> "TrackerConfig": ...
    @staticmethod
    def from_toml(text: str) -> "TrackerConfig": ...
    def to_dict(self) -> dict: ...
    def to_toml(self) -> str: ...
    @property
    def kalman(self) -> ConfigSection: ...
    @property
    def fast_path(self) -> ConfigSection: ...
    @property
    def slow_path(self) -> ConfigSection: ...
    @property
    def ego_motion(self) -> ConfigSection: ...
    @property
    def evidence(self) -> ConfigSection: ...
    @property
    def speed(self) -> ConfigSection: ...
    @property
    def identity(self) -> ConfigSection: ...
    @property
    def ablation(self) -> ConfigSection: ...

@final
class ConfigSection:
    def __getattribute__(self, name: str, /) -> Any: ...
    def __setattr__(self, name: str, value: Any, /) -> None: ...

@final
class Estimate:
    @property
    def t_us(self) -> int: ...
    @property
    def box(self) -> Tuple[float, float, float, float]: ...
    @property
    def velocity(self) -> Tuple[float, float]: ...
    @property
    def confidence(self) -> float: ...
    @property
    def status(self) -> str: ...

@final
class Tracker:
    def __new__(
        cls,
        config: Optional[TrackerConfig] = None,
        *,
        sensor: Tuple[int, int] = ...,
        init_box: Tuple[float, float, float, float],
    ) -> "Tracker": ...
    def process(
        self,
        x: npt.NDArray[np.uint16],
        y: npt.NDArray[np.uint16],
        t: npt.NDArray[np.int64],
        p: npt.ArrayLike,
        *,
        start_us: Optional[int] = None,
        end_us: Optional[int] = None,
    ) -> Estimate: ...
    def track(
        self,
        *events: npt.ArrayLike,
        hz: float = 120.0,
        imu: Optional[Tuple[npt.NDArray[np.int64], npt.NDArray[np.float32]]] = None,
    ) -> Tuple[npt.NDArray[np.float64], List[str]]: ...
    def reset(self, init_box: Tuple[float, float, float, float]) -> None: ...
    def set_imu(
        self,
        *,
        focal_px: Optional[float] = None,
        camera_from_imu: Optional[Sequence[Sequence[float]]] = None,
        time_offset_us: int = 0,
    ) -> None: ...
    def push_imu(
        self, t: npt.NDArray[np.int64], gyro: npt.NDArray[np.float32]
    ) -> None: ...
    @property
    def core_seconds(self) -> float: ...
    @property
    def config(self) -> TrackerConfig: ...

@final
class PacketReader:
    def __new__(
        cls,
        path: str,
        *,
        hz: Optional[float] = None,
        n_events: Optional[int] = None,
        format: Optional[str] = None,
        geometry: Optional[Tuple[int, int]] = None,
        topic: Optional[str] = None,
    ) -> "PacketReader": ...
    def __iter__(self) -> Iterator[Tuple[_Columns, int, int]]: ...
    def __next__(self) -> Tuple[_Columns, int, int]: ...

def read_columns(
    path: str,
    *,
    format: Optional[str] = None,
    geometry: Optional[Tuple[int, int]] = None,
    topic: Optional[str] = None,
) -> Tuple[_Columns, Optional[Tuple[int, int]]]: ...
def read_events(
    path: str,
    *,
    format: Optional[str] = None,
    geometry: Optional[Tuple[int, int]] = None,
    topic: Optional[str] = None,
) -> Tuple[
    _Columns,
    Optional[Tuple[int, int]],
    Tuple[npt.NDArray[np.int64], npt.NDArray[np.uint8], npt.NDArray[np.uint8]],
]: ...
def info_json(
    path: str,
    *,
    format: Optional[str] = None,
    geometry: Optional[Tuple[int, int]] = None,
    topic: Optional[str] = None,
) -> str: ...
def write_columns(
    path: str,
    x: npt.NDArray[np.uint16],
    y: npt.NDArray[np.uint16],
    t: npt.NDArray[np.int64],
    p: npt.NDArray[np.uint8],
    *,
    sensor: Tuple[int, int],
    format: Optional[str] = None,
) -> int: ...
def read_track(
    path: str,
) -> Tuple[npt.NDArray[np.int64], npt.NDArray[np.float64], npt.NDArray[np.float64], List[str]]: ...
def read_hdf5(
    path: str,
    *,
    layout: Optional[str] = None,
    geometry: Optional[Tuple[int, int]] = None,
) -> Tuple[_Columns, Optional[Tuple[int, int]], Optional[npt.NDArray[np.uint8]]]: ...
def write_hdf5(
    path: str,
    x: npt.NDArray[np.uint16],
    y: npt.NDArray[np.uint16],
    t: npt.NDArray[np.int64],
    p: npt.NDArray[np.uint8],
    *,
    sensor: Tuple[int, int],
    compression: str = "ecf",
    labels: Optional[npt.NDArray[np.uint8]] = None,
    attributes: Optional[List[Tuple[str, str]]] = None,
) -> int: ...
def scharr(image: npt.NDArray[np.float32]) -> Tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]: ...
def canny(image: npt.NDArray[np.float32], low: float, high: float) -> npt.NDArray[np.uint8]: ...
def skeletonize(mask: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]: ...

@final
class Scores:
    @property
    def success_curve(self) -> npt.NDArray[np.float64]: ...
    @property
    def precision_curve(self) -> npt.NDArray[np.float64]: ...
    @property
    def norm_precision_curve(self) -> npt.NDArray[np.float64]: ...
    @property
    def success_auc(self) -> float: ...
    @property
    def precision_20(self) -> float: ...
    @property
    def norm_precision_02(self) -> float: ...
    @property
    def norm_precision_auc(self) -> float: ...
    @property
    def success_rate_50(self) -> float: ...
    @property
    def mean_iou(self) -> float: ...
    @property
    def frames(self) -> int: ...
    @property
    def matched(self) -> int: ...

def eval_scores(
    pred: npt.NDArray[np.float64],
    gt: Union[npt.NDArray[np.float64], Annotation],
    *,
    hz: Optional[float] = None,
    pred_t_us: Optional[npt.NDArray[np.int64]] = None,
    gt_t_us: Optional[npt.NDArray[np.int64]] = None,
    compat: str = "aeuav",
    box_format: str = "cxcywh",
    latency_aware: bool = False,
    latency_us: Optional[npt.NDArray[np.float64]] = None,
    default_latency_us: float = 0.0,
    tolerance_us: Optional[int] = None,
) -> Scores: ...
def eval_write_report(
    results: Dict[str, Dict[str, Scores]],
    out_dir: str,
    *,
    hz: float,
    compat: str = "aeuav",
    attributes: Optional[Dict[str, List[str]]] = None,
    test_fps: Optional[Dict[str, float]] = None,
) -> None: ...

def render_video(
    output: str,
    events: Union[str, _Columns],
    *,
    track: Optional[
        Tuple[npt.NDArray[np.int64], npt.NDArray[np.float64], npt.NDArray[np.float64], List[str]]
    ] = None,
    truth: Optional[Union[str, Tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]]] = None,
    hz: float = 60.0,
    scale: Optional[float] = None,
    surface_ms: Optional[float] = None,
    start_s: float = 0.0,
    end_s: Optional[float] = None,
    sensor: Optional[Tuple[int, int]] = None,
    format: Optional[str] = None,
    topic: Optional[str] = None,
) -> int: ...
