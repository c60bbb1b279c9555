"""Settings of the helmet tracker (`tracker.kind: helmet`), under `tracker.helmet.*`: the helmet model and the colour
search. A light module (no OpenCV, no Open3D), so that loading a config does not load the tracker."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..schema import param

__all__ = ["HelmetBall", "DEFAULT_HELMET_BALLS", "HelmetTrackerConfig"]


@dataclass
class HelmetBall:
    """One marker ball of the helmet model, in the head frame (x forward, y left, z up)."""

    name: str = param("front", "Ball name (front, left, back, right, crown, face, ...).")
    color: str = param("yellow", "Ball colour.", choices=("yellow", "blue"))
    position: list = param([0.0, 0.0, 0.0], "Ball centre [x, y, z] in the head frame.", unit="m")


# The thesis helmet: four yellow balls round the brim at 90 degrees starting at the forehead, one yellow on
# the crown, one blue on the face side (above the forehead ball). The head frame's origin is the head centre.
DEFAULT_HELMET_BALLS = [
    {"name": "front", "color": "yellow", "position": [0.165, 0.0, 0.04]},
    {"name": "left", "color": "yellow", "position": [0.0, 0.165, 0.04]},
    {"name": "back", "color": "yellow", "position": [-0.165, 0.0, 0.04]},
    {"name": "right", "color": "yellow", "position": [0.0, -0.165, 0.04]},
    {"name": "crown", "color": "yellow", "position": [0.0, 0.0, 0.215]},
    {"name": "face", "color": "blue", "position": [0.125, 0.0, 0.16]},
]



@dataclass
class HelmetTrackerConfig:
    """The orange six-ball helmet tracker (kind: helmet)."""

    ball_radius: float = param(0.0335, "Marker ball radius (a tennis ball).", min=0.005, max=0.2, unit="m")
    balls: list[HelmetBall] = field(
        default_factory=lambda: [HelmetBall(**b) for b in DEFAULT_HELMET_BALLS],
        metadata={"doc": "Helmet model: the marker balls in the head frame.", "min": None, "max": None, "choices": None, "unit": ""},
    )
    # colour search (OpenCV HSV: hue 0..180, saturation and value 0..255)
    search_downscale: int = param(4, "Downscale factor of the image for the orange helmet search.", min=1, max=16)
    orange_hsv_min: list = param([4, 110, 50], "Helmet orange: lowest [hue, saturation, value] (OpenCV HSV).")
    orange_hsv_max: list = param([21, 255, 255], "Helmet orange: highest [hue, saturation, value] (OpenCV HSV).")
    yellow_hsv_min: list = param([23, 90, 50], "Yellow balls: lowest [hue, saturation, value] (OpenCV HSV).")
    yellow_hsv_max: list = param([42, 255, 255], "Yellow balls: highest [hue, saturation, value] (OpenCV HSV).")
    blue_hsv_min: list = param([96, 110, 30], "Blue ball: lowest [hue, saturation, value] (OpenCV HSV).")
    blue_hsv_max: list = param([132, 255, 255], "Blue ball: highest [hue, saturation, value] (OpenCV HSV).")
    helmet_size_min: float = param(0.12, "Smallest plausible extent of the orange helmet blob.", min=0.01, max=2.0, unit="m")
    helmet_size_max: float = param(0.55, "Largest plausible extent of the orange helmet blob.", min=0.05, max=5.0, unit="m")
    roi_pad: float = param(0.12, "Margin round the helmet blob so the ROI holds the balls.", min=0.0, max=1.0, unit="m")
    iris: bool = param(True, "Adaptive 'iris' colour thresholds that follow auto-exposure, learned from recent balls.")
    iris_rate: float = param(0.25, "Weight of the newest frame in the iris colour statistics (EMA).", min=0.0, max=1.0)
    periscope_radius: float = param(0.24, "Periscope filter: blue is only searched this close to a found yellow ball.", min=0.02, max=1.0, unit="m")
    # constellation fit
    spacing_tolerance: float = param(0.03, "Largest mismatch of a ball-to-ball distance against the model.", min=0.001, max=0.2, unit="m")
    max_fit_residual: float = param(0.014, "Largest RMS residual of the rigid fit to the helmet model.", min=0.001, max=0.2, unit="m")
    negative_evidence: bool = param(True, "Score pose hypotheses by the balls they put plainly in view that the frame shows absent "
                                    "(the blue face ball tells front from back when it is not seen).")
    shell_radius: float = param(0.14, "Negative evidence: radius of the sphere standing in for the helmet shell, which hides the "
                                "balls behind it.", min=0.01, max=0.5, unit="m")
    shell_centre: list = param([0.0, 0.0, 0.04], "Negative evidence: centre [x, y, z] of that sphere in the head frame.")
