"""The workbench's state, apart from viser so that it is tested without a browser.

params (live parameters), playback, pacing (rate limits and meters), events (the event log), history (the
yaw plot), views (what one frame draws), colouring, decimation (the display cloud) and files (names, PLY,
the source picker). The engine (hpt4m) never imports these; app/workbench.py and app/panels/ wire them to viser.
"""
