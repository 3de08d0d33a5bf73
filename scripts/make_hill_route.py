#!/usr/bin/env python3
"""Adds rolling hills to a KITTI pose file, for evaluation routes with height change.

Every pose T_w_c keeps its horizontal path; the camera rises with a terrain that is a function
of the horizontal position (x, z), measured from the first pose:
  h(x, z) = amplitude * (1 - cos(k x) cos(k z)),   k = 2 pi / wavelength
and pitches and rolls with the terrain's slope under it (camera y is down, so up is -y). A
place driven twice gets the same height both times, so the synthetic world's ground (smoothed
from the route's heights) is consistent where the route revisits or runs beside itself; a
height that grew with the distance driven put two heights on one street (15 m apart on KITTI
06's return leg) and the renderer's ground between them. The route starts level at h = 0
with zero slope, as VO's world frame is the first camera frame. `--profile distance` keeps the
old height-by-distance profile, for the routes rendered with it.

  scripts/make_hill_route.py IN OUT [--amplitude 10] [--wavelength 400] [--profile terrain]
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


def terrain(x, z, amplitude, k):
    """Height and its gradient (dh/dx, dh/dz)."""
    cx, cz = math.cos(k * x), math.cos(k * z)
    return (amplitude * (1.0 - cx * cz), amplitude * k * math.sin(k * x) * cz,
            amplitude * k * cx * math.sin(k * z))


def distance_profile(s, amplitude, k):
    """The old profile: height by distance driven s; returns (height, along-track slope)."""
    return amplitude * (1.0 - math.cos(k * s)), amplitude * k * math.sin(k * s)


def tilt(pitch, roll):
    """Pitch about camera x (forward towards up for pitch > 0), then roll about camera z
    (the right side up for roll > 0)."""
    c, s = math.cos(pitch), math.sin(pitch)
    P = [[1, 0, 0], [0, c, -s], [0, s, c]]
    c, s = math.cos(-roll), math.sin(-roll)
    Z = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    return matmul(P, Z)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("inp")
    ap.add_argument("out")
    ap.add_argument("--amplitude", type=float, default=10.0, help="m (heights 0 .. 2 x this)")
    ap.add_argument("--wavelength", type=float, default=400.0, help="m")
    ap.add_argument("--profile", choices=["terrain", "distance"], default="terrain",
                    help="height over position (default) or by distance driven (older routes)")
    a = ap.parse_args()
    if a.wavelength <= 0 or not math.isfinite(a.wavelength) or not math.isfinite(a.amplitude):
        sys.exit("make_hill_route: --wavelength must be > 0 and both values finite")
    poses = read_poses(a.inp)
    if not poses:
        sys.exit(f"{a.inp}: no poses")
    k = 2 * math.pi / a.wavelength
    x0, z0 = poses[0][3], poses[0][11]
    s, prev = 0.0, None
    with open(a.out, "w") as out:
        for p in poses:
            x, z = p[3], p[11]
            R = [[p[0], p[1], p[2]], [p[4], p[5], p[6]], [p[8], p[9], p[10]]]
            # Horizontal forward and right axes of the camera in the world (x, z).
            fwd = (R[0][2], R[2][2])
            right = (R[0][0], R[2][0])
            nf, nr = math.hypot(*fwd) or 1.0, math.hypot(*right) or 1.0
            if a.profile == "terrain":
                h, gx, gz = terrain(x - x0, z - z0, a.amplitude, k)
                along = (gx * fwd[0] + gz * fwd[1]) / nf
                across = (gx * right[0] + gz * right[1]) / nr
            else:
                if prev is not None:
                    s += math.hypot(x - prev[0], z - prev[1])
                prev = (x, z)
                h, along = distance_profile(s, a.amplitude, k)
                across = 0.0
            R = matmul(R, tilt(math.atan(along), math.atan(across)))
            t = [p[3], p[7] - h, p[11]]
            out.write(" ".join(f"{v:.9e}" for v in
                               [R[0][0], R[0][1], R[0][2], t[0], R[1][0], R[1][1], R[1][2], t[1],
                                R[2][0], R[2][1], R[2][2], t[2]]) + "\n")


if __name__ == "__main__":
    main()
