"""Segment features on synthetic arcs (legs) and lines (walls), and the shipped classifier on them."""
import math

import numpy as np
import pytest

from handoverkit.core.geometry import Pose
from handoverkit.core.scan import LaserScan
from handoverkit.perception.leg_features import (
    FEATURE_NAMES,
    fit_circle,
    scan_segments_features,
    segment_scan,
    sorted_beams,
)
from handoverkit.perception.leg_model import LegClassifier, default_classifier

F = {n: i for i, n in enumerate(FEATURE_NAMES)}
ANGLES = np.radians(np.arange(-135, 135, 0.35))


def cast(circles=(), wall_x=None):
    """Noiseless ranges of circles ((x, y), radius) and an optional wall x = wall_x."""
    d = np.stack([np.cos(ANGLES), np.sin(ANGLES)], axis=1)
    r = np.full(len(ANGLES), np.inf)
    for c, rad in circles:
        c = np.asarray(c, float)
        b = d @ c
        disc = b ** 2 - (c @ c - rad ** 2)
        hit = (disc >= 0) & (b > 0)
        r = np.where(hit, np.minimum(r, b - np.sqrt(np.clip(disc, 0, None))), r)
    if wall_x is not None:
        r = np.minimum(r, np.where(np.cos(ANGLES) > 0.05, wall_x / np.cos(ANGLES), np.inf))
    return LaserScan(angles_rad=ANGLES, ranges_m=r, T_world_scanner=Pose(position_m=(0.0, 0.0, 0.0)))


def test_fit_circle_recovers_an_arc():
    t = np.linspace(-1.2, 1.2, 15)
    p = np.stack([2 + 0.06 * np.cos(np.pi + t), 0.5 + 0.06 * np.sin(np.pi + t)], axis=1)
    c, rad, res = fit_circle(p)
    np.testing.assert_allclose(c, [2.0, 0.5], atol=1e-6)
    assert rad == pytest.approx(0.06) and res < 1e-9


def test_arc_and_line_features_differ_as_a_leg_and_a_wall_should():
    segs, X, _, _ = scan_segments_features(cast([((1.5, 0.0), 0.06)]))
    (leg,) = X
    assert len(segs) == 1
    assert 0.09 < leg[F["chord_m"]] < 0.13 and leg[F["circle_radius_m"]] == pytest.approx(0.06, abs=0.005)
    assert leg[F["bulge_m"]] > 0.02 and leg[F["convexity"]] > 0.5
    assert leg[F["jump_first_m"]] == 1.0 and leg[F["jump_last_m"]] == 1.0  # nothing behind
    assert leg[F["range_m"]] == pytest.approx(1.45, abs=0.02)
    # A short piece of wall: straight, flat, no bulge.
    scan = cast(wall_x=1.5)
    r = np.asarray(scan.ranges_m).copy()
    r[np.abs(ANGLES) > math.radians(2.0)] = np.inf
    _, W, _, _ = scan_segments_features(LaserScan(angles_rad=ANGLES, ranges_m=r, T_world_scanner=scan.T_world_scanner))
    (wall,) = W
    assert wall[F["line_rms_m"]] < 1e-6 and abs(wall[F["bulge_m"]]) < 1e-6
    assert wall[F["circle_radius_m"]] > 0.5 and leg[F["curvature_per_m"]] > 5 * wall[F["curvature_per_m"]]


def test_leg_in_front_of_a_wall_has_its_depth_jumps_and_is_split_off():
    segs, X, _, _ = scan_segments_features(cast([((1.0, 0.0), 0.06)], wall_x=1.6))
    legs = [x for x in X if x[F["range_m"]] < 1.2]
    assert len(legs) == 1 and legs[0][F["jump_min_m"]] > 0.4  # the wall behind it
    # Wall pieces longer than 0.6 m are not segments the classifier sees.
    assert all(np.linalg.norm(s.points_m[-1] - s.points_m[0]) <= 0.6 for s in segs)


def test_segments_split_on_missing_beams_and_gaps():
    r, a = sorted_beams(cast([((1.0, 0.0), 0.06)]))
    (whole,) = segment_scan(r, a)
    mid = (whole.first + whole.last) // 2
    r2 = r.copy()
    r2[mid - 1:mid + 2] = np.inf  # three beams with no return
    assert len(segment_scan(r2, a)) == 2
    r3 = r.copy()
    r3[mid] = np.inf  # one dropped beam does not split a leg
    assert len(segment_scan(r3, a)) == 1


def test_shipped_classifier_tells_a_leg_from_a_wall_and_a_thin_post():
    clf = default_classifier()
    _, X, _, _ = scan_segments_features(cast([((1.2, 0.3), 0.06), ((1.4, -0.6), 0.012)], wall_x=2.5))
    ranges = X[:, F["range_m"]]
    p = clf.proba(X)
    leg = int(np.argmin(np.abs(ranges - 1.18)))
    assert p[leg] >= clf.threshold
    others = [i for i in range(len(X)) if i != leg]
    assert all(p[i] < clf.threshold for i in others)


def test_classifier_file_is_checked(tmp_path):
    bad = tmp_path / "w.json"
    bad.write_text('{"format": "other"}')
    with pytest.raises(Exception, match="format"):
        LegClassifier.load(bad)
    with pytest.raises(Exception, match="cannot read the leg classifier"):
        LegClassifier.load(tmp_path / "missing.json")
