"""A before/after sheet of bubble motion: three frames of each run and an
average of consecutive frames, in which a bubble that hops leaves separate
rings and one that travels leaves a trail.

usage: bubble_motion_sheet.py OUT BEFORE_DIR AFTER_DIR STILLS(a,b,c) AVG_FIRST AVG_LAST
(the directories hold frame_<nnnn>.png of `kanagawa render`)
"""
import sys
from PIL import Image, ImageDraw, ImageFont


def main():
    out, before, after = sys.argv[1:4]
    stills = [int(k) for k in sys.argv[4].split(',')]
    first, last = int(sys.argv[5]), int(sys.argv[6])

    def frame(d, k):
        return Image.open('%s/frame_%04d.png' % (d, k)).convert('RGB')

    w, h = frame(before, stills[0]).size
    top = 30
    sheet = Image.new('RGB', (w * (len(stills) + 1), top + 2 * h), 'white')
    draw = ImageDraw.Draw(sheet)
    try:
        font = ImageFont.truetype('/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf', 20)
    except OSError:
        font = ImageFont.load_default()
    for row, (d, label) in enumerate([(before, 'before'), (after, 'now')]):
        y = top + row * h
        for c, k in enumerate(stills):
            sheet.paste(frame(d, k), (c * w, y))
        mean = frame(d, first)
        for n, k in enumerate(range(first + 1, last + 1), start=2):
            mean = Image.blend(mean, frame(d, k), 1.0 / n)
        sheet.paste(mean, (len(stills) * w, y))
        draw.text((8, y + 4), label, fill=(0, 0, 0), font=font)
    for c, k in enumerate(stills):
        draw.text((c * w + 8, 4), 'frame %d' % k, fill=(0, 0, 0), font=font)
    draw.text((len(stills) * w + 8, 4), 'frames %d-%d averaged' % (first, last), fill=(0, 0, 0), font=font)
    sheet.quantize(colors=96, method=Image.Quantize.MEDIANCUT).save(out, optimize=True)


if __name__ == '__main__':
    main()
