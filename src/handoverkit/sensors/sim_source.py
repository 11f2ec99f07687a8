"""A camera of a running SimWorld as a CameraSource."""
from __future__ import annotations

from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import SensorError
from handoverkit.sim.world import SimWorld


class SimCameraSource:
    """Renders `camera_name` of `world` on every `read()` (the world's current state; stepping the
    physics is the caller's job). With `noise=True` depth carries the camera model's noise. The
    source does not own the world: `close()` only stops further reads."""

    def __init__(self, world: SimWorld, camera_name: str, *, noise: bool = True) -> None:
        world.camera(camera_name)  # unknown names fail now, listing the scene's cameras
        self.world, self.name, self.noise = world, camera_name, noise
        self._closed = False

    def read(self) -> RGBDFrame:
        if self._closed:
            raise SensorError(f"simulated camera {self.name!r} is closed")
        frame, _ = self.world.render(self.name, noise=self.noise)
        return frame

    def close(self) -> None:
        self._closed = True

    def __enter__(self) -> SimCameraSource:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["SimCameraSource"]
