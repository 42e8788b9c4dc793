#!/usr/bin/env bash
# Holes through the water of a 3D sequence, as a viewer sees them: a flat Lambert render at
# 1280×720 (white background, as ../shared/tools/look3d.sh renders it) from one or more cameras,
# then scripts/holes3d.py counts the background regions the water encloses in each frame. A thin
# sheet drawn as lace or beads shows many holes and much lace (the background a closing of the
# water with a disc of 6 px fills, per water pixel); a solid sheet neither.
# usage: scripts/holes3d.sh BIN FRAMES_DIR PRESET FRAMES [render args...]
# env: PY (a Python with numpy, scipy, pillow), CAMERAS (default: the preset's camera;
#      e.g. "0,0 90,0" for face-on views of two walls), KEEP (a folder to keep the images in)
set -euo pipefail
BIN=$1 DIR=$2 PRESET=$3 FR=$4; shift 4
HERE="$(cd "$(dirname "$0")" && pwd)"
CAMERAS=${CAMERAS:-default}
for cam in $CAMERAS; do
  T=$(mktemp -d)
  CAM=()
  [ "$cam" != default ] && CAM=(--camera "$cam")
  "$BIN" render "$DIR" --preset "$PRESET" --frames "$FR" --size 1280x720 "${CAM[@]}" \
    --set background=#ffffff --set water_fill=#3070c0 --set surface_pattern=false --set toon_bands=0 \
    --set specular=0 --set ambient=0.15 --set silhouettes=false --set contour_width=0 "$@" \
    --out "$T" >/dev/null 2>"$T.err" || { tail -2 "$T.err"; exit 1; }
  echo "camera $cam: $("${PY:-python3}" "$HERE/holes3d.py" "$T" | tail -1)"
  if [ -n "${KEEP:-}" ]; then mkdir -p "$KEEP/$cam" && cp "$T"/*.png "$KEEP/$cam/"; fi
  rm -rf "$T" "$T.err"
done
