"""Does a fine simulation at effect radius E read as the coarse one at 1?

usage: effect_scale_compare.py COARSE_IMAGES FINE_IMAGES COARSE_STATS FINE_STATS X0,Y0,X1,Y1 R FIRST

COARSE_IMAGES, FINE_IMAGES: frame_<n>.png of the two runs in the flat look of
../shared/tools/look2d_v2.sh (water pure blue on white), over the same view
X0,Y0,X1,Y1; COARSE_STATS, FINE_STATS: `kanagawa stats --json` of the two
runs with the same presets; R: the coarse run's particle radius; FIRST: the
first frame number compared (frames before it are left out: the first
second, while both settle). Prints, for each run, the mean per frame of:
isolated droplets (water components smaller than a body, 200 R^2) and their
mean area in R^2 (R the coarse radius), crest (concave) and foam particles;
the ratio fine / coarse of each; and the intersection over union of the
bodies' silhouettes (water components of at least 200 R^2, holes filled).
"""
import glob, json, os, re, sys

import numpy as np
from PIL import Image
from scipy import ndimage


def frame_number(path):
    return int(re.search(r'(\d+)', os.path.basename(path)).group(1))


def masks(path, r_px):
    im = np.asarray(Image.open(path).convert('RGB')).astype(np.int16)
    water = (im[..., 2] > 160) & (im[..., 0] < 128) & (im[..., 1] < 128)
    lab, n = ndimage.label(water)
    sizes = ndimage.sum(water, lab, range(1, n + 1)) if n else np.array([])
    big = [i + 1 for i, a in enumerate(sizes) if a >= 200 * r_px * r_px]
    body = ndimage.binary_fill_holes(np.isin(lab, big))
    drops = [a for a in sizes if a < 200 * r_px * r_px]
    return body, drops


def stats_by_frame(path):
    rows = json.load(open(path))
    rows = rows['frames'] if isinstance(rows, dict) else rows
    return {r['frame']: r for r in rows}


def main():
    a_dir, b_dir, a_stats, b_stats, view_s, r_s, first_s = sys.argv[1:8]
    view = [float(v) for v in view_s.split(',')]
    r, first = float(r_s), int(first_s)
    a_rows, b_rows = stats_by_frame(a_stats), stats_by_frame(b_stats)
    a_imgs = {frame_number(p): p for p in glob.glob(os.path.join(a_dir, 'frame_*.png'))}
    b_imgs = {frame_number(p): p for p in glob.glob(os.path.join(b_dir, 'frame_*.png'))}
    frames = sorted(k for k in a_imgs if k in b_imgs and k >= first)
    if not frames:
        sys.exit('no frames in common from %d' % first)
    w = Image.open(a_imgs[frames[0]]).size[0]
    px = (view[2] - view[0]) / w  # world units a pixel
    r_px = r / px
    out = {'a': {'drops': [], 'area': [], 'concave': [], 'foam': []},
           'b': {'drops': [], 'area': [], 'concave': [], 'foam': []}}
    ious = []
    for k in frames:
        bodies = []
        for key, imgs, rows in (('a', a_imgs, a_rows), ('b', b_imgs, b_rows)):
            body, drops = masks(imgs[k], r_px)
            bodies.append(body)
            o = out[key]
            o['drops'].append(len(drops))
            o['area'].extend(a * px * px / (r * r) for a in drops)
            row = rows.get(k, {})
            o['concave'].append(row.get('concave', 0))
            o['foam'].append(row.get('foam', 0))
        inter = (bodies[0] & bodies[1]).sum()
        union = (bodies[0] | bodies[1]).sum()
        ious.append(inter / max(union, 1))

    def mean(v):
        return float(np.mean(v)) if len(v) else 0.0

    print('frames %d..%d (%d compared), coarse R %.5g' % (frames[0], frames[-1], len(frames), r))
    print('%-28s %10s %10s %8s' % ('per frame (mean)', 'coarse', 'fine at E', 'ratio'))
    for name, key in (('isolated droplets', 'drops'), ('droplet area (R^2)', 'area'),
                      ('crest particles', 'concave'), ('foam particles', 'foam')):
        a, b = mean(out['a'][key]), mean(out['b'][key])
        ratio = b / a if a > 0 else float('nan')
        print('%-28s %10.2f %10.2f %8.2f' % (name, a, b, ratio))
    print('body silhouettes IoU: mean %.3f, min %.3f' % (np.mean(ious), np.min(ious)))


if __name__ == '__main__':
    main()
