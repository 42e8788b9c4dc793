#!/usr/bin/env bash
# What a user sees: kanagawa rendering a whole 3D sequence beside splashsurf meshing the same frames,
# each as one whole process (reading, and for kanagawa the visual state from the first frame, the
# fields and the ray cast at 1280×720; for splashsurf its usual settings -l 2.0 -c 0.5 -t 0.6 and
# the mesh written), timed with /usr/bin/time: seconds per frame, their ratio, peak memory.
# usage: scripts/splashsurf_compare.sh SEQUENCE_DIR [PRESET (default wave-3d)] [extra render args...]
# env: BIN (the kanagawa binary), SPLASHSURF (default: pysplashsurf, `pip install pysplashsurf`),
# SIZE (default 1280x720)
set -euo pipefail
DIR=$1 PRESET=${2:-wave-3d}; shift; shift || true
BIN=${BIN:-$(dirname "$0")/../target/release/kanagawa}
SPLASHSURF=${SPLASHSURF:-pysplashsurf}
SIZE=${SIZE:-1280x720}
command -v "$SPLASHSURF" >/dev/null || { echo "no $SPLASHSURF (pip install pysplashsurf)" >&2; exit 1; }
[ -x /usr/bin/time ] || { echo "needs /usr/bin/time (apt-get install time)" >&2; exit 1; }
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
# The frame files' pattern for splashsurf ({} for the number) and the radius kanagawa reads.
first=$(find "$DIR" -maxdepth 1 -name '*[0-9].bgeo*' -o -maxdepth 1 -name '*[0-9].vtk' | sort -V | head -1)
[ -n "$first" ] || { echo "$DIR: no numbered .bgeo or .vtk frames" >&2; exit 1; }
pattern=$(basename "$first" | sed -E 's/[0-9]+(\.[a-z.]+)$/{}\1/')
frames=$(find "$DIR" -maxdepth 1 -name "$(echo "$pattern" | sed 's/{}/*/')" | wc -l)
radius=$("$BIN" info "$DIR" --json "$@" 2>/dev/null | grep -m1 '"radius"' | grep -oE '[0-9.eE+-]+$')
/usr/bin/time -f '%e %M' -o "$T/k.time" "$BIN" render "$DIR" --preset "$PRESET" --size "$SIZE" \
  "$@" --out "$T/frames" >/dev/null 2>"$T/k.err" || { tail -3 "$T/k.err"; exit 1; }
/usr/bin/time -f '%e %M' -o "$T/s.time" "$SPLASHSURF" reconstruct "$DIR/$pattern" -q \
  -r "$radius" -l 2.0 -c 0.5 -t 0.6 --output-dir "$T/meshes" >/dev/null 2>"$T/s.err" \
  || { tail -3 "$T/s.err"; exit 1; }
read -r ks km <"$T/k.time"
read -r ss sm <"$T/s.time"
awk -v n="$frames" -v ks="$ks" -v km="$km" -v ss="$ss" -v sm="$sm" -v r="$radius" -v d="$DIR" \
  'BEGIN { printf "%s: %d frames, R %s\n  kanagawa   %.3f s a frame, peak %.0f MB\n  splashsurf %.3f s a frame, peak %.0f MB\n  kanagawa / splashsurf %.2f×\n", d, n, r, ks / n, km / 1024, ss / n, sm / 1024, ks / ss }'
