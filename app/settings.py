"""The workbench's settings: the `server` section of configs/default.yaml, and the application's config (the
engine's sections plus that one). The CLI verbs read AppConfig; the engine takes its Config part, which AppConfig is.

    cfg = load_app_config(path)     # configs/default.yaml, then the user file `path`, every key checked
    cfg.server.port, cfg.thermal.heat_rate

`python -m hpt4m_app.settings` regenerates configs/default.yaml from this schema (the engine's sections and this
one).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Union

from hpt4m.config import DEFAULT_CONFIG, DEFAULT_YAML_HEADER, Config, load_config, param
from hpt4m.schema import yaml_text

__all__ = ["FoxgloveConfig", "Ros2Config", "ServerConfig", "AppConfig", "as_app_config", "load_app_config", "default_yaml_text"]


@dataclass
class FoxgloveConfig:
    """The live Foxglove bridge (`serve --foxglove`): foxglove-sdk's WebSocket server beside the workbench."""

    enabled: bool = param(False, "Start the Foxglove WebSocket server with `hpt4m serve` (also: serve --foxglove).")
    host: str = param("127.0.0.1", "Address to bind; another than loopback shares it on the network, where a client "
                      "needs the view or control token in its URL (?token=; docs/hardening.md).")
    port: int = param(8765, "TCP port of the Foxglove WebSocket server (Foxglove's default).", min=1, max=65535)
    cloud_hz: float = param(5.0, "Most /cloud (current point cloud) messages per second.", min=0.1, max=60.0, unit="Hz")
    thermal_hz: float = param(2.0, "Most /thermal (the thermal map as a VoxelGrid) messages per second.", min=0.1, max=60.0, unit="Hz")
    scene_hz: float = param(5.0, "Most /ooi (OOI boxes) updates per second.", min=0.1, max=60.0, unit="Hz")
    backlog: int = param(1024, "Messages queued per client; a slower client loses the oldest (and the engine never "
                         "waits for it).", min=8, max=100_000)


@dataclass
class Ros2Config:
    """The ROS 2 bridge (`serve --ros2`): results as ROS 2 topics over DDS, for nodes on rmw_cyclonedds_cpp."""

    enabled: bool = param(False, "Publish /tf, /tf_static, /hpt4m/head_pose, /hpt4m/thermal, /hpt4m/ooi and /hpt4m/events "
                          "(`serve --ros2` sets it).")
    domain_id: int = param(-1, "DDS domain (ROS 2's ROS_DOMAIN_ID); -1: the ROS_DOMAIN_ID environment variable, 0 when "
                           "unset.", min=-1, max=232)
    dds_config: str = param("", "Cyclone DDS XML configuration (a file, file:// URI or XML text); empty: CYCLONEDDS_URI "
                            "or Cyclone's defaults.")
    interface: str = param("", "Network interface the DDS participant keeps to (e.g. lo, eth0); empty: dds_config's "
                           "or Cyclone's choice.")
    world_frame: str = param("world", "tf frame of the map (the world); set it to your map frame when the camera "
                             "pose comes from your tf tree.")
    camera_frame: str = param("hpt4m_camera", "tf frame of the camera (optical axes: x right, y down, z forward).")
    head_frame: str = param("hpt4m_head", "tf frame of the tracked head (x along the gaze).")


@dataclass
class ServerConfig:
    """The viser workbench."""

    host: str = param("127.0.0.1", "Address to bind; another than loopback (0.0.0.0) shares the page on the network "
                      "under the LAN rules: viewing and control need the tokens `serve` prints (docs/hardening.md).")
    port: int = param(8080, "TCP port of the workbench page.", min=1, max=65535)
    network_rules: str = param("auto", "Who may view and control: auto (loopback: the first browser controls; any "
                               "other address: the LAN rules), lan (the LAN rules on any address, loopback too).",
                               choices=("auto", "lan"))
    public_view: bool = param(False, "Under the LAN rules, let anyone who reaches the port watch read-only without "
                              "the view token (control still needs the control token); also: serve --public-view.")
    max_clients: int = param(8, "Most pages (websocket clients) connected at once; one more gets a 'workbench is "
                             "full' page instead of slowing everyone down.", min=1, max=256)
    source: str = param("synthetic:search-room", "Source played when `hpt4m serve` gets none (in a loop).")
    scenes: list = param([], "Simulator scenes the browser's source picker offers (names in configs/scenes/); "
                         "empty: every shipped scene.")
    recordings_dir: str = param("recordings", "Folder whose recordings the source picker offers, and where record writes.")
    output_dir: str = param("output", "Folder for snapshots (PLY + PNG + parameters) and saved configs.")
    training_dir: str = param("training", "Folder for captured ROI crops, DIR/CLASS/*.png, as train-ooi reads them.")
    models_dir: str = param("models", "Folder of trained .onnx classifiers (train-ooi --out) the Model dropdown offers, "
                            "with static/models/ and output_dir.")
    tracker_process: bool = param(True, "Run a built-in head tracker in a process of its own while serving and in "
                                  "process: its Python work then takes no GIL from the engine, UI and server threads "
                                  "(on 2 cores the workbench kept 30 fps with it, 25 without).")
    reconnect_interval: float = param(1.0, "Seconds between attempts to reopen a live camera that stopped or was unplugged "
                                      "(the map and OOIs are kept meanwhile).", min=0.1, max=60.0, unit="s")
    color_mode: str = param("thermal", "Cloud colouring: heat over the camera colours, camera colours, or heat only.",
                            choices=("thermal", "rgb", "heat"))
    heat_color: str = param("heat", "Heat voxels with several people: the heat palette, or each in the colour of the "
                            "person whose layer is hottest there (fading towards the background where cooler). No effect for one person.",
                            choices=("heat", "by person"))
    point_size: float = param(0.012, "Size of one displayed point.", min=0.001, max=0.1, unit="m")
    decimation: int = param(0, "Display pixel stride; 0 = automatic, keeping at most max_points points.", min=0, max=16, unit="px")
    max_points: int = param(100_000, "Automatic decimation keeps the displayed cloud at or under this many points.", min=1000, max=2_000_000)
    max_update_hz: float = param(30.0, "Most browser updates per second; the engine runs at the source's rate regardless.", min=1.0, max=120.0, unit="Hz")
    geometry_hz: float = param(5.0, "Most point-geometry resends per second when the depth changes (colours update every time).", min=0.1, max=60.0, unit="Hz")
    events_shown: int = param(12, "Events the log panel shows, newest first.", min=1, max=200)
    yaw_window: float = param(10.0, "Seconds of tracked/true yaw the plot shows.", min=1.0, max=120.0, unit="s")
    ros2: Ros2Config = field(default_factory=Ros2Config)
    foxglove: FoxgloveConfig = field(default_factory=FoxgloveConfig)


@dataclass
class AppConfig(Config):
    """Every tunable of the engine and the workbench."""

    server: ServerConfig = field(default_factory=ServerConfig)

    app_sections = ()  # the server section is a field here: nothing left to skip


def as_app_config(config: Config) -> AppConfig:
    """An engine Config as the application's (the same sections, the workbench's settings at their defaults): a
    program that embeds a Session may hand it the engine's config; an AppConfig comes back as it is."""
    if isinstance(config, AppConfig):
        return config
    return AppConfig(**{f.name: getattr(config, f.name) for f in dataclasses.fields(Config)})


def load_app_config(path: Optional[Union[str, Path]] = None, *, overrides: Optional[dict] = None) -> AppConfig:
    """configs/default.yaml, then the user file `path` (only the keys it names), then `overrides`: the engine's
    sections and the workbench's, each key checked (an unknown key is an error naming it)."""
    return load_config(path, overrides=overrides, schema=AppConfig)


def default_yaml_text() -> str:
    """configs/default.yaml as generated from the schema: every key, its doc, unit and range as comments."""
    return yaml_text(AppConfig(), DEFAULT_YAML_HEADER)


def main(argv: Optional[list[str]] = None) -> int:
    """`python -m hpt4m_app.settings [--check]`: write configs/default.yaml from the schema, or only check it."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m hpt4m_app.settings",
                                 description="Regenerate configs/default.yaml from the config schema (every key, its "
                                             "doc, unit and range), after a schema change.")
    ap.add_argument("--check", action="store_true",
                    help="write nothing: exit 1 if the file differs from what the schema generates")
    args = ap.parse_args(argv)
    text = default_yaml_text()
    if args.check:
        same = DEFAULT_CONFIG.read_text() == text
        print(f"{DEFAULT_CONFIG}: {'up to date' if same else 'out of date: run python -m hpt4m_app.settings'}")
        return 0 if same else 1
    DEFAULT_CONFIG.write_text(text)
    print(f"wrote {DEFAULT_CONFIG}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
