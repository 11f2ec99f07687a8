"""The report's painter: a copy of the episode's world in another process shows the same instant,
and a failing painter is a one-line error after the episode's results are on disk."""
import mujoco
import numpy as np
import pytest

from handoverkit.bench.episode import episode_world
from handoverkit.bench.painter import PainterProcess
from handoverkit.core.errors import HandoverkitError, SimulationError
from handoverkit.sim.scenes import SCENES

pytestmark = pytest.mark.sim


def _moved_world():
    world = episode_world(SCENES.get("open-palm-tennis-ball"), 3)
    world.data.ctrl[world.arm_actuators] += 0.3
    for _ in range(150):
        world.step()
    mujoco.mj_forward(world.model, world.data)  # the kinematics of the state, as the copy computes them
    return world


def test_a_copy_set_to_the_physics_state_renders_the_same_picture():
    world = _moved_world()
    copy = episode_world(SCENES.get("open-palm-tennis-ball"), 3)
    assert not np.array_equal(copy.render_rgb("overview"), world.render_rgb("overview"))
    copy.set_physics_state(world.physics_state())
    assert copy.time_s == world.time_s
    assert np.array_equal(copy.render_rgb("overview"), world.render_rgb("overview"))
    with pytest.raises(SimulationError, match="physics state of shape"):
        copy.set_physics_state(np.zeros(3))


def test_the_painter_process_writes_the_video_and_snapshots(tmp_path):
    import imageio.v3 as iio

    world = _moved_world()
    painter = PainterProcess(SCENES.get("open-palm-tennis-ball"), 3, tmp_path, tmp_path / "v.mp4", "overview", "front")
    for _ in range(4):
        world.step()
        painter.frame(world)
    painter.snapshot(world, "01_reach")
    assert painter.close() == 4
    assert iio.imread(tmp_path / "v.mp4").shape[0] == 4
    assert iio.imread(tmp_path / "images" / "01_reach.png").shape[1] == 4 * 640  # with the close-up


def test_the_close_up_is_the_view_that_sees_most_of_the_object():
    from handoverkit.bench.painter import CLOSE_UP_DISTANCE_M, CLOSE_UP_VIEWS, close_up

    world = episode_world(SCENES.get("pinch-banana"), 0)
    at = world.data.xpos[world.object_body].copy()
    seen = [world.visible_object_px(at, distance_m=CLOSE_UP_DISTANCE_M, azimuth_deg=a, elevation_deg=e)
            for a, e in CLOSE_UP_VIEWS]
    assert max(seen) > 200 and min(seen) < max(seen)  # the views differ; the best shows the banana
    best = CLOSE_UP_VIEWS[int(np.argmax(seen))]
    image = close_up(world, 320, 240)
    assert image.shape == (240, 320, 3)
    np.testing.assert_array_equal(image, world.render_close_up(at, distance_m=CLOSE_UP_DISTANCE_M, azimuth_deg=best[0],
                                                               elevation_deg=best[1], width_px=320, height_px=240))


def test_a_painter_that_fails_says_why(tmp_path):
    world = _moved_world()
    painter = PainterProcess(SCENES.get("open-palm-tennis-ball"), 3, tmp_path, tmp_path / "v.mp4", "no-such-camera", "front")
    painter.frame(world)
    with pytest.raises(HandoverkitError, match="the report's renderer failed: .*no-such-camera"):
        painter.close()


@pytest.mark.episode
def test_a_painter_whose_episode_was_killed_ends_itself(tmp_path):
    """Killed with SIGKILL, the episode's process cannot stop its painter: the painter notices."""
    import os
    import subprocess
    import sys
    import time

    script = (
        "import os, signal, sys\n"
        "from pathlib import Path\n"
        "from handoverkit.bench.painter import PainterProcess\n"
        "from handoverkit.sim.scenes import SCENES\n"
        "if __name__ == '__main__':\n"
        f"    out = Path({str(tmp_path)!r})\n"
        "    p = PainterProcess(SCENES.get('open-palm-tennis-ball'), 0, out, out / 'v.mp4', 'overview', 'front')\n"
        "    print(p._proc.pid, flush=True)\n"
        "    os.kill(os.getpid(), signal.SIGKILL)\n")
    (tmp_path / "episode.py").write_text(script)
    run = subprocess.run([sys.executable, str(tmp_path / "episode.py")], capture_output=True, text=True, timeout=120)
    child = int(run.stdout.split()[0])
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            os.kill(child, 0)
        except ProcessLookupError:
            return
        # a zombie of a reaped-by-init child also counts as ended
        with open(f"/proc/{child}/stat") as f:
            if f.read().split()[2] == "Z":
                return
        time.sleep(0.5)
    raise AssertionError(f"painter {child} still runs a minute after its episode was killed")
