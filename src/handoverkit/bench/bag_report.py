"""The report of a bag replay (bench/bag_replay.py): report.md with pictures, and replay.json.

Pictures: every camera's first frame (colour and depth) as the replay read it, what the pipeline
saw when it first perceived something, when it planned and last (the soft pipelines' hand and
box overlay; for others the frame with the plan's object centre and pre-grasp marked), and a
timeline of the wrist force with the phase changes.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.bench.bag_replay import BagReplayResult
from handoverkit.bench.visuals import colorize_depth, save_png, side_by_side, titled
from handoverkit.control.handover import PerceptionSnapshot
from handoverkit.core.camera import RGBDFrame, project_world_points

SHOWN_DECISIONS = 30  # rows of the decisions table; replay.json holds them all
SYNC = ("Time-synchronised on the bag's clock (the time each message was recorded): every control period of "
        "{period:g} s, each sensor reads the nearest earlier message of its topic (colour, depth, camera info and "
        "tf each on its own; nothing interpolated). The replay starts at {start:.3f} s, when every camera topic has "
        "sent its first message; times are seconds since the bag's first message.")
CAVEAT = ("The bag holds a robot that did not follow this pipeline's commands: up to the first plan this is what "
          "the pipeline perceives and decides on that robot's sensors; after it, what it would decide on the same "
          "readings (the arm does not move to its targets, and the hand's state is the closure last commanded).")


def _marked(frame: RGBDFrame, points: list[tuple[str, Any]]) -> NDArray[np.uint8]:
    """The frame's colour image with world points marked and labelled (those in front of the camera)."""
    import cv2

    img = frame.rgb.copy()
    for label, p in points:
        px = project_world_points(frame.intrinsics, frame.T_world_camera, np.asarray(p, float).reshape(1, 3))[0]
        if np.all(np.isfinite(px)):
            u, v = int(round(float(px[0]))), int(round(float(px[1])))
            cv2.drawMarker(img, (u, v), (255, 40, 40), cv2.MARKER_CROSS, 16, 2)
            cv2.putText(img, label, (u + 8, v - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return img


def _snapshot_picture(res: BagReplayResult, snap: PerceptionSnapshot) -> NDArray[np.uint8]:
    if snap.chain is not None:  # the soft pipelines: hand keypoints, frame, mask, points, box
        from handoverkit.perception.overlay import draw_overlay

        return draw_overlay(snap.frame, snap.chain)
    points: list[tuple[str, Any]] = []
    surface = getattr(snap.detail, "surface_m", None)  # fed-hanet's chosen grasp point
    if surface is not None:
        points.append(("grasp point", surface))
    if res.plan is not None:
        points += [("object centre", res.plan.object_center_m), ("pre-grasp", res.plan.pregrasp.position_m)]
    # one label where two points coincide (fed-hanet's object centre is its grasp point)
    points = [(label, p) for k, (label, p) in enumerate(points)
              if all(np.linalg.norm(np.subtract(p, q)) > 1e-3 for _, q in points[:k])]
    return side_by_side(*(_marked(f, points) for f in snap.frames))


def _timeline(res: BagReplayResult, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 3.6))
    ax.plot(res.rows["t"], res.rows["force"], color="#555", lw=0.9, label="wrist force, tared (N)")
    top = max([1.0, *res.rows["force"]]) * 1.35
    ax.set_ylim(0, top)
    for k, (t, name) in enumerate(res.phases):
        ax.axvline(t, color="#1565c0", lw=0.7)
        ax.text(t, top * (0.97 - 0.18 * (k % 3)), " " + name, rotation=90, va="top", fontsize=7, color="#1565c0")
    for t, _ in res.decisions:
        ax.plot([t], [top * 0.03], marker="|", color="#2e7d32", ms=8)
    ax.set(xlabel="bag time (s)", ylabel="force (N)",
           title=f"{res.policy} on {Path(res.bag).name}: phases (blue), decisions (green ticks)")
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        return round(value, 4)
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_rounded(v) for v in value]
    return value


def _short(entry: Any) -> str:
    text = json.dumps(_rounded(entry), default=lambda v: _rounded(np.asarray(v).tolist()))
    return text if len(text) <= 160 else text[:157] + "..."


def _topic_rows(res: BagReplayResult) -> list[str]:
    t = res.topics
    rows = ["| sensor | topic |", "|---|---|"]
    for c in t.cameras:
        rows.append(f"| camera `{c.name}` | colour `{c.topic}`, info `{c.info_topic or '(beside it)'}`, depth "
                    f"`{c.depth_topic or 'none'}` |")
    for what, topic in (("joint states", t.joint_states), ("wrist wrench", t.wrench), ("laser scan", t.laser)):
        rows.append(f"| {what} | `{topic}` |" if topic else f"| {what} | none |")
    rows.append(f"| tf | base frame `{t.base_frame or '(root)'}`, tool frame `{t.tool_frame or 'none'}` |"
                if t.tf else "| tf | not read |")
    return rows


def write_bag_report(res: BagReplayResult, out: Path) -> Path:
    """report.md, its pictures and replay.json in `out`; returns the report's path."""
    out.mkdir(parents=True, exist_ok=True)
    lines = [f"# Bag replay: {res.policy} on {Path(res.bag).name}", "",
             f"Bag `{res.bag}`, {res.end_s:.2f} s long; replayed {res.periods} control periods. "
             f"**How it ended: {res.ended}.**", "", SYNC.format(period=res.control_period_s, start=res.start_s), "",
             CAVEAT, "", *_topic_rows(res), ""]
    if res.notes:
        lines += ["What the replay inferred:", "", *[f"- {n}" for n in res.notes], ""]
    if res.plan is not None:
        p = res.plan
        lines += [f"**Planned at {res.plan_s:.3f} s**: object centre {np.round(p.object_center_m, 3).tolist()} m, "
                  f"pre-grasp at {np.round(p.pregrasp.position_m, 3).tolist()} m (quaternion w, x, y, z "
                  f"{np.round(p.pregrasp.quat_wxyz, 3).tolist()}), in the base frame.", ""]
    else:
        lines += ["**No plan**: the pipeline never had something to plan from.", ""]
    lines += [f"Perception took {res.perception_s:.2f} s of computing, planning {res.planning_s:.2f} s.", ""]
    _timeline(res, out / "timeline.png")
    lines += ["![timeline](timeline.png)", "", "## The cameras' first frames (colour, depth)", ""]
    for name, frame in res.cameras.items():
        file = f"camera_{name}.png"
        k = frame.intrinsics
        save_png(out / file, titled(side_by_side(frame.rgb, colorize_depth(frame.depth_m)),
                                    f"{name}: {k.width_px}x{k.height_px} at {frame.timestamp_s:.3f} s"))
        lines += [f"![{name}]({file})", ""]
    if res.snapshots:
        lines += ["## What the pipeline saw", ""]
    shown: dict[int, list[str]] = {}  # one picture per snapshot, named by every moment it stands for
    for key in (k for k in ("first", "at plan", "last") if k in res.snapshots):
        shown.setdefault(id(res.snapshots[key][1]), []).append(key)
    for keys in shown.values():
        main = "at plan" if "at plan" in keys else keys[0]
        t, snap = res.snapshots[main]
        file = f"perception_{main.replace(' ', '_')}.png"
        save_png(out / file, _snapshot_picture(res, snap))
        lines += [f"{', '.join(keys)} ({snap.frame.camera_name} frame of {snap.frame.timestamp_s:.3f} s, used at "
                  f"{t:.3f} s):", "", f"![{main}]({file})", ""]
    lines += ["## Decisions", "", f"{len(res.decisions)} decisions (the pipeline's trace) in bag time:", "",
              "| time (s) | decision |", "|---|---|"]
    lines += [f"| {t:.3f} | `{_short(d)}` |" for t, d in res.decisions[:SHOWN_DECISIONS]]
    if len(res.decisions) > SHOWN_DECISIONS:
        lines += [f"| ... | {len(res.decisions) - SHOWN_DECISIONS} more in replay.json |"]
    lines += ["", "Why there was nothing to plan from, as it changed:", "", "| time (s) | perception |", "|---|---|"]
    lines += [f"| {t:.3f} | {w} |" for t, w in res.why_not[:SHOWN_DECISIONS]]
    lines += ["", "Events: " + (", ".join(f"{name} {t:.2f}" for t, name in res.events) or "none")]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    summary = {"bag": res.bag, "policy": res.policy, "ended": res.ended, "start_s": res.start_s, "end_s": res.end_s,
               "control_period_s": res.control_period_s, "periods": res.periods, "notes": res.notes,
               "plan_s": res.plan_s, "plan": None if res.plan is None else {
                   "object_center_m": list(res.plan.object_center_m), "pregrasp_position_m": list(res.plan.pregrasp.position_m),
                   "pregrasp_quat_wxyz": list(res.plan.pregrasp.quat_wxyz)},
               "events": res.events, "decisions": [{"t_s": t, "decision": d} for t, d in res.decisions],
               "perception": [{"t_s": t, "why": w} for t, w in res.why_not]}
    (out / "replay.json").write_text(json.dumps(summary, indent=2, default=lambda v: np.asarray(v).tolist()))
    return out / "report.md"


__all__ = ["write_bag_report"]
