"""Partial views of one object and the grasps registered to them (seed 002, Sec. VI-C).

A scene is the object alone at a random pose, gravity off (nothing moves; only the pose matters),
seen by 4 depth cameras around it (MuJoCo's renderer instead of the seed's BlenderProc). Each camera's
depth image gives one partial cloud (world frame). Registration: the object's annotated surface points,
moved by the object pose, go into a KD-tree; every partial point takes, per taxonomy, the successful
grasp whose surface point is nearest within 2 cm (none: joints NaN, graspable 0). The seed picks one at
random among them; the nearest is deterministic and closest to what the point sees.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.geometry import matrix_to_quat, quat_multiply, quat_normalize, quat_to_matrix
from handoverkit.sim.objects import ObjectModel, add_object_body

RADIUS_M = 0.02
CAMERAS = 4
CAMERA_DISTANCE_M = 0.45
IMAGE_PX = (160, 120)  # width, height
FOVY_DEG = 45.0
MAX_POINTS = 1024  # stored per view (the network samples 256 of them)


def look_at(eye: NDArray[np.float64]) -> NDArray[np.float64]:
    """MuJoCo camera rotation (columns x right, y up, z backwards) looking from eye at the origin."""
    back = eye / np.linalg.norm(eye)
    right = np.cross([0.0, 0.0, 1.0], back)
    right = right / np.linalg.norm(right) if np.linalg.norm(right) > 1e-6 else np.array([1.0, 0.0, 0.0])
    return np.stack([right, np.cross(back, right), back], axis=1)


def camera_eyes(n: int = CAMERAS) -> NDArray[np.float64]:
    """n viewpoints around the object: azimuths evenly spread, elevations alternating 20 and 50 deg."""
    out = []
    for k in range(n):
        az, el = 2 * math.pi * k / n, math.radians(20 if k % 2 == 0 else 50)
        out.append(CAMERA_DISTANCE_M * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)]))
    return np.array(out)


def random_pose(rng: np.random.Generator) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Object position within 3 cm of the origin and a uniformly random orientation (w, x, y, z)."""
    return rng.uniform(-0.03, 0.03, 3), quat_normalize(rng.normal(size=4))


def render_partial_clouds(obj: ObjectModel, pos_m: NDArray[np.float64], quat_wxyz: NDArray[np.float64],
                          rng: np.random.Generator) -> list[NDArray[np.float64]]:
    """One world-frame partial cloud per camera of the object posed at (pos_m, quat_wxyz)."""
    spec = mujoco.MjSpec()
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.visual.global_.offwidth, spec.visual.global_.offheight = IMAGE_PX
    for k, eye in enumerate(camera_eyes()):
        spec.worldbody.add_camera(name=f"cam{k}", pos=list(eye), quat=list(matrix_to_quat(look_at(eye))),
                                  fovy=FOVY_DEG)
    add_object_body(spec.worldbody, obj, name="object", pos_m=tuple(pos_m), quat_wxyz=tuple(quat_wxyz))
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    w, h = IMAGE_PX
    f = h / 2 / math.tan(math.radians(FOVY_DEG) / 2)
    u, v = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    clouds = []
    with mujoco.Renderer(model, height=h, width=w) as renderer:
        renderer.enable_depth_rendering()
        opt = mujoco.MjvOption()
        opt.geomgroup[3] = 0  # what a camera sees: no hidden collision pieces
        for k in range(CAMERAS):
            renderer.update_scene(data, camera=k, scene_option=opt)
            depth = renderer.render()
            ok = depth < CAMERA_DISTANCE_M * 2
            d = depth[ok]
            p_cam = np.stack([(u[ok] - w / 2) / f * d, -(v[ok] - h / 2) / f * d, -d], axis=1)
            p = p_cam @ data.cam_xmat[k].reshape(3, 3).T + data.cam_xpos[k]
            if len(p) > MAX_POINTS:
                p = p[rng.choice(len(p), MAX_POINTS, replace=False)]
            clouds.append(p)
    return clouds


def register(partial_world: NDArray[np.float64], pos_m: NDArray[np.float64], quat_wxyz: NDArray[np.float64],
             ann: dict[str, NDArray], taxonomies: int = 5, radius_m: float = RADIUS_M) -> dict[str, NDArray]:
    """Per partial point and taxonomy the nearest successful grasp within radius_m, in the world frame:
    graspable (P x T bool), grasp index into the annotation rows (-1), hand pose and joints (NaN if none)."""
    from scipy.spatial import cKDTree

    R = quat_to_matrix(np.asarray(quat_wxyz, float))
    surface_world = ann["points_m"] @ R.T + pos_m
    n_pts, n_tax = len(partial_world), taxonomies
    index = np.full((n_pts, n_tax), -1, np.int64)
    dist = np.full((n_pts, n_tax), np.inf)
    tree = cKDTree(partial_world)
    succ = np.flatnonzero(ann["success"])
    for row in succ:  # few successes per surface point: loop over them, not over partial points
        s = surface_world[ann["point_index"][row]]
        t = int(ann["taxonomy"][row])
        near = np.asarray(tree.query_ball_point(s, radius_m), np.int64)
        if len(near) == 0:
            continue
        dd = np.linalg.norm(partial_world[near] - s, axis=1)
        better = dd < dist[near, t]
        index[near[better], t], dist[near[better], t] = row, dd[better]
    have = index >= 0
    pos = np.full((n_pts, n_tax, 3), np.nan)
    quat = np.full((n_pts, n_tax, 4), np.nan)
    joints = np.full((n_pts, n_tax, 20), np.nan)
    depth = np.full((n_pts, n_tax), np.nan)
    rows = index[have]
    pos[have] = ann["hand_pos_m"][rows] @ R.T + pos_m
    q_obj = quat_normalize(np.asarray(quat_wxyz, float))
    quat[have] = np.array([quat_multiply(q_obj, q) for q in ann["hand_quat_wxyz"][rows]]).reshape(-1, 4)
    joints[have] = ann["joints_rad"][rows]
    depth[have] = ann["depth_m"][rows]
    return {"graspable": have, "grasp_row": index, "hand_pos_m": pos, "hand_quat_wxyz": quat, "joints_rad": joints,
            "depth_m": depth}


__all__ = ["CAMERAS", "RADIUS_M", "camera_eyes", "look_at", "random_pose", "register", "render_partial_clouds"]
