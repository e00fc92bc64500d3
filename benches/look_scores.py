#!/usr/bin/env python3
"""The fire-follows-hair table: every shipped look at its own resolution, with the control field
on (pyro.ratio = 1) and off (pyro.ratio = 0), scored by `firehair score` on every frame from 12 to
the end; prints the per-frame minimum and mean of each number as a Markdown table (README's).

    python3 benches/look_scores.py [--frames 48] [--work DIR] [--looks default,stiff_short_walk,...]
                                   [--ratios 1,0] [--set section.key=value ...]

Targets (frames 12 to the end, ratio 1): follow >= 0.6, near >= 0.95, cover >= 0.8, along >= 0.7;
at ratio 0 follow or along is at least 0.2 lower. `along` is measured relative to the hair's own
motion; `along_world` (the world-frame cosine) is shown beside it. Needs cargo (builds the release
binary first). A full run of the five scenes at both ratios takes about 20-40 minutes on 2 cores.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
LOOKS = ["default", "stiff_short_walk", "soft_curly_walk", "soft_long_dance", "soft_straight_walk"]
KEYS = ["follow", "near", "cover", "along", "along_world"]
TARGET = {"follow": 0.6, "near": 0.95, "cover": 0.8, "along": 0.7}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=48)
    ap.add_argument("--work", default=None, help="scratch folder for the caches (default: a temporary one)")
    ap.add_argument("--looks", default=",".join(LOOKS))
    ap.add_argument("--ratios", default="1,0")
    ap.add_argument("--set", action="append", default=[], help="extra scene override for every run")
    ap.add_argument("--exe", default=None, help="firehair binary (default: build the release one)")
    a = ap.parse_args()
    exe = a.exe
    if exe is None:
        subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)
        exe = os.path.join(ROOT, "target", "release", "firehair")
    work = a.work or tempfile.mkdtemp(prefix="firehair_looks_")
    rows = []
    for look in a.looks.split(","):
        for ratio in a.ratios.split(","):
            out = os.path.join(work, f"{look}_ratio{ratio}")
            cmd = [exe, "simulate"]
            if look != "default":
                cmd.append(os.path.join(ROOT, "scenes", f"{look}.toml"))
            cmd += ["--out", out, "--frames", f"1-{a.frames}", "--set", f"pyro.ratio={ratio}", "-q"]
            for s in a.set:
                cmd += ["--set", s]
            print("+ " + " ".join(cmd), file=sys.stderr, flush=True)
            subprocess.run(cmd, check=True)
            doc = json.loads(subprocess.run(
                [exe, "score", out, "--json", "--frames", f"12-{a.frames}"],
                check=True, capture_output=True, text=True).stdout)
            s = doc["summary"]
            rows.append((look, ratio, s["min"], s["mean"], s["frames"]))
    print(f"| scene | ratio | frames | " + " | ".join(f"{k} min / mean" for k in KEYS) + " |")
    print("|---|---|---|" + "---|" * len(KEYS))
    for look, ratio, mn, me, n in rows:
        cells = []
        for k in KEYS:
            ok = "" if ratio != "1" or k not in TARGET or mn[k] >= TARGET[k] else " ✗"
            cells.append(f"{mn[k]:.3f} / {me[k]:.3f}{ok}")
        print(f"| {look} | {ratio} | 12–{a.frames} | " + " | ".join(cells) + " |")
    by = {(l, r): (mn, me) for l, r, mn, me, _ in rows}
    for look in a.looks.split(","):
        if (look, "1") in by and (look, "0") in by:
            (m1, e1), (m0, e0) = by[(look, "1")], by[(look, "0")]
            print(f"{look}: ratio 1 - ratio 0 (means): follow {e1['follow'] - e0['follow']:+.3f}, "
                  f"along {e1['along'] - e0['along']:+.3f}")
    print(f"caches in {work}", file=sys.stderr)


if __name__ == "__main__":
    main()
