"""The cylindrical gaze envelope: which points lie inside it and how strongly they are heated."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def gaze_offsets(points: NDArray, origin: NDArray, direction: NDArray) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """((N,) distance along the ray origin + t * direction, (N,) squared distance from its line) of (N, 3) points."""
    p = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    o = np.asarray(origin, dtype=np.float32).reshape(3)
    d = np.asarray(direction, dtype=np.float64).reshape(3)
    d = (d / np.linalg.norm(d)).astype(np.float32)
    rel = p - o
    t = rel @ d
    return t, np.einsum("ij,ij->i", rel, rel) - t * t


def envelope_weights(
    points: NDArray, origin: NDArray, direction: NDArray, *, diameter: float, max_range: float, rim_weight: float,
    falloff_power: float = 1.0, falloff: str = "power", falloff_width: float = 0.08, falloff_core: float = 0.0,
) -> tuple[NDArray[np.bool_], NDArray[np.float32]]:
    """Test (N, 3) points against a cylinder of `diameter` along the ray origin + t * direction, 0 < t <= max_range.

    Returns ((N,) inside, (N,) weight): weight falls from 1 on the centre line to `rim_weight` at the rim (the
    centre heats faster, as in the thesis); 0 outside. Points behind the head are outside. Profiles of r, the
    distance from the centre line (R = diameter / 2):
      falloff="power":    rim + (1 - rim) * (1 - r/R)**falloff_power  (1 linear, 2 quadratic)
      falloff="gaussian": rim + (1 - rim) * exp(-r**2 / (2 * falloff_width**2))  (width in metres)
      falloff="flat":     1 within the core radius c = falloff_core (metres), then the power profile over the
                          rest: rim + (1 - rim) * (1 - (r - c)/(R - c))**falloff_power  (the whole visible cap of an
                          attended object heats evenly)
    """
    t, r2 = gaze_offsets(points, origin, direction)
    radius = np.float32(diameter / 2)
    inside = (t > 0) & (t <= max_range) & (r2 <= radius * radius)
    w = np.zeros(len(t), dtype=np.float32)
    r2i = np.maximum(r2[inside], 0)
    if falloff == "gaussian":
        core = np.exp(-r2i / np.float32(2 * falloff_width**2))
    elif falloff == "power":
        core = (1.0 - np.minimum(np.sqrt(r2i) / radius, 1.0)) ** np.float32(falloff_power)
    elif falloff == "flat":
        c = np.float32(min(max(falloff_core, 0.0), float(radius)))
        span = max(radius - c, np.float32(1e-6))
        core = (1.0 - np.clip((np.sqrt(r2i) - c) / span, 0.0, 1.0)) ** np.float32(falloff_power)
    else:
        raise ValueError(f"falloff must be 'power', 'gaussian' or 'flat', got {falloff!r}")
    w[inside] = rim_weight + (1.0 - rim_weight) * core
    return inside, w
