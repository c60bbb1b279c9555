"""The workbench's file actions on a session: snapshot, parameters saved as a config, the ROI crop for training.

Each writes under the configured folders (server.output_dir, server.training_dir) and returns what it wrote.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional

import numpy as np

from hpt4m.config import save_config as write_config
from hpt4m.errors import HPT4MError
from hpt4m.export.images import write_png
from hpt4m.export.ply import write_ply
from hpt4m.geometry import transform_points
from hpt4m_app.session import Session
from hpt4m_app.state.coloring import blend_colors, draw_overlays
from hpt4m_app.state.decimation import cloud_points
from hpt4m_app.state.files import safe_class_name, timestamped_name, working_path as _resolve
from hpt4m_app.state.views import View, view_from_result


def latest_view(session: Session) -> Optional[View]:
    """What the workbench draws of the session's latest frame (None before the first)."""
    latest = session.latest
    return None if latest is None else view_from_result(latest.frame, latest.result, session.live.config())


def over_background(render: np.ndarray, background: tuple[int, int, int] = (255, 255, 255)) -> np.ndarray:
    """(H, W, 3) RGB of a render: an RGBA one (viser's PNG render is transparent where nothing was drawn)
    composited over the viewer's background instead of losing its alpha (which left that background black)."""
    if render.shape[-1] != 4:
        return render[..., :3]
    a = render[..., 3:4].astype(np.float32) / 255.0
    return (render[..., :3] * a + np.asarray(background, np.float32) * (1.0 - a)).round().astype(np.uint8)


def save_snapshot(session: Session, render: Optional[Any] = None) -> Path:
    """output_dir/snapshot-TIME/: cloud.ply (thermal colours) and voxels.ply, both in the map's world frame,
    color.png (the frame with overlays), params.yaml (loads back with --config) and view.png when `render`
    (a function giving the 3D view as an RGB(A) array, e.g. a browser's) is given and answers."""
    view = latest_view(session)
    if view is None:
        raise HPT4MError("no frame yet; wait for the source to deliver one")
    cfg = session.live.config()
    out = _resolve(cfg.server.output_dir) / timestamped_name("snapshot")
    out.mkdir(parents=True, exist_ok=True)
    frame = view.frame
    idx = np.flatnonzero(frame.depth.reshape(-1) > 0)
    heat = np.zeros(len(idx), np.float32) if view.pixel_heat is None else view.pixel_heat.reshape(-1)[idx]
    points_world = transform_points(view.T_world_camera, cloud_points(frame.depth, frame.intrinsics, idx))
    write_ply(out / "cloud.ply", points_world,
              blend_colors(frame.color.reshape(-1, 3)[idx], heat, "thermal", cold_threshold=cfg.thermal.cold_threshold),
              heat)
    if view.map_points is not None and len(view.map_points):
        write_ply(out / "voxels.ply", view.map_points, view.map_colors, view.map_heat)
    boxes = [(i.box_px, i.state, i.label) for i in view.instances if i.box_px is not None]
    write_png(out / "color.png", draw_overlays(view.frame.color, boxes, view.discovered_text))
    if render is not None:
        try:
            write_png(out / "view.png", over_background(render()))
        except Exception:  # a browser that does not answer in time: the other files still count
            pass
    write_config(cfg, out / "params.yaml")
    return out


def save_config(session: Session) -> Path:
    """The live parameters as output_dir/config-TIME.yaml (loads back with --config)."""
    cfg = session.live.config()
    out = _resolve(cfg.server.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{timestamped_name('config')}.yaml"
    write_config(cfg, path)
    return path


def capture_roi(session: Session, class_name: str) -> Path:
    """Save the current ROI crop as training_dir/CLASS/TIME.png for train-ooi."""
    import cv2

    cls = safe_class_name(class_name)
    view = latest_view(session)
    roi = next((r for r in (view.rois if view else []) if r.crop is not None), None)
    if roi is None:
        raise HPT4MError("no ROI crop in the current frame; look at something until it heats up")
    out = _resolve(session.live.config().server.training_dir) / cls
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{timestamped_name('crop')}.png"
    cv2.imwrite(str(path), cv2.cvtColor(np.ascontiguousarray(roi.crop), cv2.COLOR_RGB2BGR))
    return path
