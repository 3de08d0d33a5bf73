#!/usr/bin/env python3
"""Adds rolling hills to a KITTI pose file, for evaluation routes with height change.

Every pose T_w_c keeps its horizontal path; the camera rises by
  h(s) = amplitude * (1 - cos(2 pi s / wavelength))   (s = distance driven, m)
and pitches with the slope (camera y is down, so up is -y); it starts level, as VO's world
frame is the first camera frame. The synthetic world's ground follows
the route, so `cogmap synth --poses OUT` renders a drive over hills.

  scripts/make_hill_route.py IN OUT [--amplitude 10] [--wavelength 400]
"""
import argparse
import math
import sys


def read_poses(path):
    poses = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            v = line.split()
            if not v:
                continue
            if len(v) != 12:
                sys.exit(f"{path}:{n}: expected 12 numbers, got {len(v)}")
            poses.append([float(x) for x in v])
    return poses


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("inp")
    ap.add_argument("out")
    ap.add_argument("--amplitude", type=float, default=10.0, help="m")
    ap.add_argument("--wavelength", type=float, default=400.0, help="m")
    a = ap.parse_args()
    poses = read_poses(a.inp)
    s, prev = 0.0, None
    with open(a.out, "w") as out:
        for p in poses:
            x, z = p[3], p[11]
            if prev is not None:
                s += math.hypot(x - prev[0], z - prev[1])
            prev = (x, z)
            k = 2 * math.pi / a.wavelength
            h = a.amplitude * (1.0 - math.cos(k * s))
            pitch = math.atan(a.amplitude * k * math.sin(k * s))  # nose up when climbing
            R = [[p[0], p[1], p[2]], [p[4], p[5], p[6]], [p[8], p[9], p[10]]]
            c, sn = math.cos(pitch), math.sin(pitch)
            # Rotation about the camera x axis: forward (z) towards up (-y) for pitch > 0.
            P = [[1, 0, 0], [0, c, -sn], [0, sn, c]]
            R = matmul(R, P)
            t = [p[3], p[7] - h, p[11]]
            out.write(" ".join(f"{v:.9e}" for v in
                               [R[0][0], R[0][1], R[0][2], t[0], R[1][0], R[1][1], R[1][2], t[1],
                                R[2][0], R[2][1], R[2][2], t[2]]) + "\n")


if __name__ == "__main__":
    main()
