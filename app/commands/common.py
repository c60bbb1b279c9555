"""Argument helpers shared by the verbs."""

from __future__ import annotations

import argparse

from hpt4m_app.settings import AppConfig, load_app_config


def add_source_arguments(p: argparse.ArgumentParser, *, required: bool = True) -> None:
    p.add_argument("source", nargs=None if required else "?", help="source URI or path (synthetic:NAME, openni2:, realsense:, file.oni, RealSense .db3/.bag, ROS bag, folder)")
    p.add_argument("--color-topic", help="ROS bags: colour image topic (default: auto-detect)")
    p.add_argument("--depth-topic", help="ROS bags: depth image topic (default: auto-detect)")
    p.add_argument("--world-frame", help="ROS bags with /tf: the map's world frame (default: the root of the camera "
                   "frame's tf tree, e.g. map or odom)")
    p.add_argument("--camera-frame", help="ROS bags with /tf: the camera's tf frame (default: the colour images' "
                   "header.frame_id); an *optical_frame has OpenCV axes, any other is x forward, y left, z up")
    p.add_argument("--realtime", action="store_true", help="pace file playback to its recorded timestamps")


def is_synthetic(uri: str) -> bool:
    """A URI the simulator opens: synthetic:NAME or a scene YAML file."""
    return uri.startswith("synthetic:") or uri.endswith((".yaml", ".yml"))


def source_options(args: argparse.Namespace) -> dict:
    opts = {}
    for k in ("color_topic", "depth_topic", "world_frame", "camera_frame"):
        v = getattr(args, k, None)
        if v:
            opts[k] = v
    if getattr(args, "realtime", False):
        opts["realtime"] = True
    sensor = sensor_overrides(args)
    if sensor:
        src = str(getattr(args, "source", "") or "")
        if not is_synthetic(src):
            from hpt4m.errors import SourceError

            raise SourceError(f"{src}: --iris/--no-iris/--no-noise change the simulator's sensor; this is not a "
                              "synthetic scene")
        opts["sensor"] = sensor
    return opts


def add_sensor_arguments(p: argparse.ArgumentParser) -> argparse._ArgumentGroup:
    """Synthetic sources: switch sensor effects on or off (source_options passes them on)."""
    g = p.add_argument_group("synthetic sensor overrides")
    g.add_argument("--iris", dest="sim_iris", action="store_true", default=None, help="simulate auto-exposure drift")
    g.add_argument("--no-iris", dest="sim_iris", action="store_false", help="no auto-exposure drift")
    g.add_argument("--no-noise", action="store_true", help="no depth or colour noise")
    return g


def sensor_overrides(args: argparse.Namespace) -> dict:
    """The `sensor` option of a synthetic source from add_sensor_arguments' flags ({} when none is set)."""
    sensor: dict = {}
    if getattr(args, "sim_iris", None) is not None:
        sensor["iris"] = {"enabled": bool(args.sim_iris)}
    if getattr(args, "no_noise", False):
        sensor["depth_noise"] = {"enabled": False}
        sensor["color_noise"] = {"enabled": False}
    return sensor


def config_from_args(args: argparse.Namespace) -> AppConfig:
    """The engine's and the workbench's settings: configs/default.yaml, then --config."""
    return load_app_config(getattr(args, "config", None))


def add_ooi_eval_arguments(p: argparse.ArgumentParser) -> None:
    """Options shared by `eval search` and `eval clustered`."""
    add_source_arguments(p)
    p.add_argument("--json", required=True, metavar="OUT.json", help="write the metrics here")
    p.add_argument("--frames", type=int, help="only the first N frames")
    p.add_argument("--step", type=int, default=1, help="process every N-th frame (seeking sources; default 1)")
    p.add_argument("--pose", choices=("tracked", "truth"), help="override thermal.pose (truth: mapping without tracking errors)")
    p.add_argument("--model", help="override ooi.model (an ONNX model with its .yaml card)")
    p.add_argument("--width", type=int, help="synthetic sources: render at this width (height keeps 4:3)")


def add_live_argument(p: argparse.ArgumentParser) -> None:
    """--live: judge the pipeline as `serve` runs it (hpt4m_app.live: the workbench's threads, pacing and real time)."""
    p.add_argument("--live", action="store_true",
                   help="run the OOI stage as serve does (the workbench's engine and UI threads, async slice search, "
                        "real-time pacing; every frame, in real time or slower) instead of synchronously")


def apply_ooi_eval_arguments(args: argparse.Namespace, cfg: Config) -> dict:
    """Apply add_ooi_eval_arguments' --pose and --model to `cfg`; returns the source options, with --width
    (and its 4:3 height) for a synthetic source."""
    if args.pose:
        cfg.thermal.pose = args.pose
    if args.model:
        cfg.ooi.model = args.model
    opts = source_options(args)
    if args.width and is_synthetic(args.source):
        opts["width"], opts["height"] = args.width, args.width * 3 // 4
    return opts


def frames_of(src, n_frames: int, stride: int):
    """The source's frames, every `stride`th, up to `n_frames` (0 = all); seekable sources skip the rest unread."""
    n_src = src.frame_count if not n_frames else min(n_frames, src.frame_count or n_frames)
    if stride > 1 and src.seekable and n_src:
        for i in range(0, n_src, stride):
            src.seek(i)
            f = src.read()
            if f is None:
                return
            yield f
        return
    for i, f in enumerate(src):
        if n_frames and i >= n_frames:
            return
        if i % stride == 0:
            yield f
