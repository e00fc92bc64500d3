#!/usr/bin/env bash
# Thesis Fig 8.31: the four looks side by side, a column per look, rows at
# frames FRAMES/2 and FRAMES (24 and 48 by default), into docs/fig8_31.png.
#
# Usage: benches/fig8_31.sh [VOXEL_SIZE] [FRAMES] [WORK_DIR]
#   VOXEL_SIZE  pyro.voxel_size in metres; empty or "-" keeps each look's own (0.01 m)
#   FRAMES      last frame to simulate (default 48); the sheet shows FRAMES/2 and FRAMES
#   WORK_DIR    where the caches and per-frame renders go (default target/fig8_31)
#
# A quick check at coarse voxels: benches/fig8_31.sh 0.02
# Each look's cache folder holds its effective scene (<look>.scene.toml), which
# `firehair render` reads for the camera and the character.
set -euo pipefail
cd "$(dirname "$0")/.."

voxel=${1:-}
frames=${2:-48}
work=${3:-target/fig8_31}
if ! [[ "$frames" =~ ^[0-9]+$ ]] || [ "$frames" -lt 2 ]; then
    echo "error: FRAMES must be a whole number of at least 2, got '$frames'" >&2
    exit 2
fi

cargo build --release --quiet
bin=target/release/firehair
looks=(stiff_short_walk soft_curly_walk soft_long_dance soft_straight_walk)
set_args=()
if [ -n "$voxel" ] && [ "$voxel" != "-" ]; then
    set_args=(--set "pyro.voxel_size=$voxel")
fi

dirs=()
for look in "${looks[@]}"; do
    out="$work/$look"
    echo "== $look: frames 1-$frames ${set_args[*]:-} into $out" >&2
    "$bin" simulate "scenes/$look.toml" --out "$out" --frames "1-$frames" "${set_args[@]}"
    # Older builds of simulate do not write the effective scene: the look's
    # own file then stands in (same camera, character and frame_start).
    if [ ! -f "$out/$look.scene.toml" ]; then
        cp "scenes/$look.toml" "$out/$look.scene.toml"
    fi
    dirs+=("$out")
done

mkdir -p docs
"$bin" render "${dirs[@]}" --frames "$((frames / 2)),$frames" --out "$work/render" \
    --sheet docs/fig8_31.png
echo "wrote docs/fig8_31.png" >&2
