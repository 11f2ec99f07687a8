import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split

import numpy as np
import pytest

from handoverkit.core.errors import SensorError, UnknownNameError
from handoverkit.sensors.base import CameraSource
from handoverkit.sensors.recorded import write_recorded_frame
from handoverkit.sensors.sources import SOURCES


def test_registry_names_and_unknown_name():
    assert set(SOURCES.names()) == {"sim", "recorded", "realsense"}
    with pytest.raises(UnknownNameError, match="accepted: realsense, recorded, sim"):
        SOURCES.get("kinect")


def test_realsense_without_pyrealsense2_says_how_to_install():
    try:
        import pyrealsense2  # noqa: F401
        pytest.skip("pyrealsense2 is installed here; the missing-package error cannot be tested")
    except ImportError:
        pass
    with pytest.raises(SensorError, match="pyrealsense2"):
        SOURCES.get("realsense")()


@pytest.mark.sim
def test_sim_source_renders_and_writes_an_example_recording(tmp_path):
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.scenes import SCENES
    from handoverkit.sim.world import SimWorld

    world = SimWorld(build_scene(SCENES.get("open-palm-golf-ball")), seed=0)
    try:
        with pytest.raises(UnknownNameError, match="front"):
            SOURCES.get("sim")(world=world, camera_name="nope")
        src = SOURCES.get("sim")(world=world, camera_name="side", noise=False)
        assert isinstance(src, CameraSource)
        frame = src.read()
        assert frame.rgb.shape == (480, 640, 3) and frame.camera_name == "side"
        valid = frame.depth_m > 0
        assert valid.mean() > 0.4 and 0.3 < np.median(frame.depth_m[valid]) < 3.0
        write_recorded_frame(tmp_path, frame, 0)
        back = SOURCES.get("recorded")(folder=tmp_path).read()
        assert np.array_equal(back.rgb, frame.rgb) and np.abs(back.depth_m - frame.depth_m).max() < 6e-4
        src.close()
        with pytest.raises(SensorError, match="closed"):
            src.read()
    finally:
        world.close()
