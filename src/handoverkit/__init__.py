"""handoverkit: vision-based human-robot object handovers, simulated in MuJoCo by default.

The public API, importable from the top level (each loads its module on first use):

    from handoverkit import SCENES, compose, build_scene, SimWorld, EpisodeSpec, run_episode, POLICIES
    world = SimWorld(build_scene(SCENES.get("pinch-banana")), seed=0)
    outcome = run_episode(EpisodeSpec(scene_name="pinch-banana", scene=SCENES.get("pinch-banana"), seed=0),
                          POLICIES.get("oracle-parallel-jaw"))
"""
from __future__ import annotations

import os
from importlib import import_module

# Headless rendering: EGL on the CPU (Mesa) unless the user chose otherwise. It must be set
# before MuJoCo is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
# numpy's OpenBLAS runs the control loop's 7 x 7 inverses and solves on a thread pool of its own;
# with other work on the cores those threads wait for each other: one episode of the soft
# strategy took 33 s of wall time instead of 5.6 s beside a two-worker run (docs/scaling.md).
# Set before numpy is first imported; a user's own setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"

_PUBLIC = {
    "HandoverkitError": "handoverkit.core.errors",
    "Pose": "handoverkit.core.geometry",
    "RGBDFrame": "handoverkit.core.camera",
    "EpisodeOutcome": "handoverkit.core.outcomes",
    "EpisodeStatus": "handoverkit.core.outcomes",
    "SceneConfig": "handoverkit.sim.config",
    "GiverConfig": "handoverkit.sim.config",
    "SCENES": "handoverkit.sim.scenes",
    "compose": "handoverkit.sim.scenes",
    "build_scene": "handoverkit.sim.scene",
    "SimWorld": "handoverkit.sim.world",
    "SOURCES": "handoverkit.sensors.sources",
    "run_chain": "handoverkit.perception.chain",
    "ChainConfig": "handoverkit.perception.chain",
    "MediaPipeHands": "handoverkit.perception.hands_mediapipe",
    "SimCameraSource": "handoverkit.sensors.sim_source",
    "RecordedFolderSource": "handoverkit.sensors.recorded",
    "make_segmenter": "handoverkit.perception.segmenter",
    "HandoverSpine": "handoverkit.control.handover",
    "HandoverStrategy": "handoverkit.control.handover",
    "Robot": "handoverkit.control.robots.base",
    "SimRobot": "handoverkit.control.robots.sim",
    "PIPELINES": "handoverkit.pipelines",
    "POLICIES": "handoverkit.bench.policies",
    "EpisodeSpec": "handoverkit.bench.episode",
    "run_episode": "handoverkit.bench.episode",
}
__all__ = ["__version__", *_PUBLIC]


def __getattr__(name: str):
    if name in _PUBLIC:
        return getattr(import_module(_PUBLIC[name]), name)
    raise AttributeError(f"module 'handoverkit' has no attribute {name!r}")
