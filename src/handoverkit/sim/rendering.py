"""Offscreen renderers sized to their images, sharing one OpenGL context.

A MuJoCo model carries one offscreen buffer size (handoverkit's scenes: 1920 x 1440, so that any
camera up to that size can render) and a 4096-texel shadow map; every `mujoco.Renderer` allocates
both, 4x multisampled, and clears the whole buffer on every frame. On software OpenGL that costs
about 0.15 s per renderer and a fifth of each 640 x 480 frame. A renderer made here gets a buffer
of its own image size and, where no light casts shadows, no shadow map.

Each `mujoco.Renderer` also makes its own OpenGL context, and the first use of a new context
costs about 0.2 s on Mesa's software rasteriser: with EGL (handoverkit's default) the renderers
made here share one context per process, each binding its own framebuffer before it draws.
The pictures are the same to the last bit (tests/sim/test_world_servo_render.py).
"""
from __future__ import annotations

import contextlib
import os

import mujoco
import numpy as np
from mujoco.rendering.classic import gl_context

_OFFSCREEN = mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value


class _SharedContext:
    """The process's one EGL context, in the shape `mujoco.Renderer` expects of its own; freeing
    it is a no-op (it lives as long as the process)."""

    _instance: _SharedContext | None = None

    def __init__(self) -> None:
        self._gl = gl_context.GLContext(64, 64)  # EGL draws into each renderer's framebuffer, not this surface

    @classmethod
    def get(cls) -> _SharedContext:
        if cls._instance is None:
            cls._instance = cls()
        return cls._instance

    def make_current(self) -> None:
        self._gl.make_current()

    def as_current(self) -> contextlib.AbstractContextManager[None]:
        # MuJoCo's own: it does nothing once the display is gone (a renderer freed at exit)
        return self._gl.as_current()

    def free(self) -> None:
        pass


class _SharedContextRenderer(mujoco.Renderer):
    def render(self, *, out: np.ndarray | None = None) -> np.ndarray:
        if self._mjr_context is not None:  # (a closed renderer: the base class raises)
            self._gl_context.make_current()
            mujoco.mjr_setBuffer(_OFFSCREEN, self._mjr_context)  # the last renderer may have bound its own
        return super().render(out=out)


def _share_context() -> bool:
    return os.environ.get("MUJOCO_GL", "").lower() == "egl" and gl_context.GLContext is not None


def sized_renderer(model: mujoco.MjModel, width_px: int, height_px: int, *, multisample: bool = True) -> mujoco.Renderer:
    """A renderer of `width_px` x `height_px` images; the model's settings are left as they were.

    `multisample=False` for depth and segmentation images, which multisampling does not change
    but slows."""
    g, quality = model.vis.global_, model.vis.quality
    saved = g.offwidth, g.offheight, quality.shadowsize, quality.offsamples
    g.offwidth, g.offheight = width_px, height_px
    quality.shadowsize = saved[2] if model.light_castshadow.any() else 0
    quality.offsamples = saved[3] if multisample else 0
    own_context = gl_context.GLContext
    try:
        if not _share_context():
            return mujoco.Renderer(model, height=height_px, width=width_px)
        # mujoco.Renderer makes its context from this module attribute; a factory (not a class)
        # is used as it is. Restored at once: nothing else in the process sees the swap.
        shared = _SharedContext.get()
        gl_context.GLContext = lambda *_: shared
        return _SharedContextRenderer(model, height=height_px, width=width_px)
    finally:
        gl_context.GLContext = own_context
        g.offwidth, g.offheight, quality.shadowsize, quality.offsamples = saved
