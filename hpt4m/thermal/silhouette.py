"""The subject's depth silhouette: the pixels of his own head and body, for the thermal map to leave unheated.

The region of depth-continuous pixels grown from the tracked head and from the torso and arms below it (so it
holds when the head has no depth), on the map's strided sampling grid. It is cut
- at depth jumps: neighbours whose depths differ by more than JUMP_REL of their depth (a log-depth flood fill,
  so the cut scales with the lateral spacing of the grid's pixels and with the sensor's noise);
- at the floor (the lowest FLOOR_MARGIN of the points along `up`; the shoes in it are taken back next to the
  legs) and at level surfaces below the chest
  (a table top he leans on, the floor round his feet): where the grid's vertical neighbours barely differ in
  height, the surface is not a body's;
- at a generous body box round the head's vertical axis (REACH: an outstretched arm; LOW_REACH below the hip),
  so a region that leaks into a touched object (the edge of a bench he stands against) stays bounded.
A ball of HEAD_BALL round the head centre is always the subject's (helmet balls stand off the head on stalks,
hair gives no return). Without a head there is no silhouette.
"""

from __future__ import annotations

from typing import Optional

import cv2
import numpy as np
from numpy.typing import NDArray

JUMP_REL = 0.03  # a depth step over 3 % of the depth between grid neighbours is an edge (9 cm at 3 m)
HEAD_BALL = 0.27  # m round the head centre: head, helmet and its marker balls
SEED_BALL = 0.15  # m: grid points this near the head centre seed the region (its surface)
TORSO_SEED = (-0.9, -0.2, 0.3)  # (lowest, highest) height below the head and radius (m) of the body seeds: torso, arms
REACH = 0.9  # m from the head's vertical axis: nothing farther is the subject (an outstretched arm)
LOW_REACH, HIP = 0.45, 0.75  # m: more than HIP below the head centre, legs and feet reach only LOW_REACH
ABOVE_HEAD = 0.3  # m above the head centre: nothing higher is the subject
FLOOR_MARGIN = 0.06  # m above the lowest point seen: the floor
FOOT_BAND, FOOT_STEPS = 0.06, 3  # m above the floor cut, and grid cells: the shoes, taken back near the legs
LEVEL_BELOW = 0.35  # m below the head centre, level surfaces are furniture or floor
LEVEL_SLOPE = 0.3  # height change over distance to the vertical neighbour below which a surface is level
MAX_SEEDS = 16  # flood fills tried from distinct seeds (most seeds fall in the first region)


def subject_silhouette(depth: NDArray, ray_x: NDArray, ray_y: NDArray, head: Optional[NDArray],
                       up: NDArray) -> Optional[NDArray[np.bool_]]:
    """(rows, cols) True on the subject's own pixels of a sampling grid, or None without a head.

    depth: (rows, cols) float32 metres, 0 where no return; ray_x, ray_y: (rows, cols) x / z and y / z of each
    pixel's ray; head: (3,) head centre, camera frame (None: no pose); up: (3,) unit up in the camera frame.
    """
    if head is None:
        return None
    z = np.asarray(depth, dtype=np.float32)
    valid = z > 0
    rx, ry, rz = ray_x * z - head[0], ray_y * z - head[1], z - head[2]
    h = rx * up[0] + ry * up[1] + rz * up[2]  # height above the head centre
    r2 = rx * rx + ry * ry + rz * rz
    radial2 = r2 - h * h
    reach = np.where(h < -HIP, np.float32(LOW_REACH), np.float32(REACH))
    box = valid & (h <= ABOVE_HEAD) & (radial2 <= reach * reach)  # holds the head ball too
    out = np.zeros(z.shape, dtype=bool)
    crop = _window(box)  # the rest on the body box's rows and columns only
    if crop is None:
        return out
    floor = low_percentile(h[valid], 1.0) + FLOOR_MARGIN  # from the whole image: the floor lies round the box
    z, valid, h, r2, radial2, box = z[crop], valid[crop], h[crop], r2[crop], radial2[crop], box[crop]
    allowed = box & (h > floor)
    allowed &= ~_level_surface(h, rx[crop], ry[crop], rz[crop], valid) | (h > -LEVEL_BELOW)
    # seeds: the head's surface, and the torso straight below it (the neck's step from the head can exceed the
    # jump, and the head may have no depth at all)
    lo, hi, rad = TORSO_SEED
    seed = allowed & ((r2 <= SEED_BALL * SEED_BALL) | ((h >= lo) & (h <= hi) & (radial2 <= rad * rad)))
    region = _grow_rim(_flood(z, allowed, np.flatnonzero(seed.ravel())), z, allowed)
    # the shoes stand in the floor's band: grow into it a few cells, close to the legs only
    feet = valid & (h <= floor + FOOT_BAND) & (radial2 <= LOW_REACH * LOW_REACH)
    win = _window(feet)
    if win is not None:  # grown on the feet's rows and columns only: the same cells, less image
        part = region[win]
        for _ in range(FOOT_STEPS):
            part = _grow_rim(part, z[win], feet[win])
        region[win] = part
    out[crop] = region | (valid & (r2 <= HEAD_BALL * HEAD_BALL))
    return out


def _window(mask: NDArray) -> Optional[tuple[slice, slice]]:
    """The rows and columns holding `mask`'s True cells, with a grid cell of margin for the neighbour tests (None:
    none)."""
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if not len(rows):
        return None
    return slice(max(rows[0] - 1, 0), rows[-1] + 2), slice(max(cols[0] - 1, 0), cols[-1] + 2)


def low_percentile(values: NDArray, q: float) -> float:
    """np.percentile(values, q) (its default linear method, the same value) by one partition round the two
    order statistics it interpolates, not numpy's general path (a sixth of the silhouette's time)."""
    n = len(values)
    k = q / 100 * (n - 1)
    lo = int(np.floor(k))
    hi, g = min(lo + 1, n - 1), k - lo
    part = np.partition(values, (lo, hi))
    a, b = part[lo], part[hi]
    d = b - a
    return float(a + d * g) if g < 0.5 else float(b - d * (1 - g))  # numpy's _lerp, in the values' dtype


def _level_surface(h: NDArray, dx: NDArray, dy: NDArray, dz: NDArray, valid: NDArray) -> NDArray[np.bool_]:
    """(rows, cols) True where the surface is level: the next grid row's point differs in height (h) by under
    LEVEL_SLOPE of the distance to it (dx, dy, dz: each point's camera-frame offset; both rows measured). A 3 x 3
    median keeps single noisy pixels out."""
    dh = np.abs(h[1:] - h[:-1])
    dist2 = (dx[1:] - dx[:-1]) ** 2 + (dy[1:] - dy[:-1]) ** 2 + (dz[1:] - dz[:-1]) ** 2
    level = (dh * dh < np.float32(LEVEL_SLOPE**2) * dist2) & valid[1:] & valid[:-1]
    out = np.zeros(h.shape, dtype=np.uint8)
    out[:-1] = level
    return cv2.medianBlur(out, 3).astype(bool)


def _flood(z: NDArray, allowed: NDArray, seeds: NDArray) -> NDArray[np.bool_]:
    """(rows, cols) the 4-connected regions of `allowed` pixels grown from `seeds` (flat indices) across
    neighbours whose depths differ by at most JUMP_REL (a floating-range flood fill on log depth)."""
    rows, cols = z.shape
    mask = np.ones((rows + 2, cols + 2), np.uint8)  # nonzero: not to be filled
    mask[1:-1, 1:-1] = ~allowed
    logz = np.log(np.where(allowed, z, np.float32(1.0))).astype(np.float32)
    tol = float(np.log1p(JUMP_REL))
    flags = 4 | cv2.FLOODFILL_MASK_ONLY | (2 << 8)  # filled pixels read 2 in the mask
    inner = mask[1:-1, 1:-1]  # a view: the fills show in it
    seeds = np.asarray(seeds, dtype=np.intp)
    for _ in range(MAX_SEEDS):
        seeds = seeds[inner.ravel()[seeds] == 0]  # not yet in a region
        if not len(seeds):
            break
        r, c = divmod(int(seeds[0]), cols)
        cv2.floodFill(logz, mask, (c, r), 0, tol, tol, flags)
    return mask[1:-1, 1:-1] == 2


def _grow_rim(region: NDArray, z: NDArray, allowed: NDArray) -> NDArray[np.bool_]:
    """The region and its `allowed` 8-neighbours whose depth lies within 4 JUMP_REL of the region's there: the
    steep rim of a limb or of the torso, whose step to the next pixel inward is over the jump."""
    if not region.any():
        return region
    far = np.float32(1e9)
    zr = np.where(region, z, np.float32(0))
    hi = cv2.dilate(zr, np.ones((3, 3), np.uint8))  # farthest region depth round each pixel
    lo = -cv2.dilate(np.where(region, -z, -far), np.ones((3, 3), np.uint8))  # nearest
    near = (hi > 0) & (z <= hi * (1 + 4 * JUMP_REL)) & (z >= lo * (1 - 4 * JUMP_REL))
    return region | (near & allowed)
