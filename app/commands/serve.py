"""Serve the live workbench: a browser page showing the cloud, head pose, heat map and OOIs, with live tuning.

With no SOURCE it plays the configured demo (synthetic:search-room) in a loop. Binds 127.0.0.1 unless
--host says otherwise. Ctrl-C stops cleanly and finishes any recording.
"""

from __future__ import annotations

import time

from .common import config_from_args

HELP = "live 3D workbench in the browser (default: the synthetic search-room demo)"


def add_arguments(p) -> None:
    p.add_argument("source", nargs="?", help="source URI or path (default: server.source, synthetic:search-room)")
    p.add_argument("--host", help="address to bind (default 127.0.0.1; 0.0.0.0 shares it on the network under the "
                   "LAN rules: viewing and control need the tokens printed at start; docs/hardening.md)")
    p.add_argument("--public-view", action="store_true", help="on the network, anyone who reaches the port may watch "
                   "read-only without the view token (control still needs the control token); server.public_view")
    p.add_argument("--port", type=int, help="TCP port (default 8080); fails if it is taken")
    p.add_argument("--verbose", action="store_true", help="print viser's connection log")
    for flag, what in (("--color-topic", "colour image topic"), ("--depth-topic", "depth image topic"),
                       ("--world-frame", "world frame of the camera pose from tf"),
                       ("--camera-frame", "camera frame of the camera pose from tf")):
        p.add_argument(flag, help=f"ROS bags and ros2: sources: the {what} (see `hpt4m process --help`)")
    p.add_argument("--ros2", action="store_true", help="publish ROS 2 topics over DDS (/tf, /hpt4m/head_pose, "
                   "/hpt4m/thermal, /hpt4m/ooi, /hpt4m/events) on ROS_DOMAIN_ID; see server.ros2 and docs/bridges.md")
    p.add_argument("--foxglove", nargs="?", const="", metavar="[HOST:]PORT",
                   help="also serve Foxglove's WebSocket protocol (default 127.0.0.1:8765, server.foxglove): the "
                   "topics of process --mcap, the sliders as parameters; see docs/bridges.md")


def run(args) -> int:
    import faulthandler
    import signal

    from hpt4m_app.workbench import Workbench

    if hasattr(signal, "SIGUSR1"):  # `kill -USR1 PID`: every thread's stack on stderr, to see where a hung serve is
        faulthandler.register(signal.SIGUSR1, all_threads=True)
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        # started with SIGINT ignored (inherited: a background job of a script, or a parent that ignores it -- the
        # test suite's process was seen to): Python then installs no KeyboardInterrupt, and "Ctrl-C to stop", or
        # `kill -INT`, would never stop it
        signal.signal(signal.SIGINT, signal.default_int_handler)
    cfg = config_from_args(args)
    from .common import source_options

    wb = Workbench(cfg, args.source, host=args.host, port=args.port, verbose=args.verbose,
                   source_options=source_options(args), public_view=True if args.public_view else None)
    if getattr(args, "ros2", False) or cfg.server.ros2.enabled:
        from hpt4m_app.bridges.ros2 import Ros2Bridge

        wb.bridges.append(Ros2Bridge(cfg.server.ros2))
    fox = cfg.server.foxglove
    if getattr(args, "foxglove", None) is not None or fox.enabled:
        from hpt4m_app.bridges.foxglove import FoxgloveBridge, parse_address

        host, port = parse_address(args.foxglove or "", fox.host, fox.port)
        wb.bridges.append(FoxgloveBridge(host, port, roles=wb.roles, cloud_hz=fox.cloud_hz, thermal_hz=fox.thermal_hz,
                                         scene_hz=fox.scene_hz, backlog=fox.backlog, public_view=wb.public_view,
                                         max_clients=cfg.server.max_clients))
    wb.start()
    try:
        print(f"hpt4m serve: {wb.session.source_uri} at {wb.url}  (Ctrl-C to stop)", flush=True)
        for bridge in wb.bridges:
            print(f"hpt4m serve: {bridge.status()}", flush=True)
        if not wb.lan:
            print(f"hpt4m serve: control token {wb.roles.token} (the first browser controls; another takes over by "
                  "entering it under Role)", flush=True)
        else:  # the LAN rules (hpt4m_app.gate): the links carry the tokens; keep the control link to yourself
            urls = wb.share_urls()
            print(f"hpt4m serve: control token {wb.roles.token} (shared on the network: nobody controls until a page "
                  "presents it, in its link or under Role)", flush=True)
            print(f"hpt4m serve: control link (operator): {urls['control']}", flush=True)
            print(f"hpt4m serve: view link (read-only):   {urls['view']}" + ("  (--public-view: no token needed)"
                  if wb.public_view else ""), flush=True)
            print(f"hpt4m serve: at most {cfg.server.max_clients} pages at once (server.max_clients)", flush=True)
        for bridge in wb.bridges:
            if getattr(bridge, "name", "") != "foxglove":
                continue
            print("hpt4m serve: a Foxglove client sets the engine's parameters once it has set the parameter "
                  "hpt4m.control_token to that token", flush=True)
            if bridge.gate is not None:  # on the network: Foxglove's connection needs a token in its URL too
                print(f"hpt4m serve: Foxglove on the network: open {bridge.share_url()} in Foxglove (the control "
                      "token in place of the view token lets nothing more: parameters need hpt4m.control_token)",
                      flush=True)
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        print("hpt4m serve: stopping", flush=True)
        for bridge in wb.bridges:  # what each published and dropped, for the log
            print(f"hpt4m serve: {bridge.status()}", flush=True)
    finally:
        wb.stop()
    return 0
