"""The depth range a source's sensor returns, and the engine's depth range that keeps it.

A simulated scene can declare a sensor that reaches past camera.depth_max (search-room: the far bottles stand
4.5-5.2 m from the camera, sensor.range.max_range 6 m). The engine drops returns beyond camera.depth_max, so
with the default 4.5 m the far bottles never took heat: the live workbench, which kept the default, never
discovered the floor bottle, while `eval search`, which followed the sensor, did. Every verb that plays a
source for the mission (serve, process, eval search) goes through `fit_depth_range`, so they see the same depths.
"""

from __future__ import annotations

from typing import Any, Optional


def sensor_depth_max(source: Any) -> Optional[float]:
    """The farthest depth the source's sensor returns (metres), or None when the source does not say."""
    rng = getattr(getattr(getattr(source, "scene", None), "sensor", None), "range", None)
    if rng is None or not getattr(rng, "enabled", False):
        return None
    return float(rng.max_range)


def fit_depth_range(config: Any, source: Any) -> Optional[float]:
    """Raise config.camera.depth_max to the sensor's range when the source declares a farther one; returns the
    new value (None: the config is left as it is). Never lowered: the sensor returns nothing beyond its range,
    so a larger depth_max drops nothing it would keep, and a user's larger setting stands."""
    d = sensor_depth_max(source)
    if d is None or d <= config.camera.depth_max:
        return None
    config.camera.depth_max = d
    return d
