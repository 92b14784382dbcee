"""Type stubs of mocapseg (see the module docstring of mocapseg/__init__.py)."""

import os
import pathlib
from typing import Any, Dict, Iterable, List, Literal, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, "os.PathLike[str]"]

class MocapsegError(ValueError): ...
class UsageError(MocapsegError): ...
class MocapsegOSError(MocapsegError, OSError): ...
class MocapsegWarning(UserWarning): ...

class Take:
    """A capture read into mocapseg's model: metres, +Y up, frame f at f / rate seconds."""

    @property
    def path(self) -> pathlib.Path: ...
    @property
    def format(self) -> Literal["bvh", "c3d", "trc", "acclaim"]: ...
    @property
    def rate(self) -> float: ...
    @property
    def frames(self) -> int: ...
    @property
    def first_frame(self) -> int: ...
    @property
    def duration(self) -> float: ...
    @property
    def source(self) -> Dict[str, Any]: ...
    @property
    def warnings(self) -> List[str]: ...
    @property
    def events(self) -> List[Dict[str, Any]]: ...
    @property
    def marker_labels(self) -> List[str]: ...
    @property
    def positions(self) -> Optional[npt.NDArray[np.float32]]: ...  # (frames, markers, 3) m, NaN gaps
    @property
    def valid(self) -> Optional[npt.NDArray[np.bool_]]: ...
    @property
    def residuals(self) -> Optional[npt.NDArray[np.float32]]: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def parents(self) -> Optional[npt.NDArray[np.int64]]: ...
    @property
    def offsets(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def translations(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def rotations(self) -> Optional[npt.NDArray[np.float64]]: ...  # (frames, joints, 4): x, y, z, w
    def joint_positions(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def analog(self) -> Optional[Dict[str, Any]]: ...

def read(
    path: PathLike,
    *,
    bvh_unit: Optional[Union[str, float]] = None,
    asf: Optional[PathLike] = None,
    up: Optional[Literal["y", "z"]] = None,
    scale: Optional[float] = None,
    fps: Optional[float] = None,
    ignore_residual: bool = False,
    take: Optional[str] = None,
    gait_events: bool = False,
) -> Take: ...
def segment(
    take_or_path: Union[Take, PathLike],
    *,
    model: Optional[Literal["newton", "linear", "l2", "poly", "newton-direct"]] = None,
    degree: Optional[int] = None,
    segments: Optional[int] = None,
    max_error: Optional[float] = None,
    max_error_linf: Optional[float] = None,
    penalty: Optional[float] = None,
    bodies: Optional[str] = None,
    body: Optional[Union[str, Sequence[str]]] = None,
    exclude_body: Optional[Union[str, Sequence[str]]] = None,
    strict: bool = False,
    min_len: Optional[int] = None,
    max_len: Optional[int] = None,
    episodes: bool = False,
    quant_step: Optional[Union[float, Sequence[float]]] = None,
    codebook: Optional[int] = None,
    window: Optional[int] = None,
    threshold: Optional[int] = None,
    whole_body: Optional[Literal["consensus", "tuples"]] = None,
    rate: Optional[float] = None,
    bvh_unit: Optional[Union[str, float]] = None,
    asf: Optional[PathLike] = None,
    up: Optional[Literal["y", "z"]] = None,
    scale: Optional[float] = None,
    fps: Optional[float] = None,
    ignore_residual: bool = False,
    take: Optional[str] = None,
    gait_events: bool = False,
    fill_gaps: bool = False,
    max_gap: Optional[float] = None,
    key_error: Optional[float] = None,
) -> Dict[str, Any]: ...
def convert(
    src: Union[Take, PathLike],
    dst: PathLike,
    *,
    model: Optional[Literal["newton", "linear", "newton-direct"]] = None,
    degree: Optional[int] = None,
    segments: Optional[int] = None,
    max_error: Optional[float] = None,
    max_error_linf: Optional[float] = None,
    penalty: Optional[float] = None,
    bodies: Optional[str] = None,
    body: Optional[Union[str, Sequence[str]]] = None,
    exclude_body: Optional[Union[str, Sequence[str]]] = None,
    strict: bool = False,
    min_len: Optional[int] = None,
    max_len: Optional[int] = None,
    episodes: bool = False,
    quant_step: Optional[Union[float, Sequence[float]]] = None,
    codebook: Optional[int] = None,
    window: Optional[int] = None,
    threshold: Optional[int] = None,
    whole_body: Optional[Literal["consensus", "tuples"]] = None,
    rate: Optional[float] = None,
    bvh_unit: Optional[Union[str, float]] = None,
    asf: Optional[PathLike] = None,
    up: Optional[Literal["y", "z"]] = None,
    scale: Optional[float] = None,
    fps: Optional[float] = None,
    ignore_residual: bool = False,
    take: Optional[str] = None,
    gait_events: bool = False,
    fill_gaps: bool = False,
    max_gap: Optional[float] = None,
    key_error: Optional[float] = None,
) -> None: ...
def shard(paths: Iterable[PathLike], index: int, count: int) -> List[str]: ...
