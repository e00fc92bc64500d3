#!/usr/bin/env python3
"""Procedural fire-hair (thesis §9.1) beside the simulated shot: the README's
procedural table and figures.

1. The default shot simulated and procedural (48 frames each), side by side at
   frames 24 and 48: docs/procedural_vs_simulated.png.
2. Every shipped look in procedural mode (48 frames, scored over frames
   12-48): follow, near, cover, along (min / mean), the median frame time, the
   median procedural build and peak memory, printed as a markdown table, and
   the looks at frames 24 and 48: docs/procedural_looks.png.

Usage: python3 benches/procedural_looks.py [WORK_DIR]   (default target/procedural_looks)

Times are wall times on this machine (the run log's `seconds` per frame and
`procedural.seconds`); the machine is shared, so run it on a quiet one and
read the ratios more than the absolutes.
"""
import json
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = ROOT / "target" / "release" / "firehair"
LOOKS = ["default", "stiff_short_walk", "soft_curly_walk", "soft_long_dance",
         "soft_straight_walk", "usd_character", "usd_groom"]


def run(args):
    subprocess.run([str(BIN), *args], check=True, cwd=ROOT)


def simulate(look, out, procedural):
    args = ["simulate", "-q", "-o", str(out)]
    if look != "default":
        args.insert(1, str(ROOT / "scenes" / f"{look}.toml"))
    if procedural:
        args.append("--procedural")
    run(args)


def log_rows(out):
    (log,) = out.glob("*.log.jsonl")
    rows = [json.loads(l) for l in log.read_text().splitlines()]
    return [r for r in rows if r["frame"] >= 12]


def scores(out):
    text = subprocess.run([str(BIN), "score", str(out), "--frames", "12-48", "--json"],
                          check=True, capture_output=True, text=True, cwd=ROOT).stdout
    return json.loads(text)["summary"]


def main():
    work = Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "target" / "procedural_looks")
    work.mkdir(parents=True, exist_ok=True)
    subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "firehair"], check=True, cwd=ROOT)
    # 1. The default shot both ways.
    sim, proc_ = work / "simulated", work / "procedural"
    simulate("default", sim, False)
    simulate("default", proc_, True)
    run(["render", str(sim), str(proc_), "--frames", "24,48", "-q", "-o", str(work / "render_pair"),
         "--sheet", str(ROOT / "docs" / "procedural_vs_simulated.png")])
    s_rows, p_rows = log_rows(sim), log_rows(proc_)
    med = lambda rows, f: statistics.median(f(r) for r in rows)
    pyro = med(s_rows, lambda r: sum(r["pyro"]["times"].values()) + r["control_seconds"] + r["fuel_seconds"])
    build = med(p_rows, lambda r: r["procedural"]["seconds"])
    print(f"default shot, median over frames 12-48: simulated frame {med(s_rows, lambda r: r['seconds']):.4f} s "
          f"(pyro + control + fuel {pyro:.4f} s), procedural frame {med(p_rows, lambda r: r['seconds']):.4f} s "
          f"(build {build:.4f} s): the fire {pyro / build:.1f}x faster; peak memory "
          f"{max(r['rss_bytes'] for r in s_rows) / 2**20:.0f} MiB simulated, "
          f"{max(r['rss_bytes'] for r in p_rows) / 2**20:.0f} MiB procedural")
    # 2. Every look, procedural.
    print("\n| look | follow min / mean | near min / mean | cover min / mean | along min / mean "
          "| frame (s) | build (s) | peak memory |")
    print("|---|---|---|---|---|---|---|---|")
    outs = []
    for look in LOOKS:
        out = work / f"{look}_procedural"
        if look == "default":
            out = proc_
        else:
            simulate(look, out, True)
        outs.append(out)
        s, rows = scores(out), log_rows(out)
        cell = lambda k: f"{s['min'][k]:.3f} / {s['mean'][k]:.3f}"
        print(f"| {look} | {cell('follow')} | {cell('near')} | {cell('cover')} | {cell('along')} "
              f"| {med(rows, lambda r: r['seconds']):.3f} | {med(rows, lambda r: r['procedural']['seconds']):.4f} "
              f"| {max(r['rss_bytes'] for r in rows) / 2**20:.0f} MiB |")
    run(["render", *map(str, outs[1:5]), "--frames", "24,48", "-q", "-o", str(work / "render_looks"),
         "--sheet", str(ROOT / "docs" / "procedural_looks.png")])


if __name__ == "__main__":
    main()
