#!/usr/bin/env python3
"""Poses (KITTI format, T_w_c of camera 0) of a highway drive: a gentle S curve (radius ~900 m),
a slow climb and dip (+-2 m), constant speed. Usage: highway_poses.py FRAMES M_PER_FRAME > poses.txt"""
import math
import sys

frames = int(sys.argv[1]) if len(sys.argv) > 1 else 300
step = float(sys.argv[2]) if len(sys.argv) > 2 else 1.2
x = z = yaw = 0.0
for i in range(frames):
    s = i * step
    y = -2.0 * math.sin(2 * math.pi * s / 500.0)  # world y is down
    # forward (0, dy/ds, 1) = R_pitch e_z = (0, -sin, cos)
    pitch = math.atan(2.0 * 2 * math.pi / 500.0 * math.cos(2 * math.pi * s / 500.0))
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    # R = R_yaw(about -y: turning left positive) * R_pitch(about x)
    ry = [[cy, 0, -sy], [0, 1, 0], [sy, 0, cy]]
    rp = [[1, 0, 0], [0, cp, -sp], [0, sp, cp]]
    r = [[sum(ry[a][k] * rp[k][b] for k in range(3)) for b in range(3)] for a in range(3)]
    print(" ".join("%.9e" % v for v in (r[0][0], r[0][1], r[0][2], x, r[1][0], r[1][1], r[1][2], y,
                                        r[2][0], r[2][1], r[2][2], z)))
    curvature = math.sin(2 * math.pi * s / 600.0) / 900.0
    yaw += curvature * step
    x += -math.sin(yaw) * step
    z += math.cos(yaw) * step
