"""RGB-D frames recorded in a folder, as a CameraSource, and the writer that makes such folders.

Format (version 1, also in docs/recorded_format.md). One frame is three files sharing a
six-digit index:

    frame_000000_color.png   8-bit RGB PNG, H x W
    frame_000000_depth.png   16-bit single-channel PNG, H x W, depth along the optical axis in
                             units of `depth_scale_m` metres (default 0.001: millimetres); 0 = no reading
    frame_000000_camera.json {"format": "handoverkit-recorded-frame", "version": 1,
                              "camera_name": "front", "timestamp_s": 0.0, "depth_scale_m": 0.001,
                              "intrinsics": {"width_px", "height_px", "fx_px", "fy_px", "cx_px", "cy_px"},
                              "T_world_camera": {"position_m": [x, y, z], "quat_wxyz": [w, x, y, z]}}

Intrinsics are pinhole, OpenCV convention; `T_world_camera` is the optical frame (z forward,
x right, y down) in the world, quaternion (w, x, y, z). Each frame carries its own JSON so a moving
(wrist) camera records its pose per frame. Frames are read in index order; gaps are allowed.
Depth beyond 65.535 m cannot be stored and is written as 0.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.errors import SensorError
from handoverkit.core.geometry import Pose
from handoverkit.core.jsonfile import read_format_json

FORMAT_NAME = "handoverkit-recorded-frame"
FORMAT_VERSION = 1
DEPTH_SCALE_M = 0.001  # one depth unit = 1 mm
_INTRINSIC_KEYS = ("width_px", "height_px", "fx_px", "fy_px", "cx_px", "cy_px")
_JSON_RE = re.compile(r"^frame_(\d{6})_camera\.json$")


def frame_paths(folder: Path | str, index: int) -> tuple[Path, Path, Path]:
    """Colour, depth and camera-JSON paths of frame `index` in `folder`."""
    stem = Path(folder) / f"frame_{index:06d}"
    return Path(f"{stem}_color.png"), Path(f"{stem}_depth.png"), Path(f"{stem}_camera.json")


def write_recorded_frame(folder: Path | str, frame: RGBDFrame, index: int) -> tuple[Path, Path, Path]:
    """Write `frame` as frame `index` of `folder` (created if needed); returns the three paths."""
    import cv2

    if not (isinstance(index, int) and 0 <= index <= 999_999):
        raise SensorError(f"frame index must be an integer in [0, 999999], got {index!r}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    color_path, depth_path, json_path = frame_paths(folder, index)
    depth_units = np.round(np.nan_to_num(frame.depth_m, nan=0.0, posinf=0.0) / DEPTH_SCALE_M)
    depth_units[(depth_units < 0) | (depth_units > 65535)] = 0
    if not cv2.imwrite(str(color_path), np.ascontiguousarray(frame.rgb[..., ::-1])):
        raise SensorError(f"could not write {color_path}")
    if not cv2.imwrite(str(depth_path), depth_units.astype(np.uint16)):
        raise SensorError(f"could not write {depth_path}")
    k = frame.intrinsics
    meta = {"format": FORMAT_NAME, "version": FORMAT_VERSION, "camera_name": frame.camera_name,
            "timestamp_s": float(frame.timestamp_s), "depth_scale_m": DEPTH_SCALE_M,
            "intrinsics": {key: getattr(k, key) for key in _INTRINSIC_KEYS},
            "T_world_camera": {"position_m": list(frame.T_world_camera.position_m),
                               "quat_wxyz": list(frame.T_world_camera.quat_wxyz)}}
    json_path.write_text(json.dumps(meta, indent=2))
    return color_path, depth_path, json_path


def _load_json(path: Path) -> dict:
    meta = read_format_json(path, FORMAT_NAME, SensorError, what="camera file")
    if meta.get("version") != FORMAT_VERSION:
        raise SensorError(f"{path}: format version {meta.get('version')!r} is not supported; accepted: {FORMAT_VERSION}")
    return meta


def _parse_camera(meta: dict, path: Path) -> tuple[CameraIntrinsics, Pose, float, float, str]:
    """Intrinsics, pose, depth scale, time stamp and camera name, each field checked by name."""
    def number(value: object) -> bool:
        return isinstance(value, int | float) and not isinstance(value, bool)

    k, T = meta.get("intrinsics"), meta.get("T_world_camera")
    if not isinstance(k, dict) or not all(number(k.get(key)) for key in _INTRINSIC_KEYS):
        raise SensorError(f"{path}: intrinsics must hold the numbers {', '.join(_INTRINSIC_KEYS)}, "
                          f"got {k!r}"[:300])
    if not (isinstance(T, dict) and isinstance(T.get("position_m"), list) and isinstance(T.get("quat_wxyz"), list)):
        raise SensorError(f"{path}: T_world_camera must hold position_m (3 numbers) and quat_wxyz (4), got {T!r}"[:300])
    try:
        intr = CameraIntrinsics(width_px=int(k["width_px"]), height_px=int(k["height_px"]),
                                **{key: float(k[key]) for key in _INTRINSIC_KEYS[2:]})
        pose = Pose(position_m=tuple(T["position_m"]), quat_wxyz=tuple(T["quat_wxyz"]))
    except SensorError as exc:
        raise SensorError(f"{path}: intrinsics: {exc}") from None
    except (TypeError, ValueError, OverflowError) as exc:  # Pose: not 3 (4) finite numbers; int(): NaN or inf
        raise SensorError(f"{path}: intrinsics or T_world_camera: {exc}"[:300]) from None
    scale, stamp, name = (meta.get("depth_scale_m", DEPTH_SCALE_M), meta.get("timestamp_s", 0.0),
                          meta.get("camera_name", "camera"))
    if not (number(scale) and np.isfinite(scale) and scale > 0):
        raise SensorError(f"{path}: depth_scale_m must be a positive number of metres per depth unit, got {scale!r}")
    if not (number(stamp) and np.isfinite(stamp)):
        raise SensorError(f"{path}: timestamp_s must be a finite number of seconds, got {stamp!r}")
    if not isinstance(name, str):
        raise SensorError(f"{path}: camera_name must be a string, got {name!r}")
    return intr, pose, float(scale), float(stamp), name


def _read_image(path: Path, *, depth: bool) -> np.ndarray:
    import cv2

    if not path.is_file():
        raise SensorError(f"missing image {path}")
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise SensorError(f"{path} is not a readable PNG image (corrupt or truncated)")
    if depth:
        if img.ndim != 2 or img.dtype != np.uint16:
            raise SensorError(f"{path} must be a single-channel 16-bit PNG, got shape {img.shape} {img.dtype}")
        return img
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise SensorError(f"{path} must be an 8-bit RGB PNG, got shape {img.shape} {img.dtype}")
    return np.ascontiguousarray(img[..., ::-1])  # OpenCV reads BGR


def recorded_indices(folder: Path | str) -> list[int]:
    """The frame indices present in a recorded folder, in order; SensorError if there are none."""
    folder = Path(folder)
    if not folder.is_dir():
        raise SensorError(f"recorded folder {folder} does not exist")
    indices = sorted(int(m.group(1)) for p in folder.iterdir() if (m := _JSON_RE.match(p.name)))
    if not indices:
        raise SensorError(f"{folder} holds no recorded frames: a frame is frame_NNNNNN_color.png, "
                          "frame_NNNNNN_depth.png and frame_NNNNNN_camera.json (docs/recorded_format.md)")
    return indices


def _listing(indices: list[int]) -> str:
    shown = ", ".join(map(str, indices[:8]))
    return f"{shown}{', ...' if len(indices) > 8 else ''} ({len(indices)} frame{'s' if len(indices) != 1 else ''})"


# Depth units of common RGB-D cameras: millimetres (RealSense D4xx, Kinect, Azure Kinect, the
# default), tenths of a millimetre, quarter millimetres (RealSense L515), metres (float exports).
_SCALES = (0.001, 0.0001, 0.00025, 0.000125, 0.01, 1.0)


def _check_depth_scale(depth_raw: np.ndarray, scale: float, json_path: Path) -> None:
    """A depth image whose median reading is not 0.1-10 m away was read with the wrong unit."""
    valid = depth_raw[depth_raw > 0]
    if valid.size < max(50, depth_raw.size // 100):
        return  # (almost) no depth: nothing to judge by; perception reports the missing depth itself
    units = float(np.median(valid))
    median = units * scale
    if 0.1 <= median <= 10.0:
        return
    fits = [c for c in _SCALES if 0.1 <= units * c <= 10.0]
    best = min(fits, key=lambda c: abs(np.log(units * c))) if fits else None  # nearest to 1 m
    hint = f"; depth_scale_m {best} would put it at {units * best:.2f} m" if best is not None else ""
    raise SensorError(f"{json_path}: with depth_scale_m {scale} the median depth is {median:.3g} m, outside the "
                      f"0.1-10 m an RGB-D camera sees{hint} (depth_scale_m is metres per depth unit; "
                      f"left out it is {DEPTH_SCALE_M}, millimetres)")


def read_recorded_frame(folder: Path | str, index: int | None = None) -> RGBDFrame:
    """Frame `index` (default: the first present) of a recorded folder; SensorError if the folder
    is missing or empty, the frame is not there (the error lists the frames present), or a file is
    missing, corrupt or inconsistent."""
    indices = recorded_indices(folder)
    if index is None:
        index = indices[0]
    if index not in indices:
        raise SensorError(f"frame {index} is not in {folder}; it holds frames {_listing(indices)}")
    color_path, depth_path, json_path = frame_paths(folder, index)
    meta = _load_json(json_path)
    intr, pose, scale, stamp, name = _parse_camera(meta, json_path)
    rgb = _read_image(color_path, depth=False)
    depth = _read_image(depth_path, depth=True)
    if rgb.shape[:2] != depth.shape:
        raise SensorError(f"frame {index}: colour is {rgb.shape[1]}x{rgb.shape[0]} but depth is {depth.shape[1]}x"
                          f"{depth.shape[0]} ({color_path.name}, {depth_path.name}); they must be registered at the same size")
    if rgb.shape[:2] != (intr.height_px, intr.width_px):
        raise SensorError(f"frame {index}: images are {rgb.shape[1]}x{rgb.shape[0]} but the intrinsics in "
                          f"{json_path.name} are for {intr.width_px}x{intr.height_px}")
    _check_depth_scale(depth, scale, json_path)
    return RGBDFrame(rgb=rgb, depth_m=depth.astype(np.float32) * np.float32(scale), intrinsics=intr,
                     T_world_camera=pose, timestamp_s=stamp, camera_name=name,
                     metadata={"source": "recorded", "folder": str(folder), "index": index})


class RecordedFolderSource:
    """Replays a recorded folder in index order. `loop=True` starts over at the end; otherwise a
    read past the last frame raises SensorError."""

    def __init__(self, folder: Path | str, *, loop: bool = False) -> None:
        self.folder = Path(folder)
        self.indices = recorded_indices(self.folder)
        self.loop, self._next, self._closed = loop, 0, False
        self.name = self.folder.name

    def __len__(self) -> int:
        return len(self.indices)

    def read(self) -> RGBDFrame:
        if self._closed:
            raise SensorError(f"recorded source {self.folder} is closed")
        if self._next >= len(self.indices):
            if not self.loop:
                raise SensorError(f"recorded source {self.folder} has no more frames ({len(self.indices)} read)")
            self._next = 0
        index = self.indices[self._next]
        self._next += 1
        return read_recorded_frame(self.folder, index)

    def close(self) -> None:
        self._closed = True

    def __enter__(self) -> RecordedFolderSource:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["DEPTH_SCALE_M", "RecordedFolderSource", "frame_paths", "read_recorded_frame", "recorded_indices",
           "write_recorded_frame"]
