"""The report's pictures: its video frames and its per-phase snapshots, rendered from a world.

`ReportPainter` renders them from the world it is handed. `PainterProcess` does the same in a
second process from the states the episode sends it (`SimWorld.physics_state`): the software
rasteriser needs longer for the report's 20 Hz video than the episode needs for its physics and
perception, so on two cores the two run side by side instead of one after the other.
"""
from __future__ import annotations

import multiprocessing
import os
import queue
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from handoverkit.bench.visuals import (
    colorize_depth,
    colorize_entities,
    depth_colorbar,
    depth_range,
    save_png,
    side_by_side,
    titled,
)
from handoverkit.core.errors import HandoverkitError
from handoverkit.sim.scenes import SceneConfig
from handoverkit.sim.world import SimWorld, instance_mask

VIDEO_FPS = 20
SNAPSHOT_NOISE_SEED = 12345  # the snapshots' sensor noise: drawn apart from the world's, which the robot sees


class Painter(Protocol):
    def frame(self, world: SimWorld) -> None: ...
    def snapshot(self, world: SimWorld, tag: str) -> None: ...
    def close(self) -> int: ...
    def abort(self) -> None: ...


CLOSE_UP_DISTANCE_M = 0.5
# headings (deg about z; 90 looks along +y) and elevations (deg, negative: from above) tried, best first on a tie
CLOSE_UP_VIEWS = tuple((az, el) for el in (-25.0, -55.0) for az in (70.0, 110.0, 30.0, 150.0, -30.0, -150.0, -90.0))


def close_up(world: SimWorld, width_px: int, height_px: int) -> np.ndarray:
    """The object (where it truly is: a report's picture) close up, from the view of
    `CLOSE_UP_VIEWS` that sees most of it: the arm, reaching from the robot's base, hides the
    grasp from a fixed scene camera behind it, and from any one fixed side in some phase."""
    at = world.data.xpos[world.object_body].copy()
    seen = [world.visible_object_px(at, distance_m=CLOSE_UP_DISTANCE_M, azimuth_deg=az, elevation_deg=el)
            for az, el in CLOSE_UP_VIEWS]
    az, el = CLOSE_UP_VIEWS[int(np.argmax(seen))]
    return world.render_close_up(at, distance_m=CLOSE_UP_DISTANCE_M, azimuth_deg=az, elevation_deg=el,
                                 width_px=width_px, height_px=height_px)


class ReportPainter:
    """Writes video frames to `video_path` as they come and each snapshot as a PNG under `out/images`."""

    def __init__(self, out: Path, video_path: Path, video_camera: str, snapshot_camera: str) -> None:
        self.out, self.video_path = out, video_path
        self.video_camera, self.snapshot_camera = video_camera, snapshot_camera
        self._rng = np.random.default_rng(SNAPSHOT_NOISE_SEED)
        self._writer: Any = None
        self.frames = 0

    def frame(self, world: SimWorld) -> None:
        if self._writer is None:
            import imageio.v2 as imageio

            self._writer = imageio.get_writer(self.video_path, fps=VIDEO_FPS, codec="libx264", quality=7,
                                              macro_block_size=8)
        self._writer.append_data(world.render_rgb(self.video_camera))
        self.frames += 1

    def snapshot(self, world: SimWorld, tag: str) -> None:
        cam = self.snapshot_camera
        frame, seg = world.render(cam, noise=True, segmentation=True, rng=self._rng)
        near, far = depth_range(frame.depth_m)
        w = frame.rgb.shape[1]
        close = close_up(world, w, frame.rgb.shape[0])
        save_png(self.out / "images" / f"{tag}.png", side_by_side(
            titled(frame.rgb, f"{cam} camera, colour ({tag[3:]})"),
            titled(close, "close-up on the object, from the view that sees most of it (report only)"),
            titled(colorize_depth(frame.depth_m, near, far), "simulated depth with sensor noise", depth_colorbar(w, near, far)),
            titled(colorize_entities(instance_mask(world, seg)), "ground-truth segmentation (for the report only)")))

    def close(self) -> int:
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        return self.frames

    def abort(self) -> None:
        self.close()


def _paint(scene: SceneConfig, seed: int, args: tuple[Path, Path, str, str], plugins: list[str],
           inbox: Any, result: Any, parent: int) -> None:
    """The second process: a copy of the episode's world, set to each state it receives."""
    try:
        from handoverkit.bench.episode import episode_world
        from handoverkit.plugins import load_plugins

        load_plugins(plugins)
        world = episode_world(scene, seed)
        # Without 4x multisampling a frame renders in half the time on software OpenGL (edges are
        # a little jagged); the episode's own cameras keep it, so what its robot sees is unchanged.
        world.model.vis.quality.offsamples = 0
        painter = ReportPainter(*args)
        while True:
            try:
                msg = inbox.get(timeout=2.0)
            except (queue.Empty, EOFError, OSError):
                if os.getppid() != parent:  # the episode's process was killed: nobody waits for pictures
                    painter.close()
                    return
                continue
            if msg is None:
                break
            kind, tag, state = msg
            world.set_physics_state(state)
            painter.frame(world) if kind == "frame" else painter.snapshot(world, tag)
        result.put(("ok", painter.close()))
    except BaseException as e:  # the parent turns it into one line
        result.put(("error", f"{type(e).__name__}: {e}"))


def start_painter(scene: SceneConfig, seed: int, out: Path, video_path: Path, video_camera: str,
                  snapshot_camera: str, apart: bool = True) -> Painter:
    """A painter in a second process, or in this one when `apart` is False or no process can start."""
    if apart:
        try:
            return PainterProcess(scene, seed, out, video_path, video_camera, snapshot_camera)
        except (OSError, RuntimeError, TypeError, AttributeError, ValueError) as e:  # cannot spawn or pickle
            import warnings

            warnings.warn(f"the report's pictures are rendered in this process ({type(e).__name__}: {e})", stacklevel=2)
    return ReportPainter(out, video_path, video_camera, snapshot_camera)


class PainterProcess:
    """A `ReportPainter` in a spawned process (MuJoCo's renderers do not survive a fork)."""

    def __init__(self, scene: SceneConfig, seed: int, out: Path, video_path: Path, video_camera: str,
                 snapshot_camera: str) -> None:
        from handoverkit.plugins import loaded_plugins

        ctx = multiprocessing.get_context("spawn")
        self._inbox, self._result = ctx.Queue(), ctx.Queue()
        self._proc = ctx.Process(target=_paint, name="report-painter", daemon=True,
                                 args=(scene, seed, (out, video_path, video_camera, snapshot_camera),
                                       list(loaded_plugins()), self._inbox, self._result, os.getpid()))
        self._proc.start()

    def frame(self, world: SimWorld) -> None:
        self._inbox.put(("frame", "", world.physics_state()))

    def snapshot(self, world: SimWorld, tag: str) -> None:
        self._inbox.put(("snapshot", tag, world.physics_state()))

    def close(self) -> int:
        """Waits for the last picture; raises if the painter failed or died."""
        self._inbox.put(None)
        try:
            while True:
                try:
                    status, value = self._result.get(timeout=1.0)
                    break
                except queue.Empty:
                    if not self._proc.is_alive():
                        raise HandoverkitError(f"the report's renderer process ended (exit code "
                                               f"{self._proc.exitcode}) before it finished the video") from None
        finally:
            self._proc.join(timeout=10)
            if self._proc.is_alive():
                self._proc.terminate()
        if status != "ok":
            raise HandoverkitError(f"the report's renderer failed: {value}")
        return int(value)

    def abort(self) -> None:
        """After a failed episode: stop without waiting for the pictures."""
        if self._proc.is_alive():
            self._proc.terminate()
        self._proc.join(timeout=10)
