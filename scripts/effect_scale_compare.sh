#!/usr/bin/env bash
# The effect radius against a coarser simulation (issue 23, item 2): the
# built-in wave-2d simulated at about 3,000 particles and at about 48,000
# (R 4x smaller), the fine run rendered at effect_radius 4 and the coarse one
# at 1, both in the flat look at 1280x720 over the same view; then
# scripts/effect_scale_compare.py compares isolated droplets, their area,
# crest and foam counts and the bodies' silhouettes on the frames after the
# first second.
# usage: scripts/effect_scale_compare.sh [WORK_DIR (target/effect-scale)] [PRESET (wave-2d)]
# env: BIN (the kanagawa binary), PY (python with numpy, scipy, pillow), E (4),
# FINE (48000), COARSE (3000), VIEW
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/kanagawa}
PY=${PY:-python3}
WORK=${1:-target/effect-scale}
PRESET=${2:-wave-2d}
E=${E:-4}
COARSE=${COARSE:-3000}
FINE=${FINE:-48000}
VIEW=${VIEW:-0,-0.05,5,2.7625}
mkdir -p "$WORK"
for n in "$COARSE" "$FINE"; do
    [ -d "$WORK/sim-$n" ] || "$BIN" simulate wave-2d --particles "$n" --out "$WORK/sim-$n" >/dev/null
done
flat=(--size 1280x720 --view "$VIEW" --set background=#ffffff --set water_fill=#0000ff
    --set water_line=#0000ff --set concave_enabled=false --set bubbles_enabled=false
    --set foam_enabled=false --set streak_opacity=0 --overwrite)
r=$("$BIN" info "$WORK/sim-$COARSE" | awk '$1 == "radius" {print $2; exit}')
"$BIN" render "$WORK/sim-$COARSE" --preset "$PRESET" "${flat[@]}" --out "$WORK/coarse" >/dev/null 2>&1
"$BIN" render "$WORK/sim-$FINE" --preset "$PRESET" --set effect_radius="$E" "${flat[@]}" --out "$WORK/fine" >/dev/null 2>&1
"$BIN" stats "$WORK/sim-$COARSE" --preset "$PRESET" --json >"$WORK/coarse.json" 2>/dev/null
"$BIN" stats "$WORK/sim-$FINE" --preset "$PRESET" --set effect_radius="$E" --json >"$WORK/fine.json" 2>/dev/null
fps=$("$BIN" info "$WORK/sim-$COARSE" | grep -o '[0-9.]* fps' | head -n 1 | cut -d' ' -f1)
first=$("$PY" -c "print(int(round(float('$fps'))) + 1)")
"$PY" scripts/effect_scale_compare.py "$WORK/coarse" "$WORK/fine" "$WORK/coarse.json" "$WORK/fine.json" "$VIEW" "$r" "$first"
