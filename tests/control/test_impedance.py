"""The impedance controller shows the stiffness it was commanded; a guarded descent onto the
giver's open palm stops close to its force threshold."""
import numpy as np
import pytest

from handoverkit.bench.stiffness import measure_tool_stiffness
from handoverkit.control.ik import SiteIK
from handoverkit.control.impedance import CartesianImpedance, GuardedMove, GuardStatus, ImpedanceGains, compliant_z
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose, matrix_to_quat
from handoverkit.sim.config import GiverConfig, HoldType, SceneConfig
from handoverkit.sim.scene import build_scene
from handoverkit.sim.world import SimWorld

PROBE_N = 10.0
GUARD_OVERSHOOT_N = 1.0  # stated bound at a 3 cm/s descent with 200 N/m along the tool z axis


@pytest.mark.parametrize("arm", ["panda", "ur5e", "iiwa7"])
@pytest.mark.sim
def test_measured_stiffness_along_each_tool_axis_is_within_20_percent_of_the_command(arm):
    K = (800.0, 1200.0, 300.0, 60.0, 60.0, 60.0)  # deliberately unequal, compliant along z
    for axis, measured in enumerate(measure_tool_stiffness(arm, K, PROBE_N)):
        assert measured == pytest.approx(K[axis], rel=0.2), f"{arm} tool {'xyz'[axis]}"


@pytest.mark.sim
def test_a_guarded_descent_onto_the_open_palm_stops_near_its_threshold():
    world = SimWorld(build_scene(SceneConfig(effector="soft-hand", object="golf-ball", cameras=(),
                                             giver=GiverConfig(hold=HoldType.OPEN_PALM, object_position_m=(0.5, 0.0, 0.95)))),
                     seed=0)
    m, d = world.model, world.data
    palm = m.body("giver/palm").id
    centre = d.site_xpos[m.site("giver/palm_center").id].copy()
    R_palm = d.xmat[palm].reshape(3, 3)
    normal, fingers = -R_palm[:, 1], R_palm[:, 2]
    z = -normal  # the tool looks down into the palm
    start = Pose(position_m=tuple(centre + 0.10 * normal),
                 quat_wxyz=tuple(matrix_to_quat(np.column_stack([fingers, np.cross(z, fingers), z]))))
    res = SiteIK(m, world.tcp_site, world.arm_joints).solve(start, d.qpos[world.arm_qpos].copy(), d.qpos, max_iters=400)
    assert res.converged
    for _ in range(int(2.0 / world.dt)):
        world.apply_joint_servo(res.q_rad)
        world.step()
    ctl = CartesianImpedance(m, world.tcp_site, world.arm_dofs, world.arm_actuators, compliant_z())
    ctl.posture_rad = res.q_rad
    for _ in range(int(0.5 / world.dt)):
        ctl.apply(d, start)
        world.step()
    tare = world.wrist_force_world_n()
    world.max_human_force_n = 0.0  # from the start of the descent on
    threshold = 5.0
    guard = GuardedMove(start=start, direction=z, distance_m=0.2, speed_mps=0.03, threshold_n=threshold, t0_s=world.time_s)
    after = []
    for _ in range(int(6.0 / world.dt)):
        pushing = float((world.wrist_force_world_n() - tare) @ z)
        ctl.apply(d, guard.target(world.time_s, pushing))
        world.step()
        if guard.status is not GuardStatus.MOVING:
            after.append(pushing)
    assert guard.status is GuardStatus.FORCE_REACHED, "the descent never met the palm"
    assert max(after) <= threshold + GUARD_OVERSHOOT_N
    assert world.max_human_force_n <= threshold + GUARD_OVERSHOOT_N + 1.0  # what the human felt, too
    world.close()


def test_bad_impedance_settings_are_refused():
    with pytest.raises(ConfigError):
        ImpedanceGains(stiffness=(1.0, 2.0))
    with pytest.raises(ConfigError):
        GuardedMove(start=Pose(position_m=(0, 0, 0), quat_wxyz=(1, 0, 0, 0)), direction=np.zeros(3), distance_m=0.1,
                    speed_mps=0.01, threshold_n=5, t0_s=0)
