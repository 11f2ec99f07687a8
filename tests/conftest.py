"""Loaded before any test module: handoverkit sets MUJOCO_GL (headless EGL) before MuJoCo is
first imported, whichever test module pytest collects first."""
import handoverkit  # noqa: F401
