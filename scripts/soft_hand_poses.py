"""A picture of a soft hand's postures with nothing in the way, and how far each reaches.

Rows: the synergy at 0, 0.35, 0.5 and 1 (the soft pipeline's pre-shape is 0.35), then the pinch
synergy at the pull where the tips meet (hands that have one). Columns: from the thumb's side,
from the palm, from the fingertips. Printed per row: how far past the tool point, along the
approach, the hand reaches, which part does, and the thumb-index tip distance. The figure in
docs/soft_handover.md:

    .venv/bin/python scripts/soft_hand_poses.py soft-hand soft-hand-19 --out docs/images/soft_hands.png
"""
from __future__ import annotations  # noqa: I001  (handoverkit sets MUJOCO_GL before mujoco is imported)

import argparse
import sys

import handoverkit  # noqa: F401
import mujoco
import numpy as np
from PIL import Image, ImageDraw

from handoverkit.core.errors import HandoverkitError
from handoverkit.sim.effectors import EFFECTORS, EffectorKind
from handoverkit.sim.effectors.soft import free_angles, pinch_meeting

VIEWS = ((90.0, 0.0), (0.0, 0.0), (180.0, -89.0))  # azimuth, elevation (deg)


def _reach(m: mujoco.MjModel, d: mujoco.MjData, tcp: int) -> tuple[float, str]:
    R, p = d.site_xmat[tcp].reshape(3, 3), d.site_xpos[tcp]
    best = (-np.inf, "")
    for g in range(m.ngeom):
        if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_CAPSULE:
            continue
        axis = d.geom_xmat[g].reshape(3, 3)[:, 2] * m.geom_size[g, 1]
        for end in (d.geom_xpos[g] + axis, d.geom_xpos[g] - axis):
            v = float((end - p) @ R[:, 2]) + float(m.geom_size[g, 0])
            if v > best[0]:
                best = (v, m.geom(g).name)
    return best


def sheet(name: str, size_px: int) -> Image.Image:
    model = EFFECTORS.get(name)
    if model.kind is not EffectorKind.SOFT:
        raise HandoverkitError(f"{name} is not a soft hand")
    spec = model.build()
    spec.worldbody.add_light(pos=[0.3, 0.3, 0.5], dir=[-0.5, -0.5, -1.0])
    m = spec.compile()
    d = mujoco.MjData(m)
    tcp = m.site("tcp").id
    has_pinch = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, "pinch") >= 0
    poses = [("synergy", c) for c in (0.0, 0.35, 0.5, 1.0)]
    if has_pinch:
        poses.append(("pinch", pinch_meeting(m, tcp, tendon="pinch")[0]))
    renderer = mujoco.Renderer(m, size_px, size_px)
    rows = []
    for tendon, frac in poses:
        d.qpos[:] = 0
        act = next(a for a in range(m.nu) if m.actuator_trnid[a, 0] == m.tendon(tendon).id)
        for j, angle in free_angles(m, tendon, frac * float(m.actuator_ctrlrange[act, 1])).items():
            d.qpos[m.jnt_qposadr[j]] = angle
        mujoco.mj_kinematics(m, d)
        reach, part = _reach(m, d, tcp)
        tips = [d.geom_xpos[m.geom(g).id] for g in ("th_tip", "ff_tip")]
        label = f"{name}  {tendon} {frac:.2f}: reaches {reach * 100:.1f} cm past the tool point ({part})"
        print(f"{label}; thumb-index tip centres {np.linalg.norm(tips[0] - tips[1]) * 100:.1f} cm")
        tiles = []
        for azimuth, elevation in VIEWS:
            cam = mujoco.MjvCamera()
            cam.lookat[:] = [0.03, 0.0, 0.1]
            cam.distance, cam.azimuth, cam.elevation = 0.35, azimuth, elevation
            renderer.update_scene(d, cam)
            tiles.append(renderer.render())
        row = Image.fromarray(np.concatenate(tiles, 1))
        ImageDraw.Draw(row).text((6, 6), label, fill=(255, 255, 0))
        rows.append(row)
    renderer.close()
    out = Image.new("RGB", (rows[0].width, sum(r.height for r in rows)))
    y = 0
    for r in rows:
        out.paste(r, (0, y))
        y += r.height
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("hands", nargs="+", help="registered soft hands (soft-hand, soft-hand-19)")
    ap.add_argument("--out", default="soft_hands.png")
    ap.add_argument("--size", type=int, default=240, help="pixels per view")
    args = ap.parse_args(argv)
    try:
        sheets = [sheet(h, args.size) for h in args.hands]
    except HandoverkitError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = Image.new("RGB", (sum(s.width for s in sheets), max(s.height for s in sheets)))
    x = 0
    for s in sheets:
        out.paste(s, (x, 0))
        x += s.width
    out.save(args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
