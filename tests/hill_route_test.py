#!/usr/bin/env python3
"""scripts/make_hill_route.py: a place driven twice gets one height, the camera tilts with the
terrain under it, and the route starts level (run by ctest as hill_route_test)."""
import math
import os
import subprocess
import sys
import tempfile

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts",
                      "make_hill_route.py")


def square_loop_twice(path):
    """Two laps of a 100 m square at 1 m per pose, the camera facing along each side."""
    rows = []
    corners = [(0, 0), (100, 0), (100, 100), (0, 100)]
    along = [(1, 0), (0, 1), (-1, 0), (0, -1)]  # forward (x, z) of each side
    for _ in range(2):
        for (x0, z0), (fx, fz) in zip(corners, along):
            for i in range(100):
                # T_w_c columns: right = (fz, 0, -fx), down = (0, 1, 0), forward = (fx, 0, fz).
                rows.append([fz, 0, fx, x0 + fx * i, 0, 1, 0, 0, -fx, 0, fz, z0 + fz * i])
    with open(path, "w") as f:
        for r in rows:
            f.write(" ".join(f"{v:.9e}" for v in r) + "\n")
    return len(rows)


def read(path):
    return [[float(x) for x in line.split()] for line in open(path) if line.strip()]


def check(cond, what):
    if not cond:
        print("FAIL:", what)
        sys.exit(1)


def main():
    with tempfile.TemporaryDirectory() as d:
        src, out, old = (os.path.join(d, n) for n in ("in.txt", "out.txt", "old.txt"))
        n = square_loop_twice(src)
        args = ["--amplitude", "5", "--wavelength", "150"]
        subprocess.run([sys.executable, SCRIPT, src, out] + args, check=True)
        subprocess.run([sys.executable, SCRIPT, src, old, "--profile", "distance"] + args,
                       check=True)
        p, q = read(out), read(old)
        check(len(p) == n and len(q) == n, "one pose out per pose in")
        half = n // 2
        lap_gap = max(abs(p[i][7] - p[i + half][7]) for i in range(half))
        check(lap_gap < 1e-6, f"terrain: both laps at one height (max gap {lap_gap:.3g} m)")
        old_gap = max(abs(q[i][7] - q[i + half][7]) for i in range(half))
        check(old_gap > 1.0, f"distance profile: the laps differ, as documented ({old_gap:.3g} m)")
        check(abs(p[0][7]) < 1e-9, "the route starts at height 0")
        check(max(abs(a - b) for a, b in zip(p[0], read(src)[0])) < 1e-9,
              "the first pose is unchanged (level start)")
        heights = [-r[7] for r in p]
        check(max(heights) - min(heights) > 2.0, "the route does climb")
        worst_pitch = worst_roll = 0.0
        for i in range(1, half - 1):
            if i % 100 in (0, 99):
                continue  # corners: the heading turns there
            fwd = (p[i][2], p[i][6], p[i][10])
            right = (p[i][0], p[i][4], p[i][8])
            slope = (heights[i + 1] - heights[i - 1]) / 2.0  # along the side, 1 m per pose
            worst_pitch = max(worst_pitch, abs(-fwd[1] - slope / math.hypot(1, slope)))
            # The right axis lies in the terrain: rising to the right makes it point up (-y).
            x, z = p[i][3], p[i][11]
            rx, rz = right[0], right[2]
            h0 = 5 * (1 - math.cos(2 * math.pi * x / 150) * math.cos(2 * math.pi * z / 150))
            e = 1e-3
            h1 = 5 * (1 - math.cos(2 * math.pi * (x + e * rx) / 150) *
                      math.cos(2 * math.pi * (z + e * rz) / 150))
            across = (h1 - h0) / e
            worst_roll = max(worst_roll, abs(-right[1] - across / math.hypot(1, across)))
        check(worst_pitch < 2e-3, f"forward axis follows the slope (worst {worst_pitch:.3g})")
        check(worst_roll < 2e-2, f"right axis follows the cross slope (worst {worst_roll:.3g})")
    print("hill_route_test: ok")


if __name__ == "__main__":
    main()
