"""Compare the thermal map's subject masks (thermal.subject_mask: column | silhouette) with `hpt4m eval thermal`.

Runs each scene with each mask, alternating (column, silhouette, column, ... with --repeat), the same settings
otherwise, and prints one table row per run: landing error, x-ray heat, switch time, and the mask against the
simulator's pixel truth (heat on the subject, subject pixels missed, object and room pixels masked).

  python scripts/subject_mask_compare.py --out /tmp/masks synthetic:clustered synthetic:two-balls \\
      --frames 1200 --stride 2 [--tracker face] [--pose truth] [--repeat 1] [--subject-at X,Y]

--subject-at moves the subject of each synthetic:NAME scene (trajectory.position) to X,Y in a copy of its scene
file, e.g. clustered's subject to 2.05,2.5: against the table's edge, leaning over the objects.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import yaml

SCENES = Path(__file__).resolve().parents[1] / "configs" / "scenes"

MASKS = ("column", "silhouette")


def run_one(source: str, mask: str, out: Path, args) -> dict:
    cfg = out / f"{mask}-{args.tracker or 'default'}.yaml"
    lines = [f"thermal:\n  subject_mask: {mask}\n"]
    if args.tracker:
        lines.append(f"tracker:\n  kind: {args.tracker}\n")
    cfg.write_text("".join(lines))
    js = out / f"{Path(source.replace(':', '_')).stem}-{mask}-{args.pose}-{args.tracker or 'default'}.json"
    cmd = [sys.executable, "-m", "hpt4m_app.cli", "--config", str(cfg), "eval", "thermal", source, "--json", str(js),
           "--pose", args.pose, "--occlusion", args.occlusion, "--frames", str(args.frames), "--stride", str(args.stride)]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return json.loads(js.read_text())


def moved_subject(source: str, at: str, out: Path) -> str:
    """A copy of scene synthetic:NAME with the subject's trajectory.position at `at` ("X,Y"); its file path."""
    name = source.split(":", 1)[1]
    scene = yaml.safe_load((SCENES / f"{name}.yaml").read_text())
    scene["trajectory"]["position"] = [float(v) for v in at.split(",")]
    scene["name"] = f"{name}-at-{at.replace(',', '-')}"
    path = out / f"{scene['name']}.yaml"
    path.write_text(yaml.safe_dump(scene, sort_keys=False))
    return str(path)


def row(source: str, mask: str, res: dict, occ: str) -> str:
    r = res["occlusion"][occ]
    pct = lambda v: "-" if v is None else f"{100 * v:.2f}"
    cm = lambda v: "-" if v is None else f"{100 * v:.1f}"
    s = lambda v: "-" if v is None else f"{v:.2f}"
    le, sw = r["landing_error_m"], r["switch_time_s"]
    return (f"| {source} | {mask} | {res['pose_rate'] * 100:.0f} | {cm(le['mean'])} / {cm(le['max'])} | "
            f"{pct(r['xray_heat_fraction'])} | {s(sw['mean'])} | {pct(r.get('subject_heat_fraction'))} | "
            f"{pct(r.get('subject_missed_fraction'))} | {pct(r.get('object_masked_fraction'))} | "
            f"{pct(r.get('other_masked_fraction'))} |")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("sources", nargs="+")
    p.add_argument("--out", required=True, help="folder for the configs and eval JSON")
    p.add_argument("--pose", choices=("truth", "tracked"), default="tracked")
    p.add_argument("--tracker", help="tracker.kind (default: the config's)")
    p.add_argument("--occlusion", default="visibility")
    p.add_argument("--frames", type=int, default=0)
    p.add_argument("--stride", type=int, default=2)
    p.add_argument("--subject-at", metavar="X,Y", help="move each synthetic scene's subject here (a scene copy)")
    p.add_argument("--repeat", type=int, default=1, help="runs of each mask, alternating")
    args = p.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print("| source | mask | pose % | landing mean / max cm | x-ray % | switch s | heat on subject % | "
          "subject missed % | objects masked % | room masked % |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for source in args.sources:
        if args.subject_at:
            source = moved_subject(source, args.subject_at, out)
        for _ in range(args.repeat):
            for mask in MASKS:
                print(row(source, mask, run_one(source, mask, out, args), args.occlusion), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
