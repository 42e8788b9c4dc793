#!/usr/bin/env bash
# The look of every 2D preset on the real sequences of ../shared/data, measured with the
# reference meter ../shared/tools/look2d_v2.sh (holes, notch, hair, pockets kept) at 1280×720.
# usage: scripts/look_matrix.sh [FRAMES (default 1..)] [PRESETS...]
# env: BIN (the kanagawa binary), DATA, TOOLS, SEQS (names to run), EXTRA (more render arguments,
# e.g. EXTRA='--set body_closing=0' for the look without the body closing)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/kanagawa}
DATA=${DATA:-../shared/data}
TOOLS=${TOOLS:-../shared/tools}
FR=${1:-1..}; shift || true
PRESETS=${*:-splash-2d wave-2d rain-2d fountain-2d bubbles-2d}
# name  folder  view  radius  extra render arguments
SEQUENCES=(
  "sph-dambreak2d16k|splishsplash/dambreak2d16k/partio|-1.55,-0.05,1.55,1.694|0.005|"
  "sph-drop2d7k|splishsplash/drop2d7k/partio|-1.22,-0.02,1.22,1.3525|0.006|"
  "sph-dambreak2d|splishsplash/dambreak2d/partio|-0.4,-0.02,2.02,1.34|0.0125|"
  "sph-fountain2d|splishsplash/fountain2d/partio|-2.4,-0.02,2.4,2.68|0.0125|"
  "mpm-dambreak2d15k|mpm/dambreak2d15k|0,0,1,0.5625|0.00195|--fps 50"
  "flip-drop2d17k|flip/drop2d17k|0,0,1,0.5625|0.00195|--fps 50"
)
for seq in "${SEQUENCES[@]}"; do
  IFS='|' read -r name dir view r extra <<<"$seq"
  if [ -n "${SEQS:-}" ] && [[ " $SEQS " != *" $name "* ]]; then continue; fi
  for preset in $PRESETS; do
    # shellcheck disable=SC2086
    line=$("$TOOLS/look2d_v2.sh" "$BIN" "$DATA/$dir" "$preset" "$view" "$r" "$FR" $extra ${EXTRA:-})
    printf '%-20s %-12s %s\n' "$name" "$preset" "$line"
  done
done
