"""Legs found, paired into people, and the receiver tracked over synthetic scans (the learned default)."""
import numpy as np
import pytest
from test_leg_features import cast

from handoverkit.core.errors import PerceptionError
from handoverkit.core.scan import LaserScan
from handoverkit.perception.legs import detect_legs, pair_legs
from handoverkit.perception.person_receiver import ReceiverTracker
from handoverkit.perception.receiver import estimate_receiver
from handoverkit.perception.receiver_laser import METHODS, ReceiverFilterConfig


def noisy(scan, seed, sigma=0.01, t=0.0):
    rng = np.random.default_rng(seed)
    r = np.asarray(scan.ranges_m) + rng.normal(0, sigma, len(scan.ranges_m))
    return LaserScan(angles_rad=scan.angles_rad, ranges_m=r, T_world_scanner=scan.T_world_scanner, timestamp_s=t)


def person(x, y, stride=0.0, r=0.06):
    return [((x + stride / 2, y + 0.1), r), ((x - stride / 2, y - 0.1), r)]


def test_learned_is_the_default_and_finds_the_person_in_front_of_a_wall():
    assert METHODS[0] == "learned" and ReceiverFilterConfig().method == "learned"
    scan = noisy(cast(person(1.2, 0.2), wall_x=2.2), seed=0)
    legs = detect_legs(scan)
    people = pair_legs(legs)
    assert len(legs) == 2 and len(people) == 1 and people[0].legs == (0, 1)
    est = estimate_receiver(scan)
    np.testing.assert_allclose(est.position_m, [1.2, 0.2], atol=0.05)
    assert est.n_legs == 2 and est.confidence > 0.5


def test_no_person_raises_one_line():
    with pytest.raises(PerceptionError, match="no person") as e:
        estimate_receiver(noisy(cast(wall_x=1.5), seed=1))
    assert "\n" not in str(e.value)


def test_the_tracker_keeps_the_receiver_through_a_missed_scan():
    trk = ReceiverTracker()
    out = []
    for k in range(8):
        x = 1.0 + 0.1 * k
        circles = [] if k == 5 else person(x, 0.0, stride=0.3 * np.sin(k))
        out.append(trk.update(noisy(cast(circles, wall_x=3.0), seed=k, t=0.1 * k)))
    assert all(o.estimate is not None for o in out)
    assert out[5].predicted and not out[4].predicted
    assert abs(out[5].estimate.position_m[0] - 1.5) < 0.15  # where the person walked to
    assert len({o.track_id for o in out}) == 1
    none = trk.update(noisy(cast(wall_x=3.0), seed=99, t=0.9))
    assert none.estimate is not None and none.predicted  # one more coasting scan ...
    trk.update(noisy(cast(wall_x=3.0), seed=98, t=1.0))
    gone = trk.update(noisy(cast(wall_x=3.0), seed=97, t=1.1))
    assert gone.estimate is None and "no" in gone.reason  # ... then the track ends
