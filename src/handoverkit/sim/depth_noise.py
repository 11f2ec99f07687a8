"""Depth-sensor noise: turns a perfect rendered depth image into what a real RGB-D camera reports.

Everything here is vectorised numpy (no OpenCV, no per-pixel Python) so that it can run on every
simulated frame: about 5-10 ms for 640x480 on a slow CPU core. Pixels without a reading are 0,
the convention of `RGBDFrame.depth_m`.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError, SensorError

# A jump this large between neighbouring pixels is a depth discontinuity, not a slanted surface:
# at 2 m and fx=525 a pixel spans 4 mm, so even a 80-degree slant changes depth by only ~2 cm.
_EDGE_JUMP_M = 0.03
# Lateral jitter is clipped so the padded gather stays in bounds; 3 px is > 3 sigma of any model.
_MAX_LATERAL_PX = 3
# Random holes are drawn on a half-resolution grid and blurred there: cheap, and it makes holes
# come in blobs of ~10 px as on real sensors instead of salt-and-pepper.
_HOLE_DOWNSAMPLE = 2
_HOLE_BLUR_RADIUS = 2


@dataclass(frozen=True, kw_only=True)
class DepthNoiseParams:
    """Parameters of the depth noise model; every default is "no effect", so `DepthNoiseParams()`
    is a perfect sensor.

    Axial sigma(z) = base + quad * (z - z0)^2 + rel * z (metres): one form that covers
    Kinect-v1-style quadratic growth (Nguyen et al. 2012), stereo z^2 growth (z0 = 0) and ToF
    roughly-linear growth. When `disparity_quant` is set, sigma(z) is the *total* observed
    spread, quantisation included, because that is how the literature measured it.
    """

    axial_sigma_base_m: float = 0.0
    axial_sigma_quad_m: float = 0.0  # coefficient of (z - z0)^2, metres per square metre
    axial_z0_m: float = 0.0
    axial_sigma_rel: float = 0.0  # fraction of z
    lateral_sigma_px: float = 0.0  # std of the pixel a reading is taken from
    disparity_quant: bool = False  # depth comes from disparity in steps of disparity_step_px
    baseline_m: float = 0.0  # projector/camera or stereo baseline, only used for quantisation
    focal_px: float = 0.0  # focal length of the native sensor, only used for quantisation
    disparity_step_px: float = 0.125
    hole_prob_dark_or_shiny: float = 0.0  # chance a pixel on a dark or shiny surface is missing
    hole_prob_random: float = 0.0
    edge_interp_px: int = 0  # half-width of the band of mixed (flying) pixels at discontinuities
    edge_dropout_prob: float = 0.0  # chance a pixel in that band is missing

    def __post_init__(self) -> None:
        for name in ("axial_sigma_base_m", "axial_sigma_quad_m", "axial_z0_m", "axial_sigma_rel",
                     "lateral_sigma_px"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ConfigError(f"{name} must be a finite value >= 0, got {value}")
        for name in ("hole_prob_dark_or_shiny", "hole_prob_random", "edge_dropout_prob"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ConfigError(f"{name} is a probability and must lie in [0, 1], got {value}")
        if not (isinstance(self.edge_interp_px, int) and self.edge_interp_px >= 0):
            raise ConfigError(f"edge_interp_px must be an int >= 0, got {self.edge_interp_px!r}")
        if self.disparity_quant and not (self.baseline_m > 0 and self.focal_px > 0
                                         and self.disparity_step_px > 0):
            raise ConfigError("disparity_quant needs baseline_m, focal_px and disparity_step_px > 0, got "
                              f"{self.baseline_m}, {self.focal_px}, {self.disparity_step_px}")

    def sigma_axial_m(self, z_m: NDArray | float) -> NDArray | float:
        """Model standard deviation of the reported depth at true depth z (metres)."""
        return (self.axial_sigma_base_m + self.axial_sigma_quad_m * (z_m - self.axial_z0_m) ** 2
                + self.axial_sigma_rel * z_m)

    def quant_step_m(self, z_m: NDArray | float) -> NDArray | float:
        """Depth step between adjacent disparity levels at z (0 without quantisation)."""
        if not self.disparity_quant:
            return 0.0 * z_m
        return z_m ** 2 * self.disparity_step_px / (self.focal_px * self.baseline_m)


NO_NOISE = DepthNoiseParams()


def ideal(depth_m: NDArray, *, depth_min_m: float, depth_max_m: float) -> NDArray[np.float32]:
    """What a perfect sensor with this working range reports: the input, 0 outside the range."""
    return apply_depth_noise(depth_m, NO_NOISE, np.random.default_rng(0),
                             depth_min_m=depth_min_m, depth_max_m=depth_max_m)


def apply_depth_noise(depth_m: NDArray, params: DepthNoiseParams, rng: np.random.Generator, *,
                      dark_or_shiny_mask: NDArray[np.bool_] | None = None,
                      depth_min_m: float, depth_max_m: float) -> NDArray[np.float32]:
    """Return a noisy float32 copy of `depth_m` (H x W metres, 0 = no reading); input untouched.

    Order follows the physics: mixed pixels form at discontinuities, the reading is taken from a
    slightly wrong pixel (lateral), then perturbed along the ray (axial), then quantised in
    disparity, then dropped where the sensor gets no usable signal.
    """
    z = _checked_depth(depth_m)
    if not 0.0 <= depth_min_m < depth_max_m:
        raise ConfigError(f"depth range must satisfy 0 <= min < max, got [{depth_min_m}, {depth_max_m}]")
    mask = _checked_mask(dark_or_shiny_mask, z.shape)
    z[(z < depth_min_m) | (z > depth_max_m)] = 0.0  # the sensor cannot see it at all

    if params.edge_interp_px > 0 or params.edge_dropout_prob > 0:
        _mix_edges(z, params, rng)
    if params.lateral_sigma_px > 0:
        z = _lateral_jitter(z, params.lateral_sigma_px, rng)
    valid = z > 0
    if params.axial_sigma_base_m > 0 or params.axial_sigma_quad_m > 0 or params.axial_sigma_rel > 0:
        sigma = params.sigma_axial_m(z)
        if params.disparity_quant:
            # Remove the spread quantisation adds (step^2 / 12) so the total matches sigma(z).
            var = sigma * sigma - params.quant_step_m(z) ** 2 / 12.0
            sigma = np.sqrt(np.maximum(var, 0.0))
        z += sigma * _standard_normal(rng, z.shape)
    if params.disparity_quant:
        fb = params.focal_px * params.baseline_m
        step = params.disparity_step_px
        with np.errstate(divide="ignore"):
            disparity = np.round(fb / z / step) * step
            z = (fb / np.maximum(disparity, step)).astype(np.float32)
    z[~valid | (z < depth_min_m) | (z > depth_max_m)] = 0.0

    if mask is not None and params.hole_prob_dark_or_shiny > 0:
        idx = np.flatnonzero(mask)
        z.reshape(-1)[idx[_bernoulli(rng, idx.size, params.hole_prob_dark_or_shiny)]] = 0.0
    if params.hole_prob_random > 0:
        z[_clustered_holes(z.shape, params.hole_prob_random, rng)] = 0.0
    return z


def _checked_depth(depth_m: NDArray) -> NDArray[np.float32]:
    depth = np.asarray(depth_m)
    if depth.ndim != 2 or not np.issubdtype(depth.dtype, np.floating):
        raise SensorError(f"depth must be an H x W float image, got shape {depth.shape} {depth.dtype}")
    if not np.isfinite(depth).all():
        n_nan = int(np.isnan(depth).sum())
        n_inf = int(np.isinf(depth).sum())
        raise SensorError(f"depth contains {n_nan} NaN and {n_inf} infinite values; "
                          "use 0 for pixels without a reading")
    if depth.size and depth.min() < 0:
        raise SensorError(f"depth contains {int((depth < 0).sum())} negative values "
                          f"(min {float(depth.min()):.3f} m); use 0 for pixels without a reading")
    return depth.astype(np.float32, copy=True)


def _checked_mask(mask: NDArray | None, shape: tuple[int, ...]) -> NDArray[np.bool_] | None:
    if mask is None:
        return None
    mask = np.asarray(mask)
    if mask.shape != shape:
        raise SensorError(f"dark_or_shiny_mask must be {shape[0]}x{shape[1]}, got {mask.shape}")
    return mask.astype(bool, copy=False)


def _bernoulli(rng: np.random.Generator, n: int, p: float) -> NDArray[np.bool_]:
    # 16-bit integers are ~4x cheaper to draw than float64 and resolve p to 1.5e-5.
    bits = np.frombuffer(rng.bytes(2 * n), dtype=np.uint16)
    return bits < round(p * 65536)


def _box_sum(a: NDArray[np.float32], r: int) -> NDArray[np.float32]:
    """Sum over a (2r+1)^2 window, zero outside the image; separable running sums, O(1) in r."""
    out = a
    for axis in (1, 0):
        pad = [(0, 0), (0, 0)]
        pad[axis] = (r + 1, r)
        c = np.cumsum(np.pad(out, pad), axis=axis, dtype=np.float64)
        hi = [slice(None), slice(None)]
        lo = [slice(None), slice(None)]
        hi[axis], lo[axis] = slice(2 * r + 1, None), slice(None, -2 * r - 1)
        out = (c[tuple(hi)] - c[tuple(lo)]).astype(np.float32)
    return out


def _dilate(m: NDArray[np.bool_], r: int) -> NDArray[np.bool_]:
    out = m.copy()
    for k in range(1, r + 1):  # rows then columns: a (2r+1)^2 square, 4r shifted ORs in all
        out[:, k:] |= m[:, :-k]
        out[:, :-k] |= m[:, k:]
    rows = out.copy()
    for k in range(1, r + 1):
        out[k:, :] |= rows[:-k, :]
        out[:-k, :] |= rows[k:, :]
    return out


def _mix_edges(z: NDArray[np.float32], params: DepthNoiseParams, rng: np.random.Generator) -> None:
    """In place: pixels near depth jumps read a mix of the two surfaces, some read nothing.

    A ToF or stereo pixel straddling an edge averages both surfaces, so its depth lies between
    them ("flying pixels"). Each band pixel is blended by a random weight with a random pixel
    of its neighbourhood: near the edge that neighbour is often across it, so values spread
    along the ray between foreground and background, thinning out with distance as in real
    point clouds. This costs one gather over the band instead of a full-image blur.
    """
    h, w = z.shape
    valid = z > 0
    jump_x = (np.abs(z[:, 1:] - z[:, :-1]) > _EDGE_JUMP_M) & valid[:, 1:] & valid[:, :-1]
    jump_y = (np.abs(z[1:, :] - z[:-1, :]) > _EDGE_JUMP_M) & valid[1:, :] & valid[:-1, :]
    edge = np.zeros_like(valid)
    edge[:, 1:] |= jump_x
    edge[:, :-1] |= jump_x
    edge[1:, :] |= jump_y
    edge[:-1, :] |= jump_y
    if not edge.any():
        return
    band = _dilate(edge, params.edge_interp_px) & valid
    idx = np.flatnonzero(band)
    flat = z.reshape(-1)
    if params.edge_interp_px > 0:
        reach = params.edge_interp_px + 1  # one pixel past the band, so the far surface is seen
        dy, dx = rng.integers(-reach, reach + 1, size=(2, idx.size))
        ys = np.clip(idx // w + dy, 0, h - 1)
        xs = np.clip(idx % w + dx, 0, w - 1)
        other = flat[ys * w + xs]  # gathered before any write, so blends use the clean depth
        own = flat[idx]
        mix = rng.random(idx.size, dtype=np.float32)
        flat[idx] = np.where(other > 0, own + mix * (other - own), own)
    if params.edge_dropout_prob > 0:
        flat[idx[_bernoulli(rng, idx.size, params.edge_dropout_prob)]] = 0.0


@functools.lru_cache(maxsize=1)
def _normal_table() -> NDArray[np.float32]:
    """Standard-normal quantiles at 2^16 equally likely levels (|x| <= 4.3).

    Looking 16 random bits up in this table is ~4x faster than `standard_normal` and its
    truncation and discreteness are far below anything a depth sensor model can resolve.
    """
    inv = NormalDist().inv_cdf
    table = np.array([inv((k + 0.5) / 65536) for k in range(65536)], dtype=np.float32)
    table.setflags(write=False)
    return table


def _standard_normal(rng: np.random.Generator, shape: tuple[int, ...]) -> NDArray[np.float32]:
    bits = np.frombuffer(rng.bytes(2 * int(np.prod(shape))), dtype=np.uint16)
    return np.take(_normal_table(), bits).reshape(shape)


@functools.lru_cache(maxsize=16)
def _offset_table(sigma_px: float, padded_width: int) -> NDArray[np.intp]:
    """Flat-index offset for every 16-bit random value: low byte picks dx, high byte dy."""
    inv = NormalDist(0.0, sigma_px).inv_cdf
    steps = np.array([round(inv((k + 0.5) / 256)) for k in range(256)])
    steps = np.clip(steps, -_MAX_LATERAL_PX, _MAX_LATERAL_PX).astype(np.intp)
    table = np.add.outer(steps * padded_width, steps).reshape(-1)
    table.setflags(write=False)
    return table


@functools.lru_cache(maxsize=8)
def _padded_base_index(h: int, w: int) -> NDArray[np.intp]:
    r, wp = _MAX_LATERAL_PX, w + 2 * _MAX_LATERAL_PX
    base = ((np.arange(h)[:, None] + r) * wp + (np.arange(w)[None, :] + r)).reshape(-1)
    base.setflags(write=False)
    return base


def _lateral_jitter(z: NDArray[np.float32], sigma_px: float, rng: np.random.Generator
                    ) -> NDArray[np.float32]:
    """Each pixel reports the depth of a neighbour offset by a rounded Gaussian (Nguyen's lateral
    noise): flat surfaces are unchanged, edges become ragged. Edge replication at the border
    keeps the gather in bounds without per-pixel clipping."""
    h, w = z.shape
    padded = np.pad(z, _MAX_LATERAL_PX, mode="edge").reshape(-1)
    table = _offset_table(float(sigma_px), w + 2 * _MAX_LATERAL_PX)
    bits = np.frombuffer(rng.bytes(2 * h * w), dtype=np.uint16)
    return padded[_padded_base_index(h, w) + table[bits]].reshape(h, w)


def _clustered_holes(shape: tuple[int, ...], p: float, rng: np.random.Generator) -> NDArray[np.bool_]:
    """A mask covering ~p of the image in blobs: threshold the lower tail of blurred uniform noise."""
    h, w = shape
    f, r = _HOLE_DOWNSAMPLE, _HOLE_BLUR_RADIUS
    hs, ws = -(-h // f), -(-w // f)
    # Noise is drawn with a margin so every window holds (2r+1)^2 samples: that keeps the
    # blurred value's distribution, hence the threshold, the same up to the border.
    noise = rng.integers(0, 256, size=(hs + 2 * r, ws + 2 * r), dtype=np.uint8).astype(np.float32)
    n = (2 * r + 1) ** 2
    mean = _box_sum(noise, r)[r:-r, r:-r] / n
    # Mean of n discrete uniforms on 0..255 is close to normal (central limit theorem).
    threshold = 127.5 + NormalDist().inv_cdf(min(max(p, 1e-9), 1 - 1e-9)) * np.sqrt((256**2 - 1) / 12 / n)
    low = mean < threshold
    return np.repeat(np.repeat(low, f, axis=0), f, axis=1)[:h, :w]
