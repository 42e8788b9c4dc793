#!/usr/bin/env bash
# A palette from a picture (README "A palette from a picture"): the wave-2d
# look on ../shared's dambreak2d16k at frame 52 with its own colours and
# with the colours `kanagawa params --palette-from` takes from the two
# photographs of tests/data/palette, beside them; written to
# assets/readme/palette-from-photos.png.
# usage: scripts/palette_sheet.sh   env: BIN, PY (python with pillow), DATA
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/kanagawa}
PY=${PY:-python3}
DATA=${DATA:-../shared/data}
SEQ=$DATA/splishsplash/dambreak2d16k/partio
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
render() { "$BIN" render "$SEQ" --preset wave-2d --frames 52 --size 640x360 \
  --view=-1.55,-0.05,1.55,1.694 --out "$WORK/$1" "${@:2}" >/dev/null 2>&1; }
render preset
for photo in rocket coffee; do
  # shellcheck disable=SC2046
  render "$photo" $("$BIN" params --palette-from "tests/data/palette/$photo-320.jpg")
done
"$PY" - "$WORK" <<'PY'
import sys
from PIL import Image, ImageDraw, ImageFont
work = sys.argv[1]
W, H = 640, 360
sheet = Image.new('RGB', (W * 3, H * 2 + 30), 'white')
draw = ImageDraw.Draw(sheet)
try:
    font = ImageFont.truetype('/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf', 18)
except OSError:
    font = ImageFont.load_default()
for row, photo in enumerate(['rocket', 'coffee']):
    y = 30 + row * H
    sheet.paste(Image.open('%s/preset/frame_0052.png' % work), (0, y))
    p = Image.open('tests/data/palette/%s-320.jpg' % photo).convert('RGB')
    p = p.resize((round(p.width * H / p.height), H), Image.LANCZOS)
    sheet.paste(p, (W + (W - p.width) // 2, y))
    sheet.paste(Image.open('%s/%s/frame_0052.png' % (work, photo)), (2 * W, y))
for c, label in enumerate(['wave-2d, its own colours', 'the picture', 'its palette (params --palette-from)']):
    draw.text((c * W + 8, 5), label, fill=(0, 0, 0), font=font)
sheet.quantize(colors=128, method=Image.Quantize.MEDIANCUT).save('assets/readme/palette-from-photos.png', optimize=True)
PY
echo "wrote assets/readme/palette-from-photos.png"
