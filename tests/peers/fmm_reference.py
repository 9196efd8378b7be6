"""scikit-fmm's first-order travel time, the reference for crates/farsight_fmm.

Usage: fmm_reference.py WIDTH HEIGHT DX PHI SPEED OUT [REPEAT]

PHI and SPEED are raw little-endian f64 files, row-major (HEIGHT rows of WIDTH). Cells with speed <= 0 are
impassable: masked in phi, as a caller of skfmm marks them. Writes skfmm.travel_time(phi, speed, dx, order=1) to
OUT in the same layout, inf where masked or unreached, and prints the best wall time in seconds of REPEAT
(default 1) calls of skfmm.travel_time alone.
"""

import sys
import time

import numpy as np
import skfmm


def main():
    width, height, dx = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
    phi_path, speed_path, out_path = sys.argv[4:7]
    repeat = int(sys.argv[7]) if len(sys.argv) > 7 else 1
    phi = np.fromfile(phi_path, dtype="<f8").reshape(height, width)
    speed = np.fromfile(speed_path, dtype="<f8").reshape(height, width)
    phi = np.ma.MaskedArray(phi, mask=speed <= 0)
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        t = skfmm.travel_time(phi, speed, dx=dx, order=1)
        best = min(best, time.perf_counter() - start)
    np.ma.filled(t, np.inf).astype("<f8").tofile(out_path)
    print(best)


if __name__ == "__main__":
    main()
