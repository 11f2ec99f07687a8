import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.perception.person_tracker import Detection, PersonTracker, TrackerConfig


def det(x, y, n_legs=2):
    return Detection(position_m=np.array([x, y]), n_legs=n_legs)


def test_a_walking_person_keeps_one_track_and_coasts_through_a_miss():
    tr = PersonTracker()
    for k in range(5):
        (t,) = tr.update([det(1.0 + 0.1 * k, 0.0)], 0.1 * k)
    assert t.id == 0 and t.hits == 5
    assert t.velocity_mps[0] == pytest.approx(1.0, abs=0.25)
    (t,) = tr.update([], 0.5)  # missed: the track moves on with its velocity
    assert t.misses == 1 and t.position_m[0] == pytest.approx(1.5, abs=0.05)
    (t,) = tr.update([det(1.6, 0.0)], 0.6)
    assert t.id == 0 and t.misses == 0


def test_gating_starts_a_new_track_and_misses_end_old_ones():
    tr = PersonTracker(TrackerConfig(max_misses=1))
    tr.update([det(1.0, 0.0)], 0.0)
    tracks = tr.update([det(2.5, 1.0)], 0.1)  # too far to be the same person
    assert sorted(t.id for t in tracks) == [0, 1]
    tracks = tr.update([det(2.5, 1.0)], 0.2)
    assert [t.id for t in tracks] == [1]  # track 0 missed twice


def test_two_people_are_associated_to_their_own_tracks():
    tr = PersonTracker()
    tr.update([det(1.0, 0.5), det(1.0, -0.5)], 0.0)
    tracks = tr.update([det(1.05, -0.5), det(1.05, 0.5)], 0.1)
    by_id = {t.id: t.position_m for t in tracks}
    assert by_id[0][1] > 0 and by_id[1][1] < 0


def test_a_long_gap_restarts_and_config_is_checked():
    tr = PersonTracker()
    tr.update([det(1.0, 0.0)], 0.0)
    (t,) = tr.update([det(1.1, 0.0)], 30.0)  # another recording in the same bag
    assert t.id == 1 and t.hits == 1
    with pytest.raises(ConfigError):
        TrackerConfig(gate_m=0.0)
