"""Depth quality in simulated tabletop clutter: MuJoCo renders of 2-6 objects (boxes, standing cylinders,
lying capsules; some touching, some wider than the 80 mm opening) on a table seen from 0.65 m with the
robot's fingers entering from the bottom edge, through the simulator's Kinect v1 / PrimeSense noise model.

The test renders a few scenes; as a script it writes a folder for `handoverkit evaluate grasp`:

    .venv/bin/python tests/grasping/test_depth_quality_clutter.py OUT_DIR [--scenes 30] [--seed 0]

Geometry, not tuning: the camera's 525 px focal length at 640 x 480, 0.65 m above the table, tilted
12 deg, is the GQ-CNN examples' PrimeSense set-up (README of the development split).
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import pytest

import handoverkit  # noqa: F401  (sets MUJOCO_GL before MuJoCo is imported)

pytestmark = pytest.mark.sim

W, H, F = 640, 480, 525.0
K = (F, F, (W - 1) / 2, (H - 1) / 2)
CAM_HEIGHT_M, TILT_DEG = 0.65, 12.0
OBJECT_PREFIX = "obj"


def _object(rng: np.random.Generator, i: int, x: float, y: float) -> tuple[str, float]:
    """MJCF of one object resting on the table at (x, y), and its bounding radius (m)."""
    kind = rng.choice(["box", "cylinder", "capsule", "wide"], p=[0.4, 0.25, 0.25, 0.1])
    rgba = " ".join(f"{c:.2f}" for c in (*rng.uniform(0.05, 0.95, 3), 1.0))
    yaw = rng.uniform(0, 180)
    name = f'name="{OBJECT_PREFIX}{i}"'
    if kind in ("box", "wide"):
        sx, sy = rng.uniform(0.02, 0.06, 2) if kind == "box" else rng.uniform(0.09, 0.13, 2)
        sz = rng.uniform(0.015, 0.06)
        geom = f'<geom {name} type="box" size="{sx / 2} {sy / 2} {sz / 2}" pos="0 0 {sz / 2}" rgba="{rgba}"/>'
        radius = math.hypot(sx, sy) / 2
    elif kind == "cylinder":
        r, hz = rng.uniform(0.015, 0.035), rng.uniform(0.02, 0.1)
        geom = f'<geom {name} type="cylinder" size="{r} {hz / 2}" pos="0 0 {hz / 2}" rgba="{rgba}"/>'
        radius = r
    else:
        r, half_len = rng.uniform(0.01, 0.02), rng.uniform(0.03, 0.06)
        geom = (f'<geom {name} type="capsule" size="{r} {half_len}" pos="0 0 {r}" euler="0 90 0" '
                f'rgba="{rgba}"/>')
        radius = half_len + r
    return f'<body pos="{x} {y} 0" euler="0 0 {yaw}">{geom}</body>', radius


def scene_xml(rng: np.random.Generator, n_objects: int) -> str:
    bodies: list[str] = []
    placed: list[tuple[float, float, float]] = []
    for i in range(n_objects):
        for _ in range(200):
            x, y = rng.uniform(-0.1, 0.1), rng.uniform(-0.07, 0.07)
            body, r = _object(rng, i, x, y)
            # Bounding circles may overlap by 1 cm: objects touch, as in a pile, without physics.
            if all(math.hypot(x - a, y - b) >= r + c - 0.01 for a, b, c in placed):
                bodies.append(body)
                placed.append((x, y, r))
                break
    t = math.radians(TILT_DEG)
    cam = (0.0, -CAM_HEIGHT_M * math.sin(t), CAM_HEIGHT_M * math.cos(t))
    fovy = math.degrees(2 * math.atan(H / 2 / F))
    table_rgba = " ".join(f"{c:.2f}" for c in (*rng.uniform(0.2, 0.9, 3), 1.0))
    # The open fingers' tops 4-14 cm above the table: beyond 9 cm they are nearer than the sensor's 0.5 m minimum
    # and show as missing depth at the border, below as raised parts entering from it.
    finger_h = rng.uniform(0.04, 0.14)
    return f"""<mujoco><visual><headlight ambient="0.5 0.5 0.5" diffuse="0.5 0.5 0.5"/></visual>
<worldbody>
<geom name="table" type="box" size="0.6 0.6 0.02" pos="0 0 -0.02" rgba="{table_rgba}"/>
<geom name="robot_l" type="box" size="0.05 0.09 0.03" pos="-0.12 -0.27 {finger_h}" rgba="0.9 0.9 0.9 1"/>
<geom name="robot_r" type="box" size="0.05 0.09 0.03" pos="0.12 -0.27 {finger_h}" rgba="0.9 0.9 0.9 1"/>
{''.join(bodies)}
<camera name="cam" pos="{cam[0]} {cam[1]} {cam[2]}" xyaxes="1 0 0 0 {math.cos(t)} {math.sin(t)}" fovy="{fovy}"/>
</worldbody></mujoco>"""


def render_scene(seed: int) -> dict[str, np.ndarray]:
    """Colour, noisy depth (0 = missing), the objects' mask, the robot's mask, the objects' labels."""
    import mujoco

    from handoverkit.sim.camera_models import CAMERA_MODELS
    from handoverkit.sim.rendering import sized_renderer

    rng = np.random.default_rng(seed)
    model = mujoco.MjModel.from_xml_string(scene_xml(rng, int(rng.integers(2, 7))))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    r = sized_renderer(model, W, H)
    r.update_scene(data, camera="cam")
    rgb = r.render().copy()
    r.enable_depth_rendering()
    r.update_scene(data, camera="cam")
    depth = r.render().copy()
    r.disable_depth_rendering()
    r.enable_segmentation_rendering()
    r.update_scene(data, camera="cam")
    seg = r.render()[:, :, 0].copy()
    r.close()
    names = {g: model.geom(g).name for g in range(model.ngeom)}
    obj_ids = [g for g, n in names.items() if n.startswith(OBJECT_PREFIX)]
    robot_ids = [g for g, n in names.items() if n.startswith("robot")]
    camera = CAMERA_MODELS.get("kinect-v1")
    noisy = camera.sense(depth.astype(np.float32), rng)
    labels = np.where(np.isin(seg, obj_ids), seg + 1, 0)
    return {"rgb": rgb, "depth": noisy, "mask": np.isin(seg, obj_ids), "robot": np.isin(seg, robot_ids),
            "labels": labels}


def test_best_grasp_lies_on_an_object_in_clutter_never_on_the_robot():
    from handoverkit.grasping.depth_quality import depth_quality

    on_object = 0
    for seed in range(3):
        s = render_scene(seed)
        assert s["robot"][-1].any() and s["mask"].any()  # the fingers enter from the bottom edge
        q = depth_quality(s["depth"], K, (0.0, 45.0, 90.0, -45.0))
        assert q.plane is not None
        gate = q.gate.max(axis=0) > 0
        assert not (gate & s["robot"]).any()
        assert (gate & ~s["mask"]).sum() <= 0.02 * gate.sum()  # only pixels the noise model smeared off an edge
        if q.fallback:
            u, v = q.fallback[0].pixel
            on_object += bool(s["mask"][v, u])
    assert on_object == 3


def main(argv: list[str] | None = None) -> int:
    import imageio.v3 as iio

    ap = argparse.ArgumentParser(description="write simulated tabletop clutter frames for `evaluate grasp`")
    ap.add_argument("out")
    ap.add_argument("--scenes", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1000)  # away from the test's seeds 0-2
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for i in range(args.scenes):
        s = render_scene(args.seed + i)
        iio.imwrite(out / f"color_{i}.png", s["rgb"])
        np.save(out / f"depth_{i}.npy", s["depth"])
        iio.imwrite(out / f"segmask_{i}.png", (s["mask"] * 255).astype(np.uint8))
        iio.imwrite(out / f"robot_{i}.png", (s["robot"] * 255).astype(np.uint8))
    (out / "camera.intr").write_text(json.dumps({"_fx": K[0], "_fy": K[1], "_cx": K[2], "_cy": K[3],
                                                 "_width": W, "_height": H}))
    print(f"{args.scenes} scenes -> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
