#!/usr/bin/env python3
"""The ten-character crowd (scenes/crowd.toml) in both modes: the README's
crowd table and figure.

1. The crowd procedural and simulated, 48 frames each, at the scene's spread
   and at twice it (four times the area): the median frame time over frames
   12-48 (and the hair and procedural build within it), frames per second,
   peak resident memory, the peak fire grid (state + solver scratch bytes,
   active voxels) and the fire-follows-hair score, printed as a markdown
   table, with the change in peak memory and grid when spread.
2. Frames 24 and 48 of both modes side by side: docs/crowd.png.

Usage: python3 benches/crowd.py [WORK_DIR]   (default target/crowd)

Wall times on this machine; the machine is shared, so read the ratios more
than the absolutes.
"""
import json
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = ROOT / "target" / "release" / "firehair"
SCENE = ROOT / "scenes" / "crowd.toml"


def simulate(out, procedural, spread):
    args = [str(BIN), "simulate", str(SCENE), "-q", "-o", str(out), "--set", f"crowd.spread={spread}"]
    if procedural:
        args.append("--procedural")
    subprocess.run(args, check=True, cwd=ROOT)


def summary(out):
    rows = [json.loads(l) for l in (out / "crowd.log.jsonl").read_text().splitlines()]
    late = [r for r in rows if r["frame"] >= 12]
    med = lambda f: statistics.median(f(r) for r in late)
    score = subprocess.run([str(BIN), "score", str(out), "--frames", "12-48", "--json"],
                           check=True, capture_output=True, text=True, cwd=ROOT).stdout
    return {
        "frame": med(lambda r: r["seconds"]),
        "hair": med(lambda r: r["hair_seconds"]),
        "build": med(lambda r: (r.get("procedural") or {}).get("seconds", 0.0)),
        "pyro": med(lambda r: sum(r["pyro"]["times"].values())),
        "rss": max(r["rss_bytes"] for r in rows) / 2**20,
        "grid": max(r["pyro"]["state_bytes"] + r["pyro"]["scratch_bytes"] for r in rows) / 2**20,
        "voxels": max(r["pyro"]["active_voxels"] for r in rows),
        "score": json.loads(score)["summary"]["mean"],
    }


def main():
    work = Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "target" / "crowd")
    work.mkdir(parents=True, exist_ok=True)
    subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "firehair"], check=True, cwd=ROOT)
    results = {}
    for procedural in (True, False):
        for spread in (1, 2):
            mode = "procedural" if procedural else "simulated"
            out = work / f"{mode}_spread{spread}"
            simulate(out, procedural, spread)
            results[(mode, spread)] = (out, summary(out))
    print("| mode | spread | frame (s) | frames/s | hair (s) | fire (s) | peak memory | peak grid "
          "| active voxels | follow / near / cover / along (mean) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (mode, spread), (_, s) in results.items():
        fire = s["build"] if mode == "procedural" else s["pyro"]
        sc = s["score"]
        print(f"| {mode} | {spread} | {s['frame']:.3f} | {1 / s['frame']:.1f} | {s['hair']:.3f} | {fire:.3f} "
              f"| {s['rss']:.0f} MiB | {s['grid']:.1f} MiB | {s['voxels']} "
              f"| {sc['follow']:.3f} / {sc['near']:.3f} / {sc['cover']:.3f} / {sc['along']:.3f} |")
    for mode in ("procedural", "simulated"):
        a, b = results[(mode, 1)][1], results[(mode, 2)][1]
        print(f"{mode}: spread 2 changes peak memory by {100 * (b['rss'] / a['rss'] - 1):+.1f} %, "
              f"the peak grid by {100 * (b['grid'] / a['grid'] - 1):+.1f} %, "
              f"active voxels by {100 * (b['voxels'] / a['voxels'] - 1):+.1f} %")
    subprocess.run([str(BIN), "render", str(results[("simulated", 1)][0]), str(results[("procedural", 1)][0]),
                    "--frames", "24,48", "-q", "-o", str(work / "render"),
                    "--sheet", str(ROOT / "docs" / "crowd.png")], check=True, cwd=ROOT)


if __name__ == "__main__":
    main()
