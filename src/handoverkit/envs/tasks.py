"""The registered environments: one per seed task, each a default `HandoverEnvConfig` over a scene.

`register_envs()` (run when `handoverkit.envs` is imported) adds each to Gymnasium's registry, so
that `gymnasium.make("handoverkit/ParallelJawHandover-v0")` works after `import handoverkit.envs`,
and `gymnasium.make("handoverkit.envs:handoverkit/ParallelJawHandover-v0")` without it (Gymnasium
imports the module named before the colon). Gymnasium 1.x has no plug-in entry points to load
environments from an installed package, so there is nothing to declare in pyproject.toml.
"""
from __future__ import annotations

from dataclasses import dataclass

from handoverkit.core.registry import Registry
from handoverkit.envs.config import HandoverEnvConfig

NAMESPACE = "handoverkit"
ENTRY_POINT = "handoverkit.envs.env:HandoverEnv"


@dataclass(frozen=True, kw_only=True)
class EnvTask:
    env_id: str  # what gymnasium.make takes
    summary: str  # one line for docs/gym.md and `handoverkit.envs.ENV_TASKS`
    config: HandoverEnvConfig


ENV_TASKS: Registry[EnvTask] = Registry("environment")


def _add(name: str, summary: str, config: HandoverEnvConfig) -> None:
    env_id = f"{NAMESPACE}/{name}-v0"
    ENV_TASKS.add(env_id, EnvTask(env_id=env_id, summary=summary, config=config))


# The cameras each seed's pipeline reads (pipelines/): fed-hanet's wrist camera and the front scene
# camera of its multi-view variant; the soft seed's Kinect above the palm; the dexterous seed's low-
# and high-precision pair; the robot-to-human table camera. Each task has the wrist camera or a second view.
_add("ParallelJawHandover", "human to robot, Panda with the parallel jaw; the giver pinches a banana (pinch-banana)",
     HandoverEnvConfig(scene="pinch-banana", cameras=("wrist", "front")))
_add("SoftHandover", "human to robot, Panda with the soft hand; a tennis ball on the giver's open palm "
     "(open-palm-tennis-ball, the main job's scene)",
     HandoverEnvConfig(scene="open-palm-tennis-ball", cameras=("palm-kinect", "wrist"), max_episode_s=20.0))
_add("DexterousHandover", "human to robot, UR5e with the 20-joint hand; a multi-finger offer of a tennis ball "
     "(dexterous-ur5e-tennis-ball, the dexterous seed's set-up)",
     HandoverEnvConfig(scene="dexterous-ur5e-tennis-ball", cameras=("dex-low", "dex-high"), render_camera="dex-low"))
_add("RobotToHuman", "robot to human, Panda with the parallel jaw; take the hammer from the table and present it, "
     "handle first, to the receiver (robot-to-human-hammer)",
     HandoverEnvConfig(scene="robot-to-human-hammer", cameras=("table", "wrist"), max_episode_s=20.0))


def register_envs() -> None:
    """Adds every task to Gymnasium's registry; a second call (a re-import) changes nothing."""
    import gymnasium

    for env_id in ENV_TASKS:
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=ENTRY_POINT, kwargs={"task": env_id},
                               disable_env_checker=False)


__all__ = ["ENV_TASKS", "EnvTask", "register_envs"]
