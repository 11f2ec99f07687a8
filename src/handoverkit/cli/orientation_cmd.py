"""`handoverkit orientation learn OBS_DIR --out FILE` and `handoverkit orientation generate OUT_DIR`:
the observation-based handover orientations of the affordance seed (000, III-A-1).

`learn` reads OBS_DIR/<class>/<files> (one .npy 4 x 4 transform T_giver_object each, its 3 x 3
possibly scaled or a little sheared, see `handoverkit.grasping.orientation_data`), prints each
file's singular values and the orientation per class (`--method median`, the seed's, or `mean`)
and writes them as JSON; `generate` writes plausible human handover observations to learn from.

Exit codes: 0 done, 2 bad input (a file that is not a .npy transform, a degenerate 3 x 3, an empty
class folder, an empty OBS_DIR, a bad option). Errors are one line on stderr,
`handoverkit: error: ...`, naming the file.
"""
from __future__ import annotations

import argparse

from handoverkit.cli.messages import fail as _fail
from handoverkit.core.errors import HandoverkitError


def cmd_orientation_learn(args: argparse.Namespace) -> int:
    from handoverkit.grasping.orientation_data import learn_orientations, save_orientations

    if args.restarts < 1:
        return _fail(f"--restarts must be at least 1, got {args.restarts}")
    try:
        doc = learn_orientations(args.obs_dir, method=args.method, restarts=args.restarts, seed=args.seed)
        path = save_orientations(doc, args.out)
    except HandoverkitError as exc:
        return _fail(str(exc))
    except OSError as exc:
        return _fail(f"cannot write {args.out}: {exc.strerror or exc}")
    for rel, entry in doc["observations"].items():
        s = " ".join(f"{v:.4f}" for v in entry["singular_values"])
        print(f"{rel:34s} singular values {s}  max |s-1| {entry['off_rotation']:.4f}")
    for name, entry in doc["classes"].items():
        q = ", ".join(f"{v:+.4f}" for v in entry["quat_wxyz"])
        print(f"{name:9s} {entry['n_observations']:4d} observations, {doc['method']} quat wxyz [{q}], "
              f"max |s-1| {entry['max_off_rotation']:.4f}, affordances {entry['affordances']}")
    print(f"wrote {path}")
    return 0


def cmd_orientation_generate(args: argparse.Namespace) -> int:
    from handoverkit.grasping.orientation_data import generate_observations

    try:
        means = generate_observations(args.out_dir, per_class=args.per_class, seed=args.seed)
    except HandoverkitError as exc:
        return _fail(str(exc))
    except OSError as exc:
        return _fail(f"cannot write under {args.out_dir}: {exc.strerror or exc}")
    print(f"wrote {args.per_class} observations for each of {len(means)} classes under {args.out_dir}")
    return 0


def add_orientation_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add `orientation learn` and `orientation generate` to a command line's subcommands."""
    top = subparsers.add_parser("orientation", help="observation-based handover orientations: learn them per class, generate data")
    sub = top.add_subparsers(dest="orientation_cmd", required=True)
    p = sub.add_parser("learn", help="handover orientation per class from OBS_DIR/<class>/*.npy (exit 2: bad input)")
    p.add_argument("obs_dir", metavar="OBS_DIR", help="folder of class folders, each of .npy 4x4 transforms T_giver_object "
                   "(scale or small shear in the 3x3 is projected to the nearest rotation)")
    # Checked by learn_orientations against grasping.orientation.ORIENTATION_METHODS: importing that
    # here would load scipy for every command line.
    p.add_argument("--method", default="median",
                   help="median: the seed's, least sum of quaternion distances (default); mean: least squares")
    p.add_argument("--out", required=True, metavar="FILE", help="the orientation JSON to write")
    p.add_argument("--restarts", type=int, default=50, help="random restarts of the minimisation (default 50, the seed's)")
    p.add_argument("--seed", type=int, default=0, help="seed of the restarts (default 0)")
    p.set_defaults(func=cmd_orientation_learn)
    p = sub.add_parser("generate", help="write plausible human handover observations (rule orientation plus noise)")
    p.add_argument("out_dir", metavar="OUT_DIR", help="folder to write OUT_DIR/<class>/obs_NNN.npy into")
    p.add_argument("--per-class", type=int, default=20, help="observations per class (default 20)")
    p.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    p.set_defaults(func=cmd_orientation_generate)


__all__ = ["add_orientation_parser", "cmd_orientation_generate", "cmd_orientation_learn"]
