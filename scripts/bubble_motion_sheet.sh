#!/usr/bin/env bash
# Bubble motion before and after the gradual transfer (README "Bubbles that
# move like bubbles"): the built-in bubbles-2d at the paper's 10,000
# particles, rendered with the paper's hops and bubbles-2d's former emitter
# rate of 8 a second ("before") and with today's preset ("now"), then
# composed by scripts/bubble_motion_sheet.py into
# assets/readme/bubbles-2d-motion.png.
# usage: scripts/bubble_motion_sheet.sh [WORK_DIR (target/bubble-motion)]
# env: BIN (the kanagawa binary), PY (python with pillow), SIM (an existing
# bubbles-2d simulation folder, else simulated into WORK_DIR)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/kanagawa}
PY=${PY:-python3}
WORK=${1:-target/bubble-motion}
mkdir -p "$WORK"
SIM=${SIM:-$WORK/bubbles-2d}
[ -d "$SIM/partio" ] || "$BIN" simulate bubbles-2d --out "$SIM"
sed 's/^rate = .*/rate = 8.0/' presets/bubbles-2d.toml > "$WORK/bubbles-2d-before.toml"
VIEW=-0.4,0,0.4,1.05
rm -rf "$WORK/before" "$WORK/now"
"$BIN" render "$SIM" --preset "$WORK/bubbles-2d-before.toml" --set bubble_travel_speed=0 \
  --frames 70..111 --size 360x472 --view=$VIEW --out "$WORK/before" >/dev/null
"$BIN" render "$SIM" --preset bubbles-2d --frames 70..111 --size 360x472 --view=$VIEW \
  --out "$WORK/now" >/dev/null
"$PY" scripts/bubble_motion_sheet.py assets/readme/bubbles-2d-motion.png "$WORK/before" "$WORK/now" 70,90,110 100 111
echo "wrote assets/readme/bubbles-2d-motion.png"
