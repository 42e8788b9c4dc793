#!/usr/bin/env bash
# A soak run of the editor: it plays the default scene in a loop under Xvfb
# for MINUTES (default 20) while xdotool moves sliders (state parameters,
# which restart the visual state), toggles the state effects and scrubs the
# timeline. The editor's resident memory is sampled every minute, and its
# activity log (KANAGAWA_EDITOR_LOG, a line a second) is checked: within one
# generation of the visual state the ready frames never go down, and the
# image shown is of a ready frame. Passes when, from minute 2 on, every
# sample is within 10% of minute 2's.
#
#   scripts/soak.sh [MINUTES] [OUT_DIR]      (needs xvfb-run, xdotool, python3)
#
# Writes OUT_DIR/rss.csv (minute, RSS in MB), OUT_DIR/activity.csv, a
# screenshot at the start and at the end, and prints the curve. Runs in a
# temporary HOME, so the user's settings and caches are left alone.
set -euo pipefail
cd "$(dirname "$0")/.."
MINUTES="${1:-20}"
OUT="${2:-target/soak}"
BIN="${KANAGAWA_BIN:-target/release/kanagawa}"
[ -x "$BIN" ] || cargo build --release
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"
BIN="$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN")"
export SOAK_HOME="$(mktemp -d)"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$SOAK_HOME/xdg}"
mkdir -p -m 700 "$XDG_RUNTIME_DIR"
export MINUTES OUT BIN

xvfb-run -a -s "-screen 0 1600x1000x24" bash -c '
set -euo pipefail
HOME="$SOAK_HOME" KANAGAWA_EDITOR_LOG="$OUT/activity.csv" "$BIN" > "$OUT/editor.log" 2>&1 &
PID=$!
trap "kill $PID 2>/dev/null || true" EXIT
# Wait for the default scene to be simulated and its state computed.
for _ in $(seq 1 600); do
    if [ -s "$OUT/activity.csv" ] && awk -F, "NR>1 && \$3==\$5 && \$5>0 {ok=1} END {exit !ok}" "$OUT/activity.csv"; then break; fi
    sleep 1
done
sleep 2
import -window root "$OUT/start.png"
# Slider tracks (x from 30 to 125 px) of state parameters, and the effects
# toggles, at the default layout of a 1600x1000 screen.
SLIDERS=(218 447 493 540 562)
xdotool mousemove 700 400 click 1        # focus the viewport
for x in 33 143 215; do xdotool mousemove $x 185 click 1; sleep 1; done   # crests, bubbles, foam on
# Play (loop is on by default): the play button, whenever the log says the
# editor is not playing (a scrub may pause it).
play() {
    if [ "$(tail -n 1 "$OUT/activity.csv" | cut -d, -f6)" != 1 ]; then
        xdotool mousemove 93 692 click 1
    fi
}
sleep 2
play
echo "minute,rss_mb" > "$OUT/rss.csv"
start=$(date +%s)
minute=0
step=0
while :; do
    now=$(date +%s)
    elapsed=$(( now - start ))
    [ $elapsed -ge $(( MINUTES * 60 )) ] && break
    kill -0 $PID 2>/dev/null || { echo "the editor exited" >&2; exit 1; }
    if [ $elapsed -ge $(( minute * 60 )) ]; then
        rss=$(awk "/^VmRSS/ {print int(\$2/1024)}" /proc/$PID/status)
        echo "$minute,$rss" >> "$OUT/rss.csv"
        echo "minute $minute: $rss MB"
        minute=$(( minute + 1 ))
    fi
    step=$(( step + 1 ))
    if [ $(( step % 3 )) -eq 0 ]; then
        # Scrub to a random frame, then keep playing.
        x=$(( 20 + RANDOM % 1360 ))
        xdotool mousemove $x 726 click 1
    else
        y=${SLIDERS[$(( RANDOM % ${#SLIDERS[@]} ))]}
        x=$(( 32 + RANDOM % 92 ))
        # egui needs a frame or two between press, move and release to see a
        # drag (all three in one frame read as a click).
        xdotool mousemove 78 $y mousedown 1 sleep 0.2 mousemove $(( (78 + x) / 2 )) $y \
            sleep 0.2 mousemove $x $y sleep 0.2 mouseup 1
    fi
    xdotool mousemove 700 400
    sleep 3
    play
    sleep 12
done
import -window root "$OUT/end.png"
'

python3 - "$OUT" <<'PY'
import csv, sys
out = sys.argv[1]
rss = [(int(r["minute"]), int(r["rss_mb"])) for r in csv.DictReader(open(f"{out}/rss.csv"))]
print("minute  RSS MB")
for m, v in rss:
    print(f"{m:6d}  {v:6d}")
ok = True
base = dict(rss).get(2)
if base is None:
    print("fewer than 3 samples"); ok = False
else:
    worst = max(abs(v - base) / base for m, v in rss if m >= 2)
    print(f"largest difference from minute 2: {100 * worst:.1f}%")
    ok &= worst <= 0.10
rows = list(csv.DictReader(open(f"{out}/activity.csv")))
bad = 0
generations = set()
for a, b in zip(rows, rows[1:]):
    generations.add(b["generation"])
    if a["generation"] == b["generation"] and int(b["ready"]) < int(a["ready"]):
        bad += 1
        print("ready went down within a generation:", a, b)
for r in rows:
    if r["shown_generation"] == r["generation"] and int(r["shown_frame"]) >= int(r["ready"]) > 0:
        bad += 1
        print("shown frame not ready:", r)
played = sum(1 for r in rows if r["playing"] == "1")
print(f"{len(rows)} activity lines, {played} while playing, {len(generations)} generations of the visual state, {bad} violations")
# The sliders must have acted: each moved slider restarts the visual state
# (about two a minute; a drag read as a click changes nothing).
minutes = max(m for m, _ in rss) if rss else 0
if len(generations) < minutes:
    print(f"only {len(generations)} generations in {minutes} minutes: the slider drags did not reach the editor")
    bad += 1
ok &= bad == 0 and played > 0
print("PASS" if ok else "FAIL")
sys.exit(0 if ok else 1)
PY
