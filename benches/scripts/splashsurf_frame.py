"""Times splashsurf's surface reconstruction of one frame, for the render3d
benchmark's side-by-side row (`cargo bench --bench render3d`).

usage: python3 splashsurf_frame.py POSITIONS.f32 RADIUS CUBE_SIZE RUNS
POSITIONS.f32: little-endian f32 x, y, z per particle (the benchmark writes
it). Prints one line: `median_s min_s vertices triangles threads`.
Needs `pip install pysplashsurf numpy`.
"""

import os
import sys
import time

import numpy as np
import pysplashsurf


def main():
    path, radius, cube, runs = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
    particles = np.fromfile(path, dtype="<f4").reshape(-1, 3).astype(np.float64)
    times = []
    mesh = None
    for _ in range(runs + 1):
        start = time.perf_counter()
        # splashsurf's usual settings, in absolute units: smoothing length 2 R
        # (kernel support 4 R, as kanagawa's body surface), iso-value 0.6.
        mesh = pysplashsurf.reconstruct_surface(
            particles,
            particle_radius=radius,
            smoothing_length=2.0 * radius,
            cube_size=cube,
            iso_surface_threshold=0.6,
        )
        times.append(time.perf_counter() - start)
    times = sorted(times[1:])
    m = mesh.mesh
    vertices = len(m.vertices) if hasattr(m, "vertices") else -1
    triangles = len(m.triangles) if hasattr(m, "triangles") else -1
    print(f"{times[len(times) // 2]:.4f} {times[0]:.4f} {vertices} {triangles} {os.cpu_count()}")


if __name__ == "__main__":
    main()
