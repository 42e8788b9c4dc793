#!/usr/bin/env bash
# Bubble motion before and after the gradual transfer (README "Bubbles that
# move like bubbles"): the built-in bubbles-2d at the paper's 10,000
# particles and bubbles-3d at its 20,000 (seen from under water), rendered
# with the paper's hops and the presets' former emitter rates (8 and 10 a
# second: "before") and with today's presets ("now"), then composed by
# scripts/bubble_motion_sheet.py into assets/readme/bubbles-{2d,3d}-motion.png.
# usage: scripts/bubble_motion_sheet.sh [WORK_DIR (target/bubble-motion)]
# env: BIN (the kanagawa binary), PY (python with pillow), SIM, SIM3D
# (existing bubbles-2d and bubbles-3d simulation folders, else simulated
# into WORK_DIR)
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

SIM3D=${SIM3D:-$WORK/bubbles-3d}
[ -d "$SIM3D/partio" ] || "$BIN" simulate bubbles-3d --out "$SIM3D"
sed 's/^rate = .*/rate = 10.0/' presets/bubbles-3d.toml > "$WORK/bubbles-3d-before.toml"
CAMERA=(--set camera_pitch=5 --set camera_distance=0.3 --set "camera_target=[0.5,0.45,0.5]")
rm -rf "$WORK/before3d" "$WORK/now3d"
"$BIN" render "$SIM3D" --preset "$WORK/bubbles-3d-before.toml" --set bubble_travel_speed=0 \
  "${CAMERA[@]}" --frames 60..101 --size 360x300 --out "$WORK/before3d" >/dev/null
"$BIN" render "$SIM3D" --preset bubbles-3d "${CAMERA[@]}" --frames 60..101 --size 360x300 \
  --out "$WORK/now3d" >/dev/null
"$PY" scripts/bubble_motion_sheet.py assets/readme/bubbles-3d-motion.png "$WORK/before3d" "$WORK/now3d" 60,80,100 90 101
echo "wrote assets/readme/bubbles-3d-motion.png"
