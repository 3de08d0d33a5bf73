#!/usr/bin/env python3
"""How far a --load-map session's frames lie from the ground truth, in the stored map's frame.

Usage: scripts/lm_check.py MAP_POSES GT_POSES START
  MAP_POSES  the session's map_poses.txt (KITTI format, one row per frame of the session)
  GT_POSES   ground truth of the whole sequence (KITTI format); the stored map's session must
             have started at its frame 0, so that the stored map's frame is the ground truth's
  START      the session's first frame (its --start)
No alignment is made: the session must be in the stored map's frame by itself.
"""
import math
import sys


def load(path):
    rows = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            values = [float(x) for x in line.split()]
            if len(values) != 12 or not all(math.isfinite(v) for v in values):
                sys.exit(f"{path}:{n}: expected 12 finite numbers")
            rows.append(values)
    return rows


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    est, gt, start = load(sys.argv[1]), load(sys.argv[2]), int(sys.argv[3])
    if start < 0 or start + len(est) > len(gt):
        sys.exit(f"{sys.argv[2]}: frames {start}..{start + len(est) - 1} are not all there")
    horizontal, height, full = [], [], []
    for e, g in zip(est, gt[start:]):
        dx, dy, dz = e[3] - g[3], e[7] - g[7], e[11] - g[11]  # camera y points down
        horizontal.append(math.hypot(dx, dz))
        height.append(abs(dy))
        full.append(math.sqrt(dx * dx + dy * dy + dz * dz))
    mean = lambda a: sum(a) / len(a)
    print(f"frames {len(est)}: 3-D max {max(full):.2f} mean {mean(full):.2f} m; "
          f"horizontal max {max(horizontal):.2f} mean {mean(horizontal):.2f} m; "
          f"height max {max(height):.2f} mean {mean(height):.2f} m")


if __name__ == "__main__":
    main()
