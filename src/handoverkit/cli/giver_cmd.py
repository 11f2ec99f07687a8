"""`handoverkit giver from-video VIDEO --out GIVER.json`: a person's offer from a video of their hand,
for the simulated giver to follow (`--giver GIVER.json` on episode, demo and bench; docs/giver_video.md).

VIDEO is a video file ffmpeg reads (.mp4, .mov, .avi, .webm, ...) or a folder of frames (PNG or
JPEG, in name order; give `--fps`). Writes GIVER.json and a picture of the path beside it
(GIVER.png). Errors are one line, exit status 2.
"""
from __future__ import annotations

import argparse
import itertools
import sys
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import cast

import numpy as np

from handoverkit.cli.messages import fail
from handoverkit.core.errors import ConfigError, HandoverkitError

FRAME_SUFFIXES = (".png", ".jpg", ".jpeg")
MAX_FRAMES = 3600  # two minutes at 30 fps: an offer takes seconds


def read_frames(path: Path, fps: float | None) -> tuple[Iterator[np.ndarray], float, int]:
    """(frames as H x W x 3 uint8 RGB, frame rate, frame count) of a video file or a folder of images;
    a frame that cannot be decoded is a ConfigError naming it."""
    import imageio.v2 as imageio

    from handoverkit.cli.grasp_cmd import read_rgb

    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in FRAME_SUFFIXES)
        if not files:
            raise ConfigError(f"{path}: a folder without frames ({', '.join(FRAME_SUFFIXES)})")
        if fps is None:
            raise ConfigError(f"{path} is a folder of frames: give its frame rate with --fps")
        return (read_rgb(f, "frame") for f in files[:MAX_FRAMES]), fps, min(len(files), MAX_FRAMES)
    if not path.is_file():
        raise ConfigError(f"no video file or folder of frames at {path}")
    try:
        reader = imageio.get_reader(path, format="FFMPEG")
        meta = reader.get_meta_data()
    except Exception as exc:  # imageio raises many types for a file ffmpeg cannot open
        raise ConfigError(f"{path}: not a video ffmpeg can read ({type(exc).__name__}); give a video file or a "
                          "folder of PNG/JPEG frames") from None
    rate = fps or float(meta.get("fps") or 0.0)
    if not rate > 0:
        raise ConfigError(f"{path}: the video states no frame rate; give --fps")
    duration = float(meta.get("duration") or 0.0)
    count = min(MAX_FRAMES, int(round(duration * rate))) if duration > 0 else MAX_FRAMES

    def frames() -> Iterator[np.ndarray]:  # ffmpeg gives H x W x 3 uint8 RGB
        i = 0
        try:
            for i, frame in enumerate(cast(Iterable[np.ndarray], reader)):
                if i >= MAX_FRAMES:
                    break
                yield np.ascontiguousarray(frame)
        except Exception as exc:  # a stream that breaks off part-way
            raise ConfigError(f"{path}: ffmpeg cannot decode the video after frame {i} ({type(exc).__name__})") from None
        finally:
            reader.close()
    return frames(), rate, count


def _with_intrinsics(frames: Iterator[np.ndarray], intrinsics_json: str | None):
    """The frames (unchanged) and the camera's intrinsics from `--intrinsics` for the frames' size
    (scaled when the file states another size of the same aspect), or None without the flag."""
    if not intrinsics_json:
        return frames, None
    from handoverkit.cli.evaluate_grasp_cmd import intrinsics_for_size, read_intrinsics_json
    from handoverkit.core.camera import CameraIntrinsics

    values, stated = read_intrinsics_json(Path(intrinsics_json))
    first = next(frames, None)
    if first is None:
        return frames, None
    size = (first.shape[1], first.shape[0])
    fx, fy, cx, cy = intrinsics_for_size(values, stated, size)
    return (itertools.chain([first], frames),
            CameraIntrinsics(width_px=size[0], height_px=size[1], fx_px=fx, fy_px=fy, cx_px=cx, cy_px=cy))


def save_path_picture(result, out: Path) -> Path:
    """The hand's path (forward, left, up from the hold) over the video's time, the kept part and
    the offer's phases marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m = result.motion
    fig, ax = plt.subplots(figsize=(8, 3.6), dpi=110)
    for k, (name, colour) in enumerate((("forward", "tab:blue"), ("left", "tab:orange"), ("up", "tab:green"))):
        ax.plot(result.path_times_s, 100 * result.path_giver_m[:, k], color=colour, label=name)
    t0 = result.clip_start_s
    ax.axvspan(t0, t0 + m.duration_s, color="0.9", zorder=0, label="kept for the giver")
    ax.axvline(t0 + m.approach_start_s, color="k", ls="--", lw=1)
    ax.axvline(t0 + m.hold_start_s, color="k", ls=":", lw=1)
    top = ax.get_ylim()[1]
    ax.text(t0 + m.approach_start_s, top, " approach", va="top", fontsize=8)
    ax.text(t0 + m.hold_start_s, top, " hold", va="top", fontsize=8)
    ax.set_xlabel("video time (s)")
    ax.set_ylabel("hand from its hold (cm)")
    ax.set_title(f"{Path(m.source).name or 'video'}: {result.frames_with_hand}/{result.frames} frames with a hand",
                 fontsize=9)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def cmd_from_video(args: argparse.Namespace) -> int:
    from handoverkit.core.giver_motion import save_giver_motion
    from handoverkit.perception.giver_video import GiverVideoConfig, motion_from_path, track_hand
    try:
        config = GiverVideoConfig(hand_length_m=args.hand_length_m, hfov_deg=args.hfov_deg, mirrored=args.mirrored,
                                  camera_pitch_deg=args.camera_pitch_deg, max_travel_m=args.max_travel_m)
        video = Path(args.video)
        frames, fps, count = read_frames(video, args.fps)
        frames, intrinsics = _with_intrinsics(frames, args.intrinsics)
        from tqdm import tqdm

        with tqdm(total=count, desc="hand per frame", unit="frame", file=sys.stderr, disable=args.quiet) as bar:
            path = track_hand(frames, fps, config, intrinsics=intrinsics, progress=bar.update)
        result = motion_from_path(path, config, source=str(video))
        out = save_giver_motion(result.motion, Path(args.out))
        picture = save_path_picture(result, out.with_suffix(".png"))
    except HandoverkitError as exc:
        return fail(str(exc))
    m = result.motion
    scaled = f"; MediaPipe's hand scaled x{result.hand_scale:.2f} to {args.hand_length_m} m" if args.hand_length_m else ""
    print(f"{result.frames_with_hand}/{result.frames} frames with a hand at {result.fps:.1f} fps{scaled}")
    print(f"kept {m.duration_s:.2f} s from {result.clip_start_s:.2f} s of the video: approach at {m.approach_start_s:.2f} s "
          f"({result.approach_m:.2f} m from the hold), hold from {m.hold_start_s:.2f} s")
    print(f"giver motion: {out}  (use it with --giver {out}); picture: {picture}")
    return 0


def add_giver_parser(sub: argparse._SubParsersAction) -> None:
    giver = sub.add_parser("giver", help="the simulated giver's motion from a person's recorded hand")
    gsub = giver.add_subparsers(dest="giver_cmd", required=True)
    p = gsub.add_parser("from-video", help="a person's offer from a video of their hand, as GIVER.json for --giver",
                        description=__doc__.split("\n\n")[0])
    p.add_argument("video", help="a video file (.mp4, .mov, ...) or a folder of PNG/JPEG frames")
    p.add_argument("--out", required=True, metavar="GIVER.json", help="the giver motion file to write")
    p.add_argument("--intrinsics", metavar="JSON", help="the camera's intrinsics (fx, fy, cx, cy[, width, height]); "
                                                        "default: from --hfov-deg")
    p.add_argument("--hfov-deg", type=float, default=60.0,
                   help="the camera's horizontal field of view without --intrinsics (default 60, a typical webcam)")
    p.add_argument("--fps", type=float, help="frame rate (a folder of frames needs it; a video states its own)")
    p.add_argument("--camera-pitch-deg", type=float, default=0.0,
                   help="how far the camera looks down from level (default 0: level, at the hand's height)")
    p.add_argument("--mirrored", action="store_true", help="the video is mirrored (a selfie preview)")
    p.add_argument("--max-travel-m", type=float, default=0.25,
                   help="start the motion where the hand is at most this far from its hold (default 0.25 m)")
    p.add_argument("--hand-length-m", type=float, metavar="M",
                   help="the person's hand, wrist crease to middle knuckle, if measured (default: MediaPipe's average "
                        "adult hand, about 0.08 m); depth scales with it")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=cmd_from_video)


__all__ = ["add_giver_parser", "cmd_from_video", "read_frames", "save_path_picture"]
