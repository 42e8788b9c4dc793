#!/usr/bin/env bash
# The look on runs the project was never tuned on: ../shared/tools' MLS-MPM and FLIP generators with
# other scenes and resolutions (an MPM drop at N_GRID 160, a FLIP dam break at N 100), made once into
# OUT (skipped when there), then every 2D preset measured with ../shared/tools/look2d_v2.sh at
# 1280×720, read as a user would (--fps 50, the radius estimated).
# usage: scripts/held_out_runs.sh [FRAMES (default 1..:3)] [PRESETS...]
# env: BIN (the kanagawa binary), TOOLS, OUT (default /tmp/kanagawa-held-out), PY (a Python with
# numpy, scipy, pillow and, for the MPM run, taichi; about 3 minutes each on one core)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/kanagawa}
TOOLS=${TOOLS:-../shared/tools}
OUT=${OUT:-/tmp/kanagawa-held-out}
PY=${PY:-python3}
FR=${1:-1..:3}; shift || true
PRESETS=${*:-splash-2d wave-2d rain-2d fountain-2d bubbles-2d}
mkdir -p "$OUT"
if [ ! -d "$OUT/mpm-drop" ]; then
  # A pool with a block falling into it, instead of the dam break's column.
  "$PY" - "$TOOLS/mpm_water.py" "$OUT/mpm_drop.py" <<'EOF'
import sys
src = open(sys.argv[1]).read()
old = """if scene != 'dambreak':
    sys.exit('scene: dambreak')
lo, hi = [0.02] * dim, [0.4] * dim; hi[1] = 0.6
if dim == 3: hi[2] = 0.3
pts = box(lo, hi)"""
assert old in src, 'mpm_water.py changed: update scripts/held_out_runs.sh'
src = src.replace(old, """if scene != 'drop' or dim != 2:
    sys.exit('scene: drop, 2D')
pts = np.concatenate([box([0.02, 0.02], [0.98, 0.18]), box([0.35, 0.45], [0.6, 0.7])])""")
open(sys.argv[2], 'w').write(src)
EOF
  TI_NUM_THREADS=1 "$PY" "$OUT/mpm_drop.py" drop 2 "$OUT/mpm-drop.tmp" 51 160 >/dev/null
  mv "$OUT/mpm-drop.tmp" "$OUT/mpm-drop"
fi
if [ ! -d "$OUT/flip-dambreak" ]; then
  # A column against the left wall, instead of the drop's block and pool.
  sed -e "s/if scene == 'drop':/if scene == 'dambreak':/" \
      -e "s/return cy < 0.2 or (0.45 < cx < 0.7 and 0.5 < cy < 0.75)/return cx < 0.35 and cy < 0.6/" \
      -e "s/sys.exit('scene: drop')/sys.exit('scene: dambreak')/" "$TOOLS/flip2d.py" >"$OUT/flip_dambreak.py"
  grep -q "cx < 0.35 and cy < 0.6" "$OUT/flip_dambreak.py" \
    || { echo "flip2d.py changed: update scripts/held_out_runs.sh" >&2; exit 1; }
  "$PY" "$OUT/flip_dambreak.py" dambreak "$OUT/flip-dambreak.tmp" 51 100 >/dev/null
  mv "$OUT/flip-dambreak.tmp" "$OUT/flip-dambreak"
fi
# name  view  radius (the generator's, for the meter)
for seq in "mpm-drop|0,0,1,0.5625|0.0015625" "flip-dambreak|0,0,1.12,0.63|0.0025"; do
  IFS='|' read -r name view r <<<"$seq"
  for preset in $PRESETS; do
    line=$(PY="$PY" "$TOOLS/look2d_v2.sh" "$BIN" "$OUT/$name" "$preset" "$view" "$r" "$FR" --fps 50 ${EXTRA:-})
    printf '%-16s %-12s %s\n' "$name" "$preset" "$line"
  done
done
