#!/usr/bin/env python3
"""Turns the first frames of a KITTI pose file into an out-and-back drive: the route is driven
out, the car slows down, turns around a block (right, right, right, left; 6 m radius) and
drives the same road back in the other lane, `--lane` metres to the left of the outbound pass,
every place of the return seen in the opposite direction. The boundary vector cells' test
route (issue 17).

Speed: the original frame spacing (10 Hz), capped by braking and accelerating at `--accel`
m/s^2 to `--turn-speed` m/s around the block. Orientations between the original poses are
interpolated (quaternion slerp), positions linearly, both along the driven distance.

  scripts/make_outback_route.py IN OUT [--first 0] [--frames 600] [--lane 3.0]
"""
import argparse
import math
import sys

DT = 0.1  # s, one frame at 10 Hz


def read_poses(path, n, first=0):
    poses = []
    with open(path) as f:
        for k, line in enumerate(f, 1):
            if k <= first:
                continue
            v = [float(x) for x in line.split()]
            if len(v) != 12:
                sys.exit(f"{path}:{k}: expected 12 numbers, got {len(v)}")
            R = [[v[0], v[1], v[2]], [v[4], v[5], v[6]], [v[8], v[9], v[10]]]
            poses.append((R, [v[3], v[7], v[11]]))
            if len(poses) == n:
                break
    return poses


def quat(R):  # (w, x, y, z) of a rotation matrix
    tr = R[0][0] + R[1][1] + R[2][2]
    if tr > 0:
        s = 2 * math.sqrt(tr + 1)
        return [s / 4, (R[2][1] - R[1][2]) / s, (R[0][2] - R[2][0]) / s, (R[1][0] - R[0][1]) / s]
    i = max(range(3), key=lambda k: R[k][k])
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2 * math.sqrt(1 + R[i][i] - R[j][j] - R[k][k])
    q = [0.0] * 4
    q[0] = (R[k][j] - R[j][k]) / s
    q[1 + i] = s / 4
    q[1 + j] = (R[j][i] + R[i][j]) / s
    q[1 + k] = (R[k][i] + R[i][k]) / s
    return q


def matrix(q):
    w, x, y, z = q
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def slerp(a, b, t):
    d = sum(p * q for p, q in zip(a, b))
    if d < 0:
        b, d = [-v for v in b], -d
    if d > 0.9995:
        q = [p + t * (r - p) for p, r in zip(a, b)]
    else:
        th = math.acos(d)
        q = [(math.sin((1 - t) * th) * p + math.sin(t * th) * r) / math.sin(th) for p, r in zip(a, b)]
    n = math.sqrt(sum(v * v for v in q))
    return [v / n for v in q]


def mul(R, S):
    return [[sum(R[i][k] * S[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def apply(R, v):
    return [sum(R[i][k] * v[k] for k in range(3)) for i in range(3)]


def rot_y(a):  # about the camera y axis (down): a < 0 turns the forward axis (z) to the left
    c, s = math.cos(a), math.sin(a)
    return [[c, 0, s], [0, 1, 0], [-s, 0, c]]


# The turn: around a block to the right of the road's end, then left into the other lane
# (local frame of the last outbound pose: a forward, b left; ("S", m) straight, ("A", radius,
# rad) an arc, + to the left). It keeps the world in view: a U-turn on the spot at the end of
# the rendered world faces empty ground and loses VO (measured: 36 deg of yaw).
BLOCK_R = 6.0


def turn_segments(lane):
    r = BLOCK_R
    q = math.pi / 2
    return [("S", 6.0), ("A", r, -q), ("S", 8.0), ("A", r, -q), ("S", 14.0), ("A", r, -q),
            ("S", lane + 8.0), ("A", r, q)]


def integrate(segments, ds=0.5, ramp=6.0):
    """(a, b, heading) every ds along the turn. Arcs are entered and left along a clothoid: the
    curvature ramps over `ramp` metres, as a driver turns the wheel (a step in the turn rate,
    measured, degrades VO for a few frames and costs it 8 deg of yaw). The arc's angle stays."""
    out, a, b, psi = [], 0.0, 0.0, 0.0
    for seg in segments:
        if seg[0] == "S":
            kappas = [0.0] * int(round(seg[1] / ds))
        else:
            k = math.copysign(1.0 / seg[1], seg[2])
            n_ramp = int(round(ramp / ds))
            up = [k * (i + 0.5) / n_ramp for i in range(n_ramp)]
            # The ramps turn by k * ramp; the constant part makes up the rest of the angle.
            n_hold = max(0, int(round((abs(seg[2]) - abs(k) * ramp) / abs(k) / ds)))
            kappas = up + [k] * n_hold + up[::-1]
        for kappa in kappas:
            a += math.cos(psi + kappa * ds / 2) * ds
            b += math.sin(psi + kappa * ds / 2) * ds
            psi += kappa * ds
            out.append((a, b, psi))
    return out


def keyframes(poses, lane, turn_speed):
    """(R, t, seconds to the next keyframe) along the whole drive, in driving order."""
    keys = [(R, t, DT) for R, t in poses]
    R_end, t_end = poses[-1]
    ds = 0.5
    segments = turn_segments(lane)
    # The straight before the last (left) arc runs along +b: lengthen it so the turn ends in
    # the return lane exactly.
    segments[-2] = ("S", segments[-2][1] + lane - integrate(segments, ds)[-1][1])
    for a, b, psi in integrate(segments, ds):
        t = [u + v for u, v in zip(t_end, apply(R_end, [-b, 0, a]))]
        keys.append((mul(R_end, rot_y(-psi)), t, ds / turn_speed))
    forward = apply(R_end, [0, 0, 1])
    for R, t in reversed(poses[:-1]):
        if sum((u - v) * f for u, v, f in zip(t, t_end, forward)) > a:
            continue  # still beside the block: the return joins the road after it
        Rb = mul(R, rot_y(-math.pi))
        tb = [u + v for u, v in zip(t, apply(R, [-lane, 0, 0]))]
        keys.append((Rb, tb, DT))
    return keys


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("inp")
    ap.add_argument("out")
    ap.add_argument("--first", type=int, default=0, help="frames of IN skipped before the route")
    ap.add_argument("--frames", type=int, default=600, help="outbound frames of IN used")
    ap.add_argument("--lane", type=float, default=3.0, help="m, the return lane to the left")
    ap.add_argument("--turn-speed", type=float, default=4.0, help="m/s around the block")
    ap.add_argument("--accel", type=float, default=2.0, help="m/s^2, braking and accelerating")
    a = ap.parse_args()
    keys = keyframes(read_poses(a.inp, a.frames, a.first), a.lane, a.turn_speed)
    # Arc length of every keyframe, and the natural speed of each segment.
    s = [0.0]
    for k in range(1, len(keys)):
        s.append(s[-1] + math.dist(keys[k - 1][1], keys[k][1]))
    speed = [max(0.1, (s[k + 1] - s[k]) / keys[k][2]) for k in range(len(keys) - 1)]
    n_out = a.frames
    n_turn = sum(1 for k in keys[n_out:] if k[2] != DT)
    turn0, turn1 = s[n_out - 1], s[n_out - 1 + n_turn]

    def v_at(x):
        k = min(max(0, next((i for i in range(len(s) - 1) if s[i + 1] > x), len(s) - 2)), len(s) - 2)
        gap = max(0.0, turn0 - x, x - turn1)
        return k, min(speed[k], math.sqrt(a.turn_speed ** 2 + 2 * a.accel * gap))

    out, x, k = [], 0.0, 0
    while x < s[-1]:
        k, v = v_at(x)
        t = (x - s[k]) / max(1e-9, s[k + 1] - s[k])
        R = matrix(slerp(quat(keys[k][0]), quat(keys[k + 1][0]), t))
        p = [u + t * (w - u) for u, w in zip(keys[k][1], keys[k + 1][1])]
        out.append((R, p))
        x += v * DT
    with open(a.out, "w") as f:
        for R, p in out:
            f.write(" ".join(f"{v:.9e}" for v in [R[0][0], R[0][1], R[0][2], p[0], R[1][0], R[1][1],
                                                  R[1][2], p[1], R[2][0], R[2][1], R[2][2], p[2]]) + "\n")
    print(f"{len(out)} frames, {s[-1]:.0f} m, U-turn at frame ~{n_out} ({a.out})")


if __name__ == "__main__":
    main()
