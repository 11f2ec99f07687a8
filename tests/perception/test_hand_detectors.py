"""MediaPipe's detectors as a pipeline sets them up (perception/hand_detectors.py), with stand-ins."""
import numpy as np

from handoverkit.perception.hand_detectors import HandDetectors


class _Stub:
    def __init__(self, answer):
        self.answer, self.closed = answer, False

    def detect(self, rgb):
        return [self.answer]

    def close(self):
        self.closed = True


def test_without_tracking_whole_frames_go_to_the_single_image_detector_and_close_closes_both():
    d = HandDetectors(tracking=False)
    assert d.tracker is None and d.single is None  # nothing built before it is asked
    d.single = single = _Stub("single")
    rgb = np.zeros((4, 4, 3), np.uint8)
    assert d.detect_stream(rgb) == ["single"] and d.detect_single(rgb) == ["single"]
    d.tracker = tracker = _Stub("tracker")
    assert d.detect_stream(rgb) == ["tracker"] and d.detect_single(rgb) == ["single"]
    d.close()
    assert single.closed and tracker.closed and d.single is None and d.tracker is None
