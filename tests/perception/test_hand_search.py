import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.perception.hand_search import HandSearch, HandSearchConfig, tiles
from handoverkit.perception.hands_mediapipe import HandDetection

H, W = 480, 640


def _hand(x, y, spread=40.0):
    kp = np.column_stack([np.linspace(x - spread / 2, x + spread / 2, 21), np.full(21, y, dtype=float)])
    return HandDetection(keypoints_px=kp, keypoints_norm_z=np.zeros(21), handedness="Right", score=0.9)


class ZoomOnly:
    """A detector that sees the hand at (400, 300) only in an image at most `max_side` wide, as
    MediaPipe misses a hand that is small in the whole frame; it records the image sizes."""

    def __init__(self, max_side=320, at=(400.0, 300.0)):
        self.max_side, self.at, self.calls, self.present = max_side, at, [], True
        self.image = None

    def __call__(self, rgb):
        self.calls.append(rgb.shape[:2])
        if not self.present or rgb.shape[1] > self.max_side:
            return []
        # where the hand is inside the crop: find the crop's offset through its marker pixel
        ys, xs = np.nonzero(rgb[..., 0] == 255)
        if not len(xs):
            return []
        return [_hand(float(xs[0]), float(ys[0]))]


def _frame(at=(400, 300)):
    rgb = np.zeros((H, W, 3), dtype=np.uint8)
    rgb[at[1], at[0], 0] = 255
    return rgb


def test_tiles_cover_the_image_centre_first():
    t = list(tiles(H, W, 320))
    dist = [np.hypot(x + s / 2 - W / 2, y + s / 2 - H / 2) for x, y, s in t]
    assert dist[0] == min(dist) and t[0][0] == 160  # a window on the image centre first
    covered = np.zeros((H, W), bool)
    for x, y, s in t:
        assert 0 <= x and x + s <= W and 0 <= y and y + s <= H
        covered[y:y + s, x:x + s] = True
    assert covered.all()
    assert {s for _, _, s in tiles(100, 50, 320)} == {50}  # windows shrink to small images


def test_a_hand_missed_in_the_frame_is_found_in_a_window_in_full_image_pixels():
    det = ZoomOnly()
    search = HandSearch(det)
    found = search.detect(_frame())
    assert search.source == "tile" and len(found) == 1
    np.testing.assert_allclose(found[0].keypoints_px[10], (400, 300))  # mapped back from the crop
    # the next frame looks around the last hand first: one call for the frame, one for the window
    det.calls.clear()
    found = search.detect(_frame())
    assert search.source == "track" and len(det.calls) == 2
    np.testing.assert_allclose(found[0].keypoints_px[10], (400, 300))


def test_the_last_hand_is_carried_a_few_frames_then_dropped():
    det = ZoomOnly()
    search = HandSearch(det, HandSearchConfig(carry_frames=2, budget=3))
    (hand,) = search.detect(_frame())
    det.present = False
    calls = [(search.detect(_frame()), search.source) for _ in range(3)]
    assert [source for _, source in calls] == ["carried", "carried", "none"]
    assert [len(found) for found, _ in calls] == [1, 1, 0]  # the last hand stands in for two misses, then nothing
    assert all(found[0] is hand for found, _ in calls[:2])
    assert search.detect(_frame()) == []
    # a frame without a hand costs at most 1 + 1 + budget calls (whole, track window, windows)
    det.calls.clear()
    search.detect(_frame())
    assert len(det.calls) <= 1 + 1 + 3


def test_windows_are_tried_in_turn_across_frames_and_a_rejected_hand_is_not_returned():
    det = ZoomOnly(at=(40, 40))
    search = HandSearch(det, HandSearchConfig(budget=2, carry_frames=3, mirror=False))
    frames = [search.detect(_frame((40, 40))) for _ in range(30)]
    hit = next(i for i, f in enumerate(frames) if f)
    assert hit > 0  # the corner is not in the first windows: later frames try the next ones
    search.reject()
    det.present = False
    assert search.detect(_frame((40, 40))) == []  # rejected: not carried


def test_mirrored_detections_come_back_in_the_original_image():
    def only_mirrored(rgb):
        ys, xs = np.nonzero(rgb[..., 0] == 255)
        return [_hand(float(xs[0]), float(ys[0]))] if len(xs) and xs[0] > W / 2 else []

    search = HandSearch(only_mirrored, HandSearchConfig(window_px=(), budget=1))
    found = search.detect(_frame((100, 200)))  # at x=100 here, x=539 in the mirrored image
    assert search.source == "mirror"
    np.testing.assert_allclose(found[0].keypoints_px[10], (100, 200))
    assert found[0].handedness == "Left"


@pytest.mark.parametrize("bad", [dict(window_px=(32,)), dict(budget=0), dict(carry_frames=-1), dict(track_margin=9)])
def test_config_is_validated(bad):
    with pytest.raises(ConfigError):
        HandSearchConfig(**bad)


def test_whole_frames_and_windows_may_go_to_different_detectors():
    """A stream's tracker sees only whole frames; crops go to the single-image detector."""
    full, windows = ZoomOnly(), ZoomOnly()
    search = HandSearch(full, window_detect=windows)
    found = search.detect(_frame())
    assert search.source == "tile" and len(found) == 1
    assert full.calls == [(H, W)] and windows.calls and all(s != (H, W) for s in windows.calls)
