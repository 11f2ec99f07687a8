"""Timing repeated calls: warm-up calls untimed, inputs made outside the timing."""
from handoverkit.bench.measure.call_times import call_times_ms, spread_text


def test_warm_up_calls_are_not_timed_and_every_call_gets_a_fresh_input():
    made, seen = [], []
    ms = call_times_ms(seen.append, lambda: made.append(len(made)) or len(made) - 1, 4, warmup=2)
    assert len(ms) == 4 and (ms >= 0).all()
    assert seen == [0, 1, 2, 3, 4, 5] and made == seen
    assert spread_text(ms).endswith("over 4 calls") and spread_text(ms).startswith("median ")
