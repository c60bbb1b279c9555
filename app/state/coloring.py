"""Cloud and overlay colours: heat blended over the camera colours, the per-pixel heat image, the overlays
drawn on the colour frame. Colours are (N, 3) uint8 RGB; heat is float in [0, 1]."""

from __future__ import annotations

from typing import Optional

import numpy as np
from numpy.typing import NDArray

from hpt4m.errors import ConfigError
from hpt4m.ooi.instance_map import STATE_COLORS
from hpt4m.thermal.palette import colorize, heat_to_rgb

COLOR_MODES = ("thermal", "rgb", "heat")
"""Cloud colouring: heat blended over the camera colours, camera colours only, heat palette only."""


ALERT_COLOR = (240, 0, 200)  # the subject-left alert's own colour: no instance state, heat level or slice uses it
SLICE_COLOR = (25, 25, 25)  # the gradient slice's voxels: near-black dots, on no stop of the thermal palette
# one colour per tracked person (by id, in turn): head marker and gaze; none on the thermal palette's blue-to-red
# run or an instance state's, so a person never reads as heat or as a discovery
PERSON_COLORS = ((255, 200, 40), (0, 190, 255), (190, 80, 255), (255, 120, 170), (120, 230, 120), (255, 255, 255),
                 (150, 110, 60), (90, 90, 255))


def person_color(person_id: int) -> tuple[int, int, int]:
    """The colour person `person_id` is drawn in (the first is the one-person gaze's amber)."""
    return PERSON_COLORS[int(person_id) % len(PERSON_COLORS)]


HEAT_COLOR_MODES = ("heat", "by person")
"""How the heat voxels are coloured: the thermal palette, or (several people) the colour of the person whose layer
is hottest there, fading towards the page background where it is cooler (person_tint)."""

PERSON_TINT_FLOOR = 0.35  # a person's colour at the faintest drawn heat, as its share against TINT_BACKGROUND
TINT_BACKGROUND = (255, 255, 255)  # the page's light background: cooler voxels fade towards it, as with an alpha
# (viser's point clouds have no per-point alpha); darkening them instead turned amber into a muddy olive


def shown_columns(layer_ids: list[int], hidden=()) -> NDArray[np.intp]:
    """Indices of the heat layers (columns of FrameResult.voxel_layers, ids `layer_ids`) not in `hidden`."""
    hidden = {int(h) for h in hidden}
    return np.array([k for k, pid in enumerate(layer_ids) if int(pid) not in hidden], np.intp)


def layer_heat(layers: NDArray, layer_ids: list[int], hidden=()) -> NDArray[np.float32]:
    """(N,) the heat drawn at each voxel: the highest of the shown people's layers ((N, P) `layers`, column k the
    person layer_ids[k]); 0 where every layer is hidden. With none hidden it is the team's heat (the map's)."""
    layers = np.asarray(layers, np.float32)
    if layers.ndim != 2 or layers.shape[1] != len(layer_ids):
        raise ValueError(f"layers has shape {layers.shape} for {len(layer_ids)} layer ids; pass (N, P), P = len(ids)")
    cols = shown_columns(layer_ids, hidden)
    if not len(cols):
        return np.zeros(len(layers), np.float32)
    return layers[:, cols].max(axis=1)


def person_tint(layers: NDArray, layer_ids: list[int], level: NDArray, hidden=()) -> NDArray[np.uint8]:
    """(N, 3) uint8: each voxel in person_color of the shown person whose layer is hottest there (the first in
    column order on a tie), faded towards TINT_BACKGROUND by the heat: share a = PERSON_TINT_FLOOR of the colour
    at level 0, the full colour at level 1 (background + a * (colour - background)).

    layers: (N, P) heat per person (columns in layer_ids order); level: (N,) in [0, 1], the drawn heat as shown
    (the display's scaling: relative to the hottest voxel). A voxel whose shown layers are all cold still gets the
    first shown person's colour (the caller does not draw those); with every layer hidden, black (nothing drawn)."""
    layers = np.asarray(layers, np.float32)
    cols = shown_columns(layer_ids, hidden)
    n = len(layers)
    if not len(cols) or n == 0:
        return np.zeros((n, 3), np.uint8)
    who = cols[np.argmax(layers[:, cols], axis=1)]  # argmax takes the first on a tie: a stable, documented choice
    table = np.array([person_color(pid) for pid in layer_ids], np.float32)
    a = PERSON_TINT_FLOOR + (1.0 - PERSON_TINT_FLOOR) * np.clip(np.asarray(level, np.float32).reshape(-1), 0.0, 1.0)
    bg = np.array(TINT_BACKGROUND, np.float32)
    return np.clip(np.rint(bg + (table[who] - bg) * a[:, None]), 0, 255).astype(np.uint8)


def heat_palette(heat: NDArray) -> NDArray[np.uint8]:
    """(N,) heat in [0, 1] -> (N, 3) uint8 colours on the engine's thermal palette (blue, cyan, green, yellow, red)."""
    return heat_to_rgb(np.asarray(heat, np.float32).reshape(-1))


def blend_colors(rgb: NDArray[np.uint8], heat: Optional[NDArray], mode: str = "thermal", *,
                 cold_threshold: float = 0.01) -> NDArray[np.uint8]:
    """Cloud colours for one colouring mode.

    rgb: (N, 3) uint8 camera colours; heat: (N,) in [0, 1] or None (no map yet: all cold).
    "thermal": the palette where heat >= cold_threshold, the camera colour elsewhere (the engine's rule, so
    the room stays readable); "heat": the palette everywhere; "rgb": the camera colours.
    """
    if mode not in COLOR_MODES:
        raise ConfigError(f"colour mode {mode!r}: expected one of {', '.join(COLOR_MODES)}")
    rgb = np.asarray(rgb, dtype=np.uint8).reshape(-1, 3)
    if mode == "rgb":
        return rgb
    h = np.zeros(len(rgb), np.float32) if heat is None else np.asarray(heat, np.float32).reshape(-1)
    if len(h) != len(rgb):
        raise ValueError(f"heat has {len(h)} values for {len(rgb)} colours; pass one heat per point")
    if mode == "heat":
        return heat_palette(h)
    return colorize(h, rgb, cold_threshold=cold_threshold)


def heat_image(shape: tuple[int, int], uv: NDArray, heat: NDArray, stride: int) -> NDArray[np.float32]:
    """(H, W) per-pixel heat from the engine's subsampled points: (M, 2) pixel (u, v) with (M,) heat, taken
    every `stride` pixels; each value fills its stride x stride cell, so any display decimation finds one."""
    h, w = shape
    s = max(1, int(stride))
    small = np.zeros(((h + s - 1) // s, (w + s - 1) // s), np.float32)
    uv = np.asarray(uv).reshape(-1, 2)
    if len(uv):
        small[uv[:, 1] // s, uv[:, 0] // s] = np.asarray(heat, np.float32).reshape(-1)
    return np.repeat(np.repeat(small, s, axis=0), s, axis=1)[:h, :w]


def drawable_text(text: str) -> str:
    """`text` in the characters OpenCV's Hershey fonts draw (ASCII): '·' would come out as '??'."""
    for a, b in (("·", "-"), ("…", "..."), ("°", " deg"), ("×", "x"), ("–", "-"), ("—", "-")):
        text = text.replace(a, b)
    return text.encode("ascii", "replace").decode("ascii")


def draw_overlays(color: NDArray[np.uint8], boxes: list[tuple[tuple[int, int, int, int], str, str]],
                  text: str = "") -> NDArray[np.uint8]:
    """A copy of the (H, W, 3) RGB frame with boxes ((u0, v0, u1, v1), state, label) by state colour and a caption.

    Labels stay inside the frame and never print over each other: one that would overlap a label placed before
    moves up a line (or below its box when there is no room above)."""
    import cv2

    img = np.ascontiguousarray(color).copy()
    H, W = img.shape[:2]
    k = img.shape[1] / 320.0  # text and lines scale with the frame: it is shown at the panel's width, not its own
    font, thick = 0.5 * k, max(1, int(round(1.2 * k)))
    placed: list[tuple[int, int, int, int]] = []  # (x0, y0, x1, y1) of the label boxes drawn so far

    def free(r: tuple[int, int, int, int]) -> bool:
        return all(r[2] <= q[0] or r[0] >= q[2] or r[3] <= q[1] or r[1] >= q[3] for q in placed)

    for (u0, v0, u1, v1), state, label in boxes:
        c = STATE_COLORS.get(state, (255, 255, 255))
        cv2.rectangle(img, (int(u0), int(v0)), (int(u1), int(v1)), c, max(2, int(round(2 * k))))
        if not label:
            continue
        label = drawable_text(label)
        (tw, th), _ = cv2.getTextSize(label, cv2.FONT_HERSHEY_SIMPLEX, font, thick)
        x = int(np.clip(u0, 0, max(0, W - tw - 3)))  # never clipped at the right edge
        line = th + 7
        y = max(th + 4, int(v0) - 4)
        while not free((x, y - th - 3, x + tw + 2, y + 3)) and y - line >= th + 4:
            y -= line
        if not free((x, y - th - 3, x + tw + 2, y + 3)):  # no room above: below the box
            y = min(H - 4, int(v1) + th + 6)
            while not free((x, y - th - 3, x + tw + 2, y + 3)) and y + line <= H - 4:
                y += line
        placed.append((x, y - th - 3, x + tw + 2, y + 3))
        cv2.rectangle(img, (x, y - th - 3), (x + tw + 2, y + 3), (0, 0, 0), -1)
        cv2.putText(img, label, (x + 1, y), cv2.FONT_HERSHEY_SIMPLEX, font, c, thick, cv2.LINE_AA)
    if text:
        text = drawable_text(text)
        (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, font * 1.1, thick)
        cv2.rectangle(img, (0, 0), (tw + 10, th + 12), (0, 0, 0), -1)
        cv2.putText(img, text, (5, th + 5), cv2.FONT_HERSHEY_SIMPLEX, font * 1.1, (255, 255, 255), thick, cv2.LINE_AA)
    return img
