"""Offscreen renderers sized to their images.

A MuJoCo model carries one offscreen buffer size (handoverkit's scenes: 1920 x 1440, so that any
camera up to that size can render) and a 4096-texel shadow map; every `mujoco.Renderer` allocates
both, 4x multisampled, and clears the whole buffer on every frame. On software OpenGL that costs
about 0.15 s per renderer and a fifth of each 640 x 480 frame. A renderer made here gets a buffer
of its own image size and, where no light casts shadows, no shadow map: the pictures are the same
to the last bit (tests/sim/test_world_servo_render.py).
"""
from __future__ import annotations

import mujoco


def sized_renderer(model: mujoco.MjModel, width_px: int, height_px: int, *, multisample: bool = True) -> mujoco.Renderer:
    """A renderer of `width_px` x `height_px` images; the model's settings are left as they were.

    `multisample=False` for depth and segmentation images, which multisampling does not change
    but slows."""
    g, quality = model.vis.global_, model.vis.quality
    saved = g.offwidth, g.offheight, quality.shadowsize, quality.offsamples
    g.offwidth, g.offheight = width_px, height_px
    quality.shadowsize = saved[2] if model.light_castshadow.any() else 0
    quality.offsamples = saved[3] if multisample else 0
    try:
        return mujoco.Renderer(model, height=height_px, width=width_px)
    finally:
        g.offwidth, g.offheight, quality.shadowsize, quality.offsamples = saved
