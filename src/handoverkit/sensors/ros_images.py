"""ROS camera messages as handoverkit's arrays: `sensor_msgs/Image` and `CompressedImage` to RGB
(uint8) or depth (float32 metres, 0 = no reading), `CameraInfo` to `CameraIntrinsics`.

Encodings read (what RGB-D drivers publish): colour rgb8, bgr8, rgba8, bgra8 and mono8 (grey,
repeated to three channels); depth 16UC1 / mono16 in millimetres (REP 118) and 32FC1 in metres;
compressed jpeg and png (image_transport's `compressed`, colour) and image_transport's
`compressedDepth` (png; 16UC1, or 32FC1 quantised as inverse depth). A depth reading that is NaN,
infinite, negative or zero reads 0, handoverkit's "no reading". Rows may be padded (`step`) and
multi-byte encodings big-endian (`is_bigendian`), as the message allows.

The intrinsics are the pinhole K of CameraInfo (the rectified P is not used: drivers publish the
raw image with K); distortion is not undone, as RGB-D cameras publish images with little.
"""
from __future__ import annotations

import re
import struct
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import CameraIntrinsics
from handoverkit.core.errors import SensorError

IMAGE_TYPE = "sensor_msgs/msg/Image"
COMPRESSED_TYPE = "sensor_msgs/msg/CompressedImage"
CAMERA_INFO_TYPE = "sensor_msgs/msg/CameraInfo"
IMAGE_TYPES = (IMAGE_TYPE, COMPRESSED_TYPE)

_COLOR = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1}  # channels of uint8
_DEPTH = {"16UC1": ("u2", 0.001), "mono16": ("u2", 0.001), "32FC1": ("f4", 1.0)}  # dtype, metres per unit
COLOR_ENCODINGS = tuple(_COLOR)
DEPTH_ENCODINGS = tuple(_DEPTH)
COMPRESSED_FORMATS = ("jpeg", "png", "compressedDepth png")
_PNG = b"\x89PNG\r\n\x1a\n"


def _rows(msg: Any, topic: str, bytes_per_px: int) -> NDArray[np.uint8]:
    """The image bytes as H x (W * bytes_per_px), row padding dropped; SensorError if they do not fit."""
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    data = np.frombuffer(memoryview(msg.data), dtype=np.uint8) if not isinstance(msg.data, np.ndarray) else msg.data
    if h <= 0 or w <= 0:
        raise SensorError(f"{topic}: an image of {w}x{h} pixels has nothing to read")
    if step < w * bytes_per_px or data.size < h * step:
        raise SensorError(f"{topic}: a {w}x{h} {msg.encoding} image needs rows of {w * bytes_per_px} bytes; "
                          f"the message has step {step} and {data.size} bytes")
    return data[: h * step].reshape(h, step)[:, : w * bytes_per_px]


def _check_encoding(topic: str, encoding: str, accepted: dict[str, Any], kind: str, other: dict[str, Any],
                    other_kind: str) -> None:
    if encoding in accepted:
        return
    hint = f" ({encoding} is a {other_kind} encoding: give this topic as the camera's {other_kind})" if encoding in other else ""
    raise SensorError(f"{topic}: unknown {kind} image encoding {encoding!r}{hint}; accepted: {', '.join(accepted)}")


def color_from_image(msg: Any, topic: str) -> NDArray[np.uint8]:
    """An Image message's pixels as H x W x 3 RGB."""
    enc = str(msg.encoding)
    _check_encoding(topic, enc, _COLOR, "colour", _DEPTH, "depth")
    c = _COLOR[enc]
    img = _rows(msg, topic, c).reshape(int(msg.height), int(msg.width), c)
    if c == 1:
        return np.ascontiguousarray(np.repeat(img, 3, axis=2))
    rgb = img[..., :3] if enc.startswith("rgb") else img[..., 2::-1]
    return np.ascontiguousarray(rgb)


def clean_depth(depth_m: NDArray[Any]) -> NDArray[np.float32]:
    """Depth in metres with every non-reading (NaN, inf, <= 0) set to 0."""
    d = np.asarray(depth_m, dtype=np.float32)
    return np.where(np.isfinite(d) & (d > 0), d, np.float32(0.0)).astype(np.float32)


def depth_from_image(msg: Any, topic: str) -> NDArray[np.float32]:
    """An Image message's depth in metres, 0 where there is no reading."""
    enc = str(msg.encoding)
    _check_encoding(topic, enc, _DEPTH, "depth", _COLOR, "colour")
    kind, scale = _DEPTH[enc]
    dtype = np.dtype(kind).newbyteorder(">" if msg.is_bigendian else "<")
    raw = np.ascontiguousarray(_rows(msg, topic, dtype.itemsize)).view(dtype).reshape(int(msg.height), int(msg.width))
    return clean_depth(raw.astype(np.float32) * np.float32(scale))


def _decode(data: bytes, topic: str, fmt: str, flags: int) -> NDArray[Any]:
    import cv2

    img = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), flags) if len(data) else None
    if img is None:
        raise SensorError(f"{topic}: a CompressedImage of format {fmt!r} and {len(data)} bytes does not decode")
    return img


def _compression(fmt: str) -> str:
    """'jpeg', 'png' or 'compressedDepth' from a CompressedImage format ('rgb8; jpeg compressed bgr8', 'png', ...)."""
    f = fmt.lower()
    if "compresseddepth" in f:
        return "compressedDepth"
    for name, words in (("jpeg", ("jpeg", "jpg")), ("png", ("png",))):
        if any(w in f for w in words):
            return name
    return ""


def color_from_compressed(msg: Any, topic: str) -> NDArray[np.uint8]:
    """A CompressedImage (jpeg or png) as H x W x 3 RGB."""
    import cv2

    fmt = str(msg.format)
    kind = _compression(fmt)
    if kind not in ("jpeg", "png"):
        hint = " (compressedDepth is a depth format: give this topic as the camera's depth)" if kind else ""
        raise SensorError(f"{topic}: unknown colour image format {fmt!r}{hint}; accepted: jpeg, png")
    img = _decode(bytes(msg.data), topic, fmt, cv2.IMREAD_COLOR)
    # OpenCV decodes to BGR; image_transport writes what it encoded after "compressed" ("... compressed rgb8")
    layout = re.search(r"compressed\s+(\w+)", fmt)
    if layout and layout.group(1).startswith("rgb"):
        return np.ascontiguousarray(img)
    return np.ascontiguousarray(img[..., ::-1])


def depth_from_compressed(msg: Any, topic: str) -> NDArray[np.float32]:
    """A CompressedImage of depth: image_transport's compressedDepth (12-byte header, then png) or a
    16-bit png of millimetres."""
    import cv2

    fmt, data = str(msg.format), bytes(msg.data)
    kind = _compression(fmt)
    if kind not in ("compressedDepth", "png"):
        raise SensorError(f"{topic}: unknown depth image format {fmt!r}; accepted: {', '.join(COMPRESSED_FORMATS[1:])} "
                          "(16-bit, millimetres, or 32FC1 compressedDepth)")
    start = data.find(_PNG, 0, 64)  # after compressedDepth's header (format, two quantisation floats)
    if start < 0:
        raise SensorError(f"{topic}: a depth CompressedImage of format {fmt!r} holds no png image")
    img = _decode(data[start:], topic, fmt, cv2.IMREAD_UNCHANGED)
    if img.ndim != 2 or img.dtype != np.uint16:
        raise SensorError(f"{topic}: a depth png must be single-channel 16-bit, got shape {img.shape} {img.dtype}")
    if fmt.startswith("32FC1"):  # inverse depth, quantised: d = a / (v - b), 0 = no reading
        if start < 12:
            raise SensorError(f"{topic}: a 32FC1 compressedDepth image lacks its 12-byte quantisation header")
        a, b = struct.unpack("<ff", data[start - 8:start])
        v = img.astype(np.float32)
        with np.errstate(divide="ignore", invalid="ignore"):
            return clean_depth(np.where(v > 0, a / (v - b), 0.0))
    return clean_depth(img.astype(np.float32) * np.float32(0.001))


def color_from_msg(msg: Any, msgtype: str, topic: str) -> NDArray[np.uint8]:
    return color_from_compressed(msg, topic) if msgtype == COMPRESSED_TYPE else color_from_image(msg, topic)


def depth_from_msg(msg: Any, msgtype: str, topic: str) -> NDArray[np.float32]:
    return depth_from_compressed(msg, topic) if msgtype == COMPRESSED_TYPE else depth_from_image(msg, topic)


def intrinsics_from_info(msg: Any, topic: str, image_size: tuple[int, int]) -> CameraIntrinsics:
    """The pinhole intrinsics of a CameraInfo, for an image of `image_size` (width, height).

    An image of another size than the calibration but the same aspect (a driver's lower
    resolution stream) gets the intrinsics scaled to it; another aspect is an error."""
    k = np.asarray(msg.k if hasattr(msg, "k") else msg.K, dtype=float).ravel()  # ROS 1 names it K
    w, h = image_size
    if k.size != 9 or not np.isfinite(k).all() or k[0] <= 0 or k[4] <= 0:
        raise SensorError(f"{topic}: the camera info holds no calibration (K = {k.round(3).tolist()}; fx and fy "
                          "must be positive): calibrate the camera, or give another camera info topic with info=")
    cw, ch = int(msg.width) or w, int(msg.height) or h
    sx, sy = w / cw, h / ch
    if abs(sx - sy) > 0.01 * max(sx, sy):
        raise SensorError(f"{topic}: the camera info is for {cw}x{ch} images, the image is {w}x{h} (another aspect); "
                          "give the camera info of this image stream")
    try:
        return CameraIntrinsics(width_px=w, height_px=h, fx_px=k[0] * sx, fy_px=k[4] * sy,
                                cx_px=(k[2] + 0.5) * sx - 0.5, cy_px=(k[5] + 0.5) * sy - 0.5)
    except SensorError as exc:
        raise SensorError(f"{topic}: {exc}") from None


__all__ = ["CAMERA_INFO_TYPE", "COLOR_ENCODINGS", "COMPRESSED_FORMATS", "COMPRESSED_TYPE", "DEPTH_ENCODINGS",
           "IMAGE_TYPE", "IMAGE_TYPES", "clean_depth", "color_from_compressed", "color_from_image", "color_from_msg",
           "depth_from_compressed", "depth_from_image", "depth_from_msg", "intrinsics_from_info"]
