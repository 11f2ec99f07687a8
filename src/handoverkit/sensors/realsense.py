"""An Intel RealSense camera (D400 series) as a CameraSource: a thin pyrealsense2 wrapper.

Install the optional extra (`pip install handoverkit[realsense]`). Depth is aligned to the
colour stream, so both images share the colour camera's intrinsics. The camera's pose in the
world comes from your extrinsic calibration (`T_world_camera`, optical frame); it defaults to
the identity, i.e. frames in the camera's own frame.

Not exercised by handoverkit's tests or CI (no camera is attached there): only the error for a
missing pyrealsense2 is tested.
"""
from __future__ import annotations

import numpy as np

from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.errors import SensorError
from handoverkit.core.geometry import Pose


class RealSenseSource:
    def __init__(self, *, width_px: int = 640, height_px: int = 480, fps: int = 30, serial: str | None = None,
                 T_world_camera: Pose | None = None, name: str = "realsense", timeout_ms: int = 5000) -> None:
        try:
            import pyrealsense2 as rs
        except ImportError:
            raise SensorError("RealSenseSource needs pyrealsense2, which is not installed; install it with "
                              "`pip install handoverkit[realsense]` (or `pip install pyrealsense2`), or use the "
                              "'sim' or 'recorded' camera source") from None
        self._rs, self.name, self._timeout_ms = rs, name, timeout_ms
        self.T_world_camera = T_world_camera or Pose(position_m=(0.0, 0.0, 0.0))
        config = rs.config()
        if serial is not None:
            config.enable_device(serial)
        config.enable_stream(rs.stream.depth, width_px, height_px, rs.format.z16, fps)
        config.enable_stream(rs.stream.color, width_px, height_px, rs.format.rgb8, fps)
        self._pipeline = rs.pipeline()
        try:
            profile = self._pipeline.start(config)
        except RuntimeError as exc:
            raise SensorError(f"could not start the RealSense camera ({width_px}x{height_px} @ {fps} Hz, "
                              f"serial {serial}): {exc}") from None
        self._depth_scale_m = float(profile.get_device().first_depth_sensor().get_depth_scale())
        self._align = rs.align(rs.stream.color)
        k = profile.get_stream(rs.stream.color).as_video_stream_profile().get_intrinsics()
        self.intrinsics = CameraIntrinsics(width_px=k.width, height_px=k.height, fx_px=k.fx, fy_px=k.fy,
                                           cx_px=k.ppx, cy_px=k.ppy)
        self._running = True

    def read(self) -> RGBDFrame:
        if not self._running:
            raise SensorError(f"RealSense camera {self.name!r} is closed")
        try:
            frames = self._align.process(self._pipeline.wait_for_frames(self._timeout_ms))
        except RuntimeError as exc:
            raise SensorError(f"RealSense camera {self.name!r} gave no frame in {self._timeout_ms} ms: {exc}") from None
        color, depth = frames.get_color_frame(), frames.get_depth_frame()
        if not color or not depth:
            raise SensorError(f"RealSense camera {self.name!r} returned an incomplete frame set")
        rgb = np.asanyarray(color.get_data()).copy()
        depth_m = np.asanyarray(depth.get_data()).astype(np.float32) * np.float32(self._depth_scale_m)
        return RGBDFrame(rgb=rgb, depth_m=depth_m, intrinsics=self.intrinsics, T_world_camera=self.T_world_camera,
                         timestamp_s=frames.get_timestamp() / 1000.0, camera_name=self.name,
                         metadata={"source": "realsense"})

    def close(self) -> None:
        if getattr(self, "_running", False):
            self._pipeline.stop()
            self._running = False

    def __enter__(self) -> RealSenseSource:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["RealSenseSource"]
