"""Eq. 8 of the paper in NumPy, written from the paper alone, as an independent check of farsight_heading.

Reads one JSON object on stdin (pinhole fx, fy, cx, cy, width, height; mount roll, pitch, yaw of camera_link
in base_link; bins, min, max; p, the heatmap probabilities row-major) and prints A_k as a JSON list, null for a
bin that no pixel falls into.
"""

import json
import sys

import numpy as np


def rotation(roll, pitch, yaw):
    """R = Rz(yaw) Ry(pitch) Rx(roll), as a ROS static transform's rpy."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def main():
    c = json.load(sys.stdin)
    h, w, k = c["height"], c["width"], c["bins"]
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    # Optical ray (x right, y down, z forward) -> camera_link (x forward, y left, z up) -> base_link.
    x, y = (u - c["cx"]) / c["fx"], (v - c["cy"]) / c["fy"]
    link = np.stack([np.ones_like(x), -x, -y], axis=-1)
    base = link @ rotation(c["roll"], c["pitch"], c["yaw"]).T
    theta = np.arctan2(base[..., 1], base[..., 0])
    increment = (c["max"] - c["min"]) / k
    bin_of = np.floor(np.mod(theta - c["min"], 2 * np.pi) / increment).astype(np.int64)
    inside = bin_of < k
    p = np.asarray(c["p"], dtype=np.float64).reshape(h, w)
    weight = np.exp(p)
    num = np.bincount(bin_of[inside], weights=(weight * p)[inside], minlength=k)
    den = np.bincount(bin_of[inside], weights=weight[inside], minlength=k)
    scores = [float(n / d) if d > 0 else None for n, d in zip(num, den)]
    json.dump(scores, sys.stdout)


if __name__ == "__main__":
    main()
