"""Hold and release sensing from the hand's state and the wrist force alone."""
import numpy as np
import pytest

from handoverkit.control.sensing import HoldEstimator, HoldSensingConfig, ReleaseDetector, ReleaseSensingConfig
from handoverkit.core.effector import EffectorKind, EffectorState
from handoverkit.core.errors import ConfigError

DT = 0.002


def _feed_hold(est, states):
    out = None
    for k, s in enumerate(states):
        out = est.update(s, k * DT)
    return out


def test_a_soft_hand_with_one_finger_blocked_holds_and_an_empty_one_does_not():
    blocked = EffectorState(command=1.0, closure=0.95, joint_closures=(0.88, 1.0, 0.96, 0.95, 1.0))
    empty = EffectorState(command=1.0, closure=0.99, joint_closures=(1.0, 0.99, 0.99, 0.98, 0.99))
    assert _feed_hold(HoldEstimator(EffectorKind.SOFT), [blocked] * 50) is True
    assert _feed_hold(HoldEstimator(EffectorKind.SOFT), [empty] * 50) is False


def test_an_open_hand_never_holds_and_a_slip_turns_the_belief_within_the_debounce():
    est = HoldEstimator(EffectorKind.SOFT)
    opened = EffectorState(command=0.2, closure=0.2, joint_closures=(0.2,) * 5)
    assert _feed_hold(est, [opened] * 30) is False
    est = HoldEstimator(EffectorKind.SOFT)
    held = EffectorState(command=1.0, closure=0.9, joint_closures=(0.85,) * 5)
    lost = EffectorState(command=1.0, closure=1.0, joint_closures=(1.0,) * 5)
    assert _feed_hold(est, [held] * 50) is True
    t = 50 * DT
    for k in range(40):  # 80 ms after the object fell out
        belief = est.update(lost, t + k * DT)
    assert belief is False


def test_a_jaw_that_is_still_closing_does_not_count_as_holding_yet():
    est = HoldEstimator(EffectorKind.PARALLEL_JAW)
    widths = np.linspace(0.08, 0.03, 40)  # closing at 0.6 m/s
    beliefs = [est.update(EffectorState(command=1.0, closure=1 - w / 0.08, jaw_width_m=w), k * DT)
               for k, w in enumerate(widths)]
    assert not any(beliefs)
    stalled = [est.update(EffectorState(command=1.0, closure=1 - 0.03 / 0.08, jaw_width_m=0.03), (40 + k) * DT)
               for k in range(60)]
    assert stalled[-1] is True
    shut = HoldEstimator(EffectorKind.PARALLEL_JAW)
    assert _feed_hold(shut, [EffectorState(command=1.0, closure=1.0, jaw_width_m=0.0)] * 60) is False


def _feed_release(forces, config=ReleaseSensingConfig()):
    det = ReleaseDetector(config)
    for k, f in enumerate(forces):
        if det.update(np.asarray(f, float), k * DT):
            return k * DT
    return None


def test_the_weight_moving_to_the_wrist_is_a_release_and_a_slow_drift_is_not():
    pull = [(1.5 + 0.4 * k / 200, 0.6, -0.4) for k in range(200)]  # the giver's pull drifts 0.4 N in 0.4 s
    assert _feed_release(pull) is None
    after = [(0.1, 0.0, 0.6)] * 100
    t = _feed_release(pull + after)
    assert t is not None and 0.4 <= t <= 0.4 + 0.05
    squeeze = [(1.5 + (k >= 100) * 1.9, 0.6, -0.4 - (k >= 100) * 0.3) for k in range(200)]  # no weight arrives
    assert ReleaseDetector(lifted=False).update(np.zeros(3), 0.0) is False
    det = ReleaseDetector(lifted=False)
    assert not any(det.update(np.asarray(f), k * DT) for k, f in enumerate(squeeze))


def test_a_steady_load_with_no_lateral_pull_means_nobody_else_holds_it():
    t = _feed_release([(0.02, -0.01, 0.5)] * 200)
    assert t is not None and t <= 0.15


def test_sensing_configs_refuse_impossible_values():
    with pytest.raises(ConfigError):
        HoldSensingConfig(blocked_below=1.5)
    with pytest.raises(ConfigError):
        ReleaseSensingConfig(threshold_n=0.0)


def test_without_a_lift_a_steady_load_is_no_release():
    det = ReleaseDetector(lifted=False)
    assert not any(det.update(np.array([0.02, -0.01, 0.5]), k * DT) for k in range(300))
