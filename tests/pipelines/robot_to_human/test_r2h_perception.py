"""The robot-to-human perception (perception.py): only what touches the table is the object."""
import numpy as np


def test_only_what_touches_the_table_is_the_object():
    """The arm hanging into the camera's on-table window (35 cm up, beside a mug) is left out; a
    knife lying flat and a mug's handle above the table stay."""
    from handoverkit.pipelines.robot_to_human.perception import touching_table

    rng = np.random.default_rng(0)
    table = 0.75
    mug = np.c_[rng.uniform(0.2, 0.28, 3000), rng.uniform(-0.3, -0.22, 3000), table + rng.uniform(0.004, 0.09, 3000)]
    handle = np.c_[rng.uniform(0.28, 0.305, 200), rng.uniform(-0.265, -0.255, 200), table + rng.uniform(0.03, 0.08, 200)]
    knife = np.c_[rng.uniform(0.0, 0.22, 800), rng.uniform(0.1, 0.12, 800), table + rng.uniform(0.004, 0.016, 800)]
    arm = np.c_[rng.uniform(0.35, 0.45, 1500), rng.uniform(-0.1, 0.0, 1500), table + rng.uniform(0.33, 0.37, 1500)]
    pts = np.vstack([mug, handle, knife, arm])
    keep = touching_table(pts, table)
    assert keep[:len(mug) + len(handle) + len(knife)].all() and not keep[-len(arm):].any()
