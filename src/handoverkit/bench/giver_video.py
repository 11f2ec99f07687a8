"""A video of the simulated giver making an offer, as a webcam on the robot's side would film a
person: to try `handoverkit giver from-video` without a camera, and to test it against the motion
the video was made from (the simulator's ground truth)."""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any, cast

import numpy as np

from handoverkit.core.camera import CameraIntrinsics
from handoverkit.core.giver_motion import GiverMotion
from handoverkit.sim.config import CameraMount, GiverConfig
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import SCENES, with_recorded_giver
from handoverkit.sim.world import SimWorld

WEBCAM = "webcam"


def webcam_mount(offer_m: tuple[float, float, float], distance_m: float = 0.6, pitch_deg: float = 0.0,
                 width_px: int = 640) -> CameraMount:
    """A camera on the robot's side, `distance_m` in front of a frontal giver's offer, looking along
    +x (at the giver), `pitch_deg` down at the offer from above."""
    x, y, z = offer_m
    a = math.radians(pitch_deg)
    position = (x - distance_m * math.cos(a), y, z + distance_m * math.sin(a))
    look = (x, y, z)
    return CameraMount(name=WEBCAM, model="realsense-d435", position_m=position, look_at_m=look, width_px=width_px)


def render_offer_video(motion: GiverMotion, out: Path, *, scene: str = "pinch-banana", fps: float = 15.0,
                       pitch_deg: float = 0.0, seed: int = 0) -> CameraIntrinsics:
    """Render the scene's (frontal) giver following `motion` to a video file at `out`, the robot held
    at home; returns the webcam's intrinsics."""
    import imageio.v2 as imageio

    config = with_recorded_giver(SCENES.get(scene), motion, f"scene {scene!r}")
    cam = webcam_mount(cast(GiverConfig, config.giver).object_position_m, pitch_deg=pitch_deg)
    world = SimWorld(build_scene(replace(config, cameras=(cam,))), seed=seed)
    hide_robot(world)
    try:
        q_home = world.data.qpos[world.arm_qpos].copy()
        steps_per_frame = max(1, round(1.0 / (fps * world.dt)))
        frames = int(motion.duration_s * fps) + 1
        out.parent.mkdir(parents=True, exist_ok=True)
        intrinsics = world.camera(WEBCAM).intrinsics
        writer: Any = imageio.get_writer(out, format="FFMPEG", fps=fps, codec="libx264", quality=8, macro_block_size=1)
        with writer as w:
            for _ in range(frames):
                w.append_data(np.ascontiguousarray(world.render_rgb(WEBCAM)))
                for _ in range(steps_per_frame):
                    world.apply_joint_servo(q_home)
                    world.step()
    finally:
        world.close()
    return intrinsics


def hide_robot(world: SimWorld) -> None:
    """The robot out of the picture (its geoms transparent): the video is of a person, and the webcam
    stands where the robot is."""
    robot = sorted(world.robot_geoms)
    world.model.geom_rgba[robot, 3] = 0.0


def straight_offer(approach_m: float = 0.2, rise_m: float = 0.06, approach_s: float = 1.2, rest_s: float = 0.6,
                   hold_s: float = 1.6, dt_s: float = 1 / 30) -> GiverMotion:
    """A hand that rests, reaches `approach_m` forward (rising `rise_m`) with a smooth profile, and holds."""
    t = np.arange(0.0, rest_s + approach_s + hold_s + 1e-9, dt_s)
    s = np.clip((t - rest_s) / approach_s, 0.0, 1.0)
    blend = s * s * (3 - 2 * s)  # smoothstep: no jump in speed at either end
    offsets = np.column_stack([-approach_m * (1 - blend), np.zeros_like(t), -rise_m * (1 - blend)])
    return GiverMotion(times_s=tuple(t), offsets_m=tuple(map(tuple, offsets)), approach_start_s=rest_s,
                       hold_start_s=rest_s + approach_s, source="straight_offer")


__all__ = ["WEBCAM", "render_offer_video", "straight_offer", "webcam_mount"]
