"""`HandoverEnv`: one handover scene as a Gymnasium environment, judged as the benchmark judges.

The agent plays the part a pipeline plays in an episode (bench/episode.py): it sees what the
`SimRobot` reports and commands it (envs/observation.py, envs/action.py); the episode ends in one
of the protocol's statuses, decided from the simulator's truth by the same judges
(bench/judges/human_to_robot.py, bench/judges/robot_to_human.py), checked after every physics step:

- success, object_drop, wrong_orientation (robot to human): terminated, with that status's reward;
- human_contact: the force on a person above the scene's limit. The arm is stopped in the
  physics step that saw it (no motion is applied after it) and the episode terminates with the
  large `reward.human_contact` penalty; stepping again raises `EpisodeEndedError`;
- timeout: `max_episode_s` simulated seconds, or the physics diverged: truncated.

Each `reset` builds the scene afresh with an offer drawn for the episode's seed, as the
benchmark's episodes are (`bench.episode.episode_world`); `options={"episode_seed": k}` gives the
world of the benchmark's episode k on this scene (the same offer; camera noise is drawn as the
frames are read, so it follows the reads).
"""
from __future__ import annotations

from dataclasses import replace
from typing import Any

import gymnasium
import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.bench.episode import episode_world
from handoverkit.bench.judges.human_to_robot import HumanToRobotJudge
from handoverkit.bench.judges.robot_to_human import RobotToHumanJudge
from handoverkit.control.handover import PolicyReport
from handoverkit.control.robots.sim import SimRobot
from handoverkit.core.errors import ConfigError, EpisodeEndedError, SimulationError, UnknownNameError
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.envs.action import Actuator
from handoverkit.envs.config import HandoverEnvConfig, env_config
from handoverkit.envs.observation import ObservationReader
from handoverkit.envs.shaping import Potential
from handoverkit.envs.tasks import ENV_TASKS
from handoverkit.sim.config import SceneConfig
from handoverkit.sim.rendering import sized_renderer
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import SimWorld

RENDER_MODES = ("rgb_array",)
RESET_OPTIONS = ("episode_seed",)


class HandoverEnv(gymnasium.Env[dict[str, NDArray], NDArray[np.float32]]):
    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 20}

    def __init__(self, task: str | None = None, *, render_mode: str | None = None,
                 config: HandoverEnvConfig | None = None, **options: Any) -> None:
        """`task`: a registered environment id (its defaults); `config` instead of them; `options`:
        fields of `HandoverEnvConfig` to change (`reward` may be a dict of `RewardConfig` fields)."""
        base = config if config is not None else (ENV_TASKS.get(task).config if task is not None else HandoverEnvConfig())
        self.config = cfg = env_config(base, options)
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ConfigError(f"render_mode must be one of {', '.join(RENDER_MODES)} or None, got {render_mode!r}")
        self.render_mode = render_mode
        self.scene_config = _scene_with_cameras(cfg)
        self._world: SimWorld | None = None
        self._robot: SimRobot | None = None
        self._renderer: mujoco.Renderer | None = None
        self._ended: str | None = None  # why the episode ended, until the next reset
        self._new_world(0)  # the spaces depend on the arm, the hand and the camera images
        world, robot = self._live()
        step_s = world.dt
        self.substeps = round(cfg.control_period_s / step_s)
        if abs(self.substeps * step_s - cfg.control_period_s) > 1e-9:
            raise ConfigError(f"control_period_s must be a whole number of the scene's {step_s * 1e3:g} ms physics "
                              f"steps, got {cfg.control_period_s} s")
        shapes = {n: (world.camera(n).intrinsics.height_px, world.camera(n).intrinsics.width_px) for n in cfg.cameras}
        self._reader = ObservationReader(robot, shapes, depth=cfg.depth)
        self._actuator = Actuator(robot, cfg)
        self.observation_space = self._reader.space
        self.action_space = self._actuator.space
        self.metadata = {**self.metadata, "render_fps": round(1.0 / cfg.control_period_s)}
        self.episode_seed = 0
        self._ended = "the environment has not been reset"

    # ---- gymnasium ---------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, NDArray], dict[str, Any]]:
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ConfigError(f"unknown reset option(s) {', '.join(unknown)}; accepted: {', '.join(RESET_OPTIONS)}")
        if "episode_seed" in options:
            k = options["episode_seed"]
            if not isinstance(k, int | np.integer) or isinstance(k, bool) or not 0 <= k < 2**31:
                raise ConfigError(f"episode_seed must be a whole number in [0, 2**31), got {k!r}")
            self.episode_seed = int(k)
        else:
            self.episode_seed = int(self.np_random.integers(2**31))
        self._new_world(self.episode_seed)
        world, robot = self._live()
        robot.set_wrist_tare(robot.raw_wrist_force_n())  # at rest in free space: the wrench reads contact only
        self._actuator.reset(robot)
        self._judge = RobotToHumanJudge(world) if world.scene.config.giver is None else HumanToRobotJudge(world)
        # The agent has no "delivered, holding still" signal of its own, as the spine has: the judges see
        # it as always finished, so success is the held object in the goal region (the receiver holding it).
        self._report = PolicyReport(finished=True)
        self._potential = Potential(world)
        self._phi = self._potential()
        self._ended = None
        self._obs = self._reader.read(robot)
        return self._obs, self._info(None, "", 0.0)

    def step(self, action: NDArray) -> tuple[dict[str, NDArray], float, bool, bool, dict[str, Any]]:
        if self._ended is not None:
            raise EpisodeEndedError(f"the episode has ended ({self._ended}); call reset() before step()")
        world, robot = self._live()
        cfg = self.config
        self._actuator.begin(robot, action)
        limit = world.scene.config.contact_force_limit_n
        status: EpisodeStatus | None = None
        reason, peak_n, t0, diverged = "", 0.0, world.time_s, False
        for _ in range(self.substeps):
            self._actuator.tick(robot)
            try:
                robot.tick()
            except SimulationError as exc:  # counted as the benchmark counts it: a timeout
                status, reason, diverged = EpisodeStatus.TIMEOUT, f"simulation diverged: {exc}", True
                break
            force = world.human_contact_force_n()
            peak_n = max(peak_n, force)
            if force > limit:
                robot.stop()  # the safety stop, in the physics step that saw the force: no motion after it
                status, reason = EpisodeStatus.HUMAN_CONTACT, f"contact force on the human {force:.0f} N > {limit:.0f} N"
                break
            ended = self._judge.step(self._report)
            if ended is not None:
                status, reason = ended
                break
        if status is None and world.time_s >= cfg.max_episode_s - 1e-9:
            status, reason = EpisodeStatus.TIMEOUT, f"no outcome after {cfg.max_episode_s:g} simulated seconds"
        reward = self._reward(status, world.time_s - t0, shaped=not diverged)
        if not diverged:  # a diverged state renders nothing sensible: the last observation stands
            self._obs = self._reader.read(robot)
        terminated = status is not None and status is not EpisodeStatus.TIMEOUT
        truncated = status is EpisodeStatus.TIMEOUT
        if status is not None:
            self._ended = f"{status.value}: {reason}"
        return self._obs, reward, terminated, truncated, self._info(status, reason, peak_n)

    def render(self) -> NDArray[np.uint8] | None:  # rgb_array only
        if self.render_mode is None:
            return None
        world, _ = self._live()
        if self._renderer is None:
            intr = world.camera(self.config.render_camera).intrinsics
            height = max(1, round(self.config.render_width_px * intr.height_px / intr.width_px))
            self._renderer = sized_renderer(world.model, self.config.render_width_px, height)
        self._renderer.update_scene(world.data, camera=world.camera(self.config.render_camera).mj_name)
        image: NDArray[np.uint8] = self._renderer.render().copy()
        return image

    def close(self) -> None:
        self._close_world()
        self._ended = "the environment is closed"
        super().close()

    # ---- the episode ---------------------------------------------------------------------------
    def _reward(self, status: EpisodeStatus | None, elapsed_s: float, *, shaped: bool) -> float:
        r = self.config.reward
        reward = -r.time_penalty_per_s * elapsed_s
        if shaped:
            phi = self._potential()
            reward += r.shaping * (phi - self._phi)
            self._phi = phi
        if status is not None:
            reward += getattr(r, status.value, 0.0)  # the reward config names its statuses as EpisodeStatus does
        return float(reward)

    def _info(self, status: EpisodeStatus | None, reason: str, peak_n: float) -> dict[str, Any]:
        world, _ = self._live()
        return {"status": status.value if status is not None else "", "reason": reason,
                "is_success": status is EpisodeStatus.SUCCESS, "sim_time_s": round(world.time_s, 6),
                "human_force_n": peak_n, "max_human_force_n": world.max_human_force_n,
                "robot_holds_object": world.robot_holds_object(), "episode_seed": self.episode_seed}

    def _new_world(self, seed: int) -> None:
        self._close_world()
        self._world = episode_world(self.scene_config, seed)
        self._robot = SimRobot(self._world, camera_noise=self.config.camera_noise)

    def _live(self) -> tuple[SimWorld, SimRobot]:
        if self._world is None or self._robot is None:
            raise EpisodeEndedError("the environment is closed; make a new one")
        return self._world, self._robot

    def _close_world(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._robot is not None:
            self._robot.close()
        if self._world is not None:
            self._world.close()
        self._world = self._robot = None


def _scene_with_cameras(cfg: HandoverEnvConfig) -> SceneConfig:
    """The registered scene with the observed cameras rendered at the configured width; unknown
    scene or camera names fail here, listing the accepted ones."""
    scene = SCENES.get(cfg.scene)
    names = [c.name for c in scene.cameras]
    for name in (*cfg.cameras, cfg.render_camera):
        if name not in names:
            raise UnknownNameError(f"camera of scene {cfg.scene!r}", name, names)
    return replace(scene, cameras=tuple(replace(c, width_px=cfg.image_width_px) if c.name in cfg.cameras else c
                                        for c in scene.cameras))


__all__ = ["HandoverEnv"]
