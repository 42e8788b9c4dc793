"""Holes through the water of 3D renders, per frame: the background regions
that the water's silhouette encloses (holes, of at least N pixels), and the
lace: background pixels that a closing of the water with a disc of PX pixels
fills (slits, gaps between beads and strands narrower than 2 PX), per water
pixel. A sheet drawn as lace or beads shows both; a solid sheet neither.

usage: holes3d.py IMAGES_DIR [--min-px N (4)] [--close PX (6)] [--json]
Images: a flat render on a white background (scripts/holes3d.sh makes them).
Prints per frame the holes, their area and the lace, then the sequence's
means.
"""
import json
import os
import sys

import numpy as np
from PIL import Image
from scipy import ndimage


def disc(r):
    n = int(np.ceil(r))
    y, x = np.mgrid[-n:n + 1, -n:n + 1]
    return x * x + y * y <= r * r


def holes(path, min_px, close_px):
    im = np.asarray(Image.open(path).convert('RGB')).astype(np.int16)
    background = (im[..., 0] > 235) & (im[..., 1] > 235) & (im[..., 2] > 235)
    water = ~background
    filled = ndimage.binary_fill_holes(water)
    enclosed = filled & background
    lab, n = ndimage.label(enclosed)
    sizes = ndimage.sum(enclosed, lab, range(1, n + 1)) if n else np.zeros(0)
    big = sizes[sizes >= min_px]
    pad = int(close_px) + 3
    closed = ndimage.binary_closing(np.pad(water, pad), structure=disc(close_px))[pad:-pad, pad:-pad]
    lace = (closed & background).sum() / max(water.sum(), 1)
    return len(big), int(big.sum()), float(lace)


def main():
    d = sys.argv[1]
    min_px = int(sys.argv[sys.argv.index('--min-px') + 1]) if '--min-px' in sys.argv else 4
    close_px = float(sys.argv[sys.argv.index('--close') + 1]) if '--close' in sys.argv else 6.0
    files = sorted(f for f in os.listdir(d) if f.endswith('.png'))
    rows = [(f, *holes(os.path.join(d, f), min_px, close_px)) for f in files]
    counts = [r[1] for r in rows]
    summary = {
        'frames': len(rows),
        'holes_mean': float(np.mean(counts)) if counts else 0.0,
        'holes_max': int(max(counts)) if counts else 0,
        'hole_px_mean': float(np.mean([r[2] for r in rows])) if rows else 0.0,
        'lace_mean': float(np.mean([r[3] for r in rows])) if rows else 0.0,
    }
    if '--json' in sys.argv:
        print(json.dumps({'frames': [{'image': r[0], 'holes': r[1], 'hole_px': r[2], 'lace': r[3]}
                                     for r in rows], **summary}))
        return
    for f, n, a, lace in rows:
        print(f'{f}  holes {n:4d}  area {a:6d} px  lace {lace:.4f}')
    print(f"mean holes {summary['holes_mean']:.1f}  max {summary['holes_max']}  "
          f"mean area {summary['hole_px_mean']:.0f} px  lace {summary['lace_mean']:.4f}")


if __name__ == '__main__':
    main()
