"""Times splashsurf meshing one frame, for the render3d benchmark's
side-by-side row (`cargo bench --bench render3d`): its command line as a
user runs it, one whole process per run (reading the particles, the
reconstruction, writing the mesh), with its usual settings
`-r R -l 2.0 -c CUBE/R -t 0.6` (smoothing length 2 R, kernel support 4 R).

usage: python3 splashsurf_frame.py POSITIONS.f32 RADIUS CUBE_SIZE RUNS
POSITIONS.f32: little-endian f32 x, y, z per particle (the benchmark writes
it). Prints one line: `median_s min_s vertices triangles threads`.
Needs `pip install pysplashsurf` (its `pysplashsurf` command, beside this
Python or on PATH).

(pysplashsurf's Python function `reconstruct_surface`, called with the same
settings in absolute units, made 14× the triangles of the command line on
the dam break of ../shared/data and took 9× as long: this row measured that
before, and the README's comparison with it was wrong.)
"""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time


def command():
    beside = os.path.join(os.path.dirname(sys.executable), "pysplashsurf")
    if os.path.exists(beside):
        return beside
    found = shutil.which("pysplashsurf") or shutil.which("splashsurf")
    if not found:
        sys.exit("no pysplashsurf command (pip install pysplashsurf)")
    return found


def main():
    path, radius, cube, runs = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
    exe = command()
    with tempfile.TemporaryDirectory() as tmp:
        # splashsurf reads binary f32 x, y, z from a .xyz file.
        xyz = os.path.join(tmp, "frame.xyz")
        shutil.copyfile(path, xyz)
        mesh = os.path.join(tmp, "surface.vtk")
        args = [exe, "reconstruct", xyz, "-q", "-r", repr(radius), "-l", "2.0",
                "-c", repr(cube / radius), "-t", "0.6", "-o", mesh]
        times = []
        for _ in range(runs + 1):
            start = time.perf_counter()
            subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
            times.append(time.perf_counter() - start)
        head = open(mesh, "rb").read(1 << 20)
        points = re.search(rb"POINTS (\d+)", head)
        cells = re.search(rb"CELLS (\d+)", open(mesh, "rb").read())
    times = sorted(times[1:])
    vertices = int(points.group(1)) if points else -1
    triangles = int(cells.group(1)) if cells else -1
    print(f"{times[len(times) // 2]:.4f} {times[0]:.4f} {vertices} {triangles} {os.cpu_count()}")


if __name__ == "__main__":
    main()
