"""Soak the workbench: `serve` on a looping recording with one headless client for N minutes, a parameter changed
and a seek every minute; writes soak.json (samples and trends) and soak.png (the plot) into --out.

    python scripts/soak.py --minutes 60 --out soak/ [SOURCE] [--warmup-min 5] [--sample-s 10] [--change-s 60]

With no SOURCE it records the first --frames (default 600) frames of synthetic:search-room once into
OUT/recording (an HPT4M recording: PNG colour and depth, as a camera's recording is) and serves that, so the
frames are decoded as they play and the simulator's render does not set the pace. hpt4m_app.soak does the work.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("source", nargs="?", help="what to serve (default: a recording of synthetic:search-room)")
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--frames", type=int, default=600, help="frames of the default recording")
    ap.add_argument("--warmup-min", type=float, default=5.0, help="minutes left out of the trends")
    ap.add_argument("--sample-s", type=float, default=10.0)
    ap.add_argument("--change-s", type=float, default=60.0, help="seconds between parameter changes and seeks")
    ap.add_argument("--config", help="a --config file for the workbench")
    args = ap.parse_args()

    from hpt4m_app.settings import load_app_config
    from hpt4m_app.soak import soak, write
    from hpt4m_app.threads import limit_blas_threads

    limit_blas_threads()
    source = args.source
    if source is None:
        rec = args.out / "recording"
        if not (rec / "meta.yaml").exists():
            print(f"soak: recording {args.frames} frames of synthetic:search-room into {rec}", flush=True)
            subprocess.run([sys.executable, "-m", "hpt4m_app.cli", "record", "synthetic:search-room", "--out",
                            str(rec), "--frames", str(args.frames)], check=True)
        source = str(rec)
    report = soak(load_app_config(args.config), source, minutes=args.minutes, sample_every_s=args.sample_s,
                  change_every_s=args.change_s, warmup_min=args.warmup_min, log=lambda s: print(s, flush=True))
    js, png = write(report, args.out)
    print(f"soak: {js}, {png}; trends after {args.warmup_min:g} min: {report.trends()}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
