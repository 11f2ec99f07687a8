"""The world's per-period shortcuts give MuJoCo's own answers: the arm's inertia block read from
the sparse matrix, and renderers whose offscreen buffer is sized to their images (depth and
segmentation without multisampling)."""
import mujoco
import numpy as np
import pytest

from handoverkit.bench.episode import episode_world
from handoverkit.sim.scenes import SCENES

pytestmark = pytest.mark.sim


@pytest.mark.parametrize("scene", ["open-palm-tennis-ball", "pinch-banana"])
def test_the_servo_reads_the_same_inertia_block_as_mj_fullM(scene):
    world = episode_world(SCENES.get(scene), 0)
    m, d = world.model, world.data
    for _ in range(30):
        world.step()
        dense = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, dense)
        assert np.array_equal(d.M[world._arm_inertia_index], dense[np.ix_(world.arm_dofs, world.arm_dofs)])


def test_a_renderer_sized_to_its_images_renders_the_same_pictures():
    world = episode_world(SCENES.get("open-palm-tennis-ball"), 0)
    for _ in range(50):
        world.step()
    for cam in world.scene.cameras:
        name, intr = cam.mount.name, cam.intrinsics
        frame, seg = world.render(name, noise=False, segmentation=True)
        with mujoco.Renderer(world.model, height=intr.height_px, width=intr.width_px) as ref:  # the model's 1920 x 1440 buffer
            ref.update_scene(world.data, camera=cam.mj_name)
            rgb = ref.render().copy()
            ref.enable_depth_rendering()
            ref.update_scene(world.data, camera=cam.mj_name)
            depth = ref.render().astype(np.float32)
            ref.disable_depth_rendering()
            ref.enable_segmentation_rendering()
            ref.update_scene(world.data, camera=cam.mj_name)
            raw = ref.render()
        depth[depth > cam.model.depth_max_m * 2] = 0.0
        assert np.array_equal(frame.rgb, rgb), name
        assert np.array_equal(frame.depth_m, depth), name
        assert np.array_equal(seg, np.where(raw[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), raw[..., 0], -1)), name
    g, quality = world.model.vis.global_, world.model.vis.quality  # the model itself is left as it was
    assert (g.offwidth, g.offheight, quality.offsamples, quality.shadowsize) == (1920, 1440, 4, 4096)


def test_renderers_of_two_worlds_drawn_in_turn_keep_their_own_pictures():
    # With EGL every renderer of the process shares one OpenGL context (sim/rendering.py): each
    # must bind its own framebuffer, whoever drew last.
    from handoverkit.sim.rendering import sized_renderer

    worlds = [episode_world(SCENES.get(name), 0) for name in ("open-palm-tennis-ball", "pinch-banana")]
    pairs = []
    for world in worlds:
        cam = world.scene.cameras[0]
        w, h = cam.intrinsics.width_px, cam.intrinsics.height_px
        pairs.append((world, cam, sized_renderer(world.model, w, h), mujoco.Renderer(world.model, height=h, width=w)))
    for _ in range(2):
        for world, cam, shared, own in pairs:
            for r in (shared, own):
                r.update_scene(world.data, camera=cam.mj_name)
            assert np.array_equal(shared.render(), own.render())
            world.step()
    for _, _, shared, own in pairs:
        shared.close()
        own.close()
    with pytest.raises(RuntimeError):
        pairs[0][2].render()


def test_a_process_that_leaves_its_renderers_open_exits_without_noise():
    # Renderers freed at interpreter exit, after EGL's display is gone, must not print tracebacks.
    import subprocess
    import sys

    code = ("import handoverkit\nfrom handoverkit.bench.episode import episode_world\n"
            "from handoverkit.sim.scenes import SCENES\n"
            "w = episode_world(SCENES.get('open-palm-tennis-ball'), 0)\n"
            "w.render(w.scene.cameras[0].mount.name, segmentation=True)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr, r.stderr[-2000:]
