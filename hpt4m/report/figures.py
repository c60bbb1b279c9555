"""The report's pictures, from a loaded Trial: inline SVG charts (matplotlib) and PNG images (OpenCV)."""

from __future__ import annotations

import base64
import io
from typing import Optional

import numpy as np

from ..metrics import MetricParams, Trial
from ..metrics.attention import head_speed

STATE_HEX = {"undiscovered": "#2858ff", "current": "#ff2828", "discovered": "#28c83c"}
ATTEND, TRUTH, DISCOVERY, ALERT, TYPE = "#e8590c", "#868e96", "#2f9e44", "#e03131", "#7048e8"
OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0}  # a legend right of the plot


def inst_name(inst: dict) -> str:
    """"green_bottle #2" of a trial.json instance (its number; older traces have none, the id stands in)."""
    from ..ooi.events import instance_name

    return instance_name(inst["cls"], int(inst.get("number") or inst["id"]))


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"svg.fonttype": "path", "font.size": 9, "axes.spines.top": False, "axes.spines.right": False})
    return plt


def _svg(fig) -> str:
    buf = io.StringIO()
    fig.savefig(buf, format="svg", bbox_inches="tight")
    _plt().close(fig)
    s = buf.getvalue()
    return s[s.index("<svg"):]  # drop the XML prolog and doctype: the SVG sits inline in the HTML


def png_data_uri(rgb: np.ndarray) -> str:
    """A data: URI of an (H, W, 3) uint8 RGB image as PNG."""
    import cv2

    ok, png = cv2.imencode(".png", cv2.cvtColor(np.asarray(rgb, dtype=np.uint8), cv2.COLOR_RGB2BGR))
    return "data:image/png;base64," + base64.b64encode(png.tobytes()).decode("ascii")


def timeline_svg(trial: Trial, rows: list[dict], truth: Optional[dict] = None, attention: str = "gaze") -> str:
    """One lane per instance: attention visits as bars (truth visits of its matched object, grey, beneath),
    the discovery as a green diamond; the inferred type (purple) and alerts (red) as vertical lines."""
    plt = _plt()
    lanes = rows or []
    fig, ax = plt.subplots(figsize=(10, 0.45 * max(len(lanes), 1) + 1.0))
    truth_of = {o["instance"]["id"]: o for o in (truth or {}).get("objects", []) if o.get("instance")}
    for k, r in enumerate(lanes):
        y = len(lanes) - 1 - k
        ax.broken_barh([(a, b - a) for a, b in r["visit_intervals"]], (y - 0.05, 0.35), color=ATTEND)
        if r["id"] in truth_of:
            iv = truth_of[r["id"]]["truth"]["visit_intervals"]
            ax.broken_barh([(a, b - a) for a, b in iv], (y - 0.35, 0.22), color=TRUTH)
        if r["discovery_s"] is not None:
            ax.plot([r["discovery_s"]], [y + 0.12], marker="D", color=DISCOVERY, ms=7)
    for e in trial.events:
        t = e.get("t", 0.0) - trial.t0
        if e.get("event") == "ooi_type":
            ax.axvline(t, color=TYPE, ls="--", lw=1)
            ax.text(t, len(lanes) - 0.4, f" type: {e.get('cls')}", color=TYPE, fontsize=8)
        elif e.get("alert"):
            ax.axvline(t, color=ALERT, lw=2)
            ax.text(t, -0.9, " subject left: alert", color=ALERT, fontsize=8)
    ax.set_yticks(range(len(lanes)), [r["name"] for r in reversed(lanes)])
    ax.set_ylim(-1.0, max(len(lanes), 1))
    ax.set_xlim(0, max(float(trial.t[-1] - trial.t0) if len(trial.t) else 1.0, 1.0))
    ax.set_xlabel("time (s)")
    by = "the still gaze line" if attention == "gaze" else "the OOI stage's current instance"
    ax.set_title(f"orange = attended ({by}), grey = truth (simulated), green diamond = discovered", fontsize=9)
    return _svg(fig)


def head_svg(trial: Trial, params: Optional[MetricParams] = None) -> str:
    """Head yaw and pitch over time (degrees; gaps where there is no pose), and gaze speed: per frame with the
    thermal map's thresholds, and over the metrics' window with their fixation threshold (`params`)."""
    plt = _plt()
    fig, (a, b) = plt.subplots(2, 1, figsize=(10, 3.6), sharex=True)
    t = trial.t - trial.t0
    yaw = trial.yaw_deg.copy()
    ok = np.isfinite(yaw)
    yaw[ok] = np.degrees(np.unwrap(np.radians(yaw[ok])))  # no jump at +-180 deg on a turn past the back
    a.plot(t, yaw, color="#e8590c", lw=1.2, label="yaw (unwrapped)")
    a.plot(t, trial.pitch_deg, color="#1c7ed6", lw=1.2, label="pitch (+ looks down)")
    if trial.truth_yaw_deg is not None:  # simulated: the true head, dashed beneath
        ty = trial.truth_yaw_deg.copy()
        tok = np.isfinite(ty)
        ty[tok] = np.degrees(np.unwrap(np.radians(ty[tok])))
        if ok.any() and tok.any():  # the same turn count as the measured yaw, where both are known
            both = ok & tok
            if both.any():
                k = int(np.argmax(both))
                ty += 360.0 * np.round((yaw[k] - ty[k]) / 360.0)
        a.plot(t, ty, color="#e8590c", lw=2.4, alpha=0.35, ls="--", label="true yaw (simulator)")
        a.plot(t, trial.truth_pitch_deg, color="#1c7ed6", lw=2.4, alpha=0.35, ls="--", label="true pitch (simulator)")
    a.set_ylabel("degrees")
    a.legend(fontsize=8, frameon=False, **OUTSIDE)
    b.plot(t, trial.gaze_speed, color="#495057", lw=0.8, label="per frame")
    if params is not None and params.attention == "gaze" and params.speed_window_s > 0:
        b.plot(t, head_speed(trial, params.speed_window_s), color=TYPE, lw=1.0, label=f"over {params.speed_window_s:g} s")
        b.axhline(params.fixation_below_deg_s, color=TYPE, ls=":", lw=1.2,
                  label=f"fixation (attention) below {params.fixation_below_deg_s:g} deg/s")
    p = trial.meta.get("params", {})
    thr = float(p.get("motion_threshold_deg", 60.0))
    b.axhline(thr, color="#2f9e44", ls="--", lw=1, label=f"still below {thr:g} deg/s")
    fast = thr + float(p.get("motion_falloff_deg", 60.0))
    b.axhline(fast, color=ALERT, ls="--", lw=1, label=f"fast turn above {fast:g} deg/s")
    b.set_ylabel("gaze deg/s")
    b.set_ylim(0, max(3 * thr, 1.0))
    b.set_xlabel("time (s)")
    b.set_xlim(0, max(float(t[-1]), 1.0) if len(t) else 1.0)  # the whole trial, also after the subject has left
    b.legend(fontsize=8, frameon=False, **OUTSIDE)
    return _svg(fig)


def progress_svg(trial: Trial) -> str:
    """Discovered ratio and coverage over time."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10, 2.2))
    t = trial.t - trial.t0
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(trial.instances > 0, trial.discovered / trial.instances, np.nan)
    ax.plot(t, 100 * ratio, color=DISCOVERY, lw=1.5, label="discovered (% of the type's instances)")
    ax.plot(t, trial.coverage, color="#1c7ed6", lw=1.2, label="coverage (% of the seen scene the gaze reached)")
    ax.set_ylim(0, 105)
    ax.set_xlim(0, max(float(t[-1]), 1.0) if len(t) else 1.0)
    ax.set_ylabel("%")
    ax.set_xlabel("time (s)")
    ax.legend(fontsize=8, frameon=False, **OUTSIDE)
    return _svg(fig)


def _png_fig(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    _plt().close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def camera_view(trial: Trial, centres: np.ndarray, heat: np.ndarray) -> Optional[str]:
    """The last camera image with the given heat (N, 3) world / (N,) overlaid and every instance labelled,
    as a PNG data URI (None without camera_last.png)."""
    import cv2

    from ..geometry import project
    from ..metrics.trial import optional_file
    from ..thermal import thermal_overlay
    from ..types import Intrinsics

    cam, path = trial.meta.get("camera"), optional_file(trial, "camera_last.png")
    if cam is None or path is None:
        return None
    rgb = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
    intr = Intrinsics(**cam["intrinsics"])
    T_world_camera = np.asarray(cam["T_world_camera"], dtype=np.float64)
    warm = heat > 0
    img = thermal_overlay(rgb, intr, T_world_camera, centres[warm], heat[warm],
                          voxel_size=float(trial.meta.get("params", {}).get("voxel_size", 0.03)))
    T_camera_world = np.linalg.inv(T_world_camera)
    for inst in trial.meta.get("instances", []):
        p = T_camera_world[:3, :3] @ np.array([inst["x"], inst["y"], inst["z"]]) + T_camera_world[:3, 3]
        if p[2] <= 0.05:
            continue
        u, v = (int(x) for x in project(p, intr)[0])
        col = tuple(int(STATE_HEX[inst["state"]][i:i + 2], 16) for i in (1, 3, 5))
        cv2.circle(img, (u, v), 4, col, -1, cv2.LINE_AA)
        text = inst_name(inst)
        (w, h), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.45, 1)
        x0 = min(u + 5, img.shape[1] - w - 2)  # kept inside the image
        y0 = max(v - 5, h + 2)
        cv2.rectangle(img, (x0 - 2, y0 - h - 2), (x0 + w + 2, y0 + base), (255, 255, 255), -1)  # readable on heat
        cv2.putText(img, text, (x0, y0), cv2.FONT_HERSHEY_SIMPLEX, 0.45, col, 1, cv2.LINE_AA)
    return png_data_uri(img)


def _plan_axes(trial: Trial) -> tuple[int, int, str, str]:
    """The two world axes of a top view: x, y when the world is z-up (a camera pose is known), else the camera
    frame's x and z (a level camera's floor plane)."""
    cam = trial.meta.get("camera") or {}
    if np.allclose(np.asarray(cam.get("T_world_camera", np.eye(4))), np.eye(4)):
        return 0, 2, "camera x (m)", "camera z, forward (m)"
    return 0, 1, "world x (m)", "world y (m)"


def top_view(trial: Trial, scene: tuple[np.ndarray, np.ndarray], heat: tuple[np.ndarray, np.ndarray],
             title: str) -> str:
    """Plan view: the scene's voxels (N, 3) with their RGB (N, 3), the heat voxels over them in the palette, the
    head's path, and the instances labelled by id, class and end state (truth objects as grey crosses)."""
    from ..thermal import heat_to_rgb

    plt = _plt()
    i, j, xl, yl = _plan_axes(trial)
    fig, ax = plt.subplots(figsize=(6.5, 5.5))
    pts, rgb = scene
    if len(pts):
        ax.scatter(pts[:, i], pts[:, j], s=1, c=rgb / 255.0, alpha=0.35, linewidths=0)
    hc, hh = heat
    if len(hh):
        order = np.argsort(hh)
        ax.scatter(hc[order, i], hc[order, j], s=3, c=heat_to_rgb(hh[order]) / 255.0, linewidths=0)
    head = trial.head_xyz  # NaN rows (no pose) break the line
    has_head = bool(np.isfinite(head).all(axis=1).any())
    if has_head:
        ax.plot(head[:, i], head[:, j], color="#343a40", lw=1, label="head path")
    for o in trial.meta.get("truth_objects") or []:
        if o.get("is_ooi"):
            ax.plot(o["position_world"][i], o["position_world"][j], "x", color=TRUTH, ms=7, zorder=3)
    for inst in trial.meta.get("instances", []):
        p = (inst["x"], inst["y"], inst["z"])
        ax.plot(p[i], p[j], "o", ms=8, mfc="none", mec=STATE_HEX[inst["state"]], mew=2, zorder=4)
        # over the heat, on a white box: green or blue text on the blue heat cannot be read
        ax.annotate(f"{inst_name(inst)}\n{inst['state']}", (p[i], p[j]), xytext=(6, 4), textcoords="offset points",
                    fontsize=7, color=STATE_HEX[inst["state"]], zorder=5,
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": STATE_HEX[inst["state"]], "lw": 0.6,
                          "alpha": 0.85})
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.set_title(title, fontsize=9)
    if has_head:
        ax.legend(fontsize=7, frameon=False, **OUTSIDE)
    return _png_fig(fig)
