"""Gymnasium environments over the handover scenes (docs/gym.md).

Importing this package registers them with Gymnasium:

    import gymnasium
    import handoverkit.envs  # noqa: F401

    env = gymnasium.make("handoverkit/ParallelJawHandover-v0", image_width_px=64)
    obs, info = env.reset(seed=0)

(or, without the import, `gymnasium.make("handoverkit.envs:handoverkit/ParallelJawHandover-v0")`).
The environments are a bench-like layer: they build MuJoCo worlds and judge from their truth, and
the agent sees only what the Robot reports.
"""
from __future__ import annotations

from handoverkit.envs.config import HandoverEnvConfig, RewardConfig
from handoverkit.envs.env import HandoverEnv
from handoverkit.envs.tasks import ENV_TASKS, EnvTask, register_envs

register_envs()

__all__ = ["ENV_TASKS", "EnvTask", "HandoverEnv", "HandoverEnvConfig", "RewardConfig", "register_envs"]
