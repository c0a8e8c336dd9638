#!/usr/bin/env python3
"""Writes the two-blade propeller meshes the shipped quadrotors show in recordings.

    python3 models/meshes/make_propeller.py        # rewrites propeller_ccw.stl, propeller_cw.stl

Unit radius (scale it in the URDF's <mesh scale>), rotor axis +z, blades in the x-y plane.
The planform and twist are those of the quadrotor's 12x3.8 in propeller (HobbyKing 12x3.8
carbon, paper 001's propeller 6): chord/R peaks at 0.22 at r/R = 0.35, is 0.2034 at r/R = 0.75
(the paper's c75 = 31 mm at R = 0.1524 m) and 0.11 at the tip (mean chord 28.3 mm, the paper's
28.4 mm); the blade angle is the geometric pitch angle atan(P / (2 pi r)) for a pitch
P = 3.8 in over D = 12 in; thickness 1.2 % of R. `ccw` turns counter-clockwise seen from above
(sidecar spin = +1), `cw` is its mirror image. Binary STL, metres once scaled.
"""
import math
import struct
from pathlib import Path

STATIONS = 14
PITCH_OVER_D = 3.8 / 12.0
THICK = 0.012
HUB_R, HUB_H, HUB_SEG = 0.075, 0.05, 20


def chord(r):
    """chord/R, piecewise linear through (0.06, 0.13), (0.35, 0.22), (0.75, 0.2034), (1, 0.11)."""
    knots = ((0.06, 0.13), (0.35, 0.22), (0.75, 0.2034), (1.0, 0.11))
    for (r0, c0), (r1, c1) in zip(knots, knots[1:]):
        if r <= r1:
            return c0 + (c1 - c0) * (r - r0) / (r1 - r0)
    return knots[-1][1]


def blade(sign_spin, phase):
    """Triangles of one blade (a closed thin shell), rotated by `phase` about z."""
    rs = [0.06 + (1.0 - 0.06) * i / (STATIONS - 1) for i in range(STATIONS)]
    sections = []
    for r in rs:
        beta = math.atan(PITCH_OVER_D * 2.0 / (2.0 * math.pi * r))
        c = chord(r)
        # Section corners in (tangential, axial): leading edge ahead in the direction of turn,
        # raised by the blade angle; a thin rhombus: leading, upper, trailing, lower.
        pts = []
        for s, h in ((0.5, 0.0), (0.0, THICK / 2), (-0.5, 0.0), (0.0, -THICK / 2)):
            t = s * c * math.cos(beta) - h * math.sin(beta)
            z = s * c * math.sin(beta) + h * math.cos(beta)
            pts.append((r, sign_spin * t, z))
        sections.append(pts)
    tris = []
    for a, b in zip(sections, sections[1:]):
        for k in range(4):
            k2 = (k + 1) % 4
            tris.append((a[k], b[k], b[k2]))
            tris.append((a[k], b[k2], a[k2]))
    for cap, flip in ((sections[0], True), (sections[-1], False)):
        t1 = (cap[0], cap[1], cap[2])
        t2 = (cap[0], cap[2], cap[3])
        tris += [tuple(reversed(t1)), tuple(reversed(t2))] if flip else [t1, t2]
    c, s = math.cos(phase), math.sin(phase)
    rot = lambda p: (c * p[0] - s * p[1], s * p[0] + c * p[1], p[2])
    return [tuple(rot(p) for p in t) for t in tris]


def hub():
    tris = []
    ring = [(HUB_R * math.cos(2 * math.pi * i / HUB_SEG), HUB_R * math.sin(2 * math.pi * i / HUB_SEG))
            for i in range(HUB_SEG)]
    lo, hi = -HUB_H / 2, HUB_H / 2
    for i in range(HUB_SEG):
        (x0, y0), (x1, y1) = ring[i], ring[(i + 1) % HUB_SEG]
        tris.append(((x0, y0, lo), (x1, y1, lo), (x1, y1, hi)))
        tris.append(((x0, y0, lo), (x1, y1, hi), (x0, y0, hi)))
        tris.append(((0, 0, hi), (x0, y0, hi), (x1, y1, hi)))
        tris.append(((0, 0, lo), (x1, y1, lo), (x0, y0, lo)))
    return tris


def normal(t):
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = t
    ux, uy, uz = bx - ax, by - ay, bz - az
    vx, vy, vz = cx - ax, cy - ay, cz - az
    n = (uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx)
    m = math.sqrt(sum(x * x for x in n)) or 1.0
    return tuple(x / m for x in n)


def write(path, tris):
    with open(path, "wb") as f:
        f.write(b"dronecoil two-blade propeller, unit radius".ljust(80, b" "))
        f.write(struct.pack("<I", len(tris)))
        for t in tris:
            f.write(struct.pack("<3f", *normal(t)))
            for p in t:
                f.write(struct.pack("<3f", *p))
            f.write(b"\0\0")


here = Path(__file__).resolve().parent
for name, spin in (("propeller_ccw.stl", 1.0), ("propeller_cw.stl", -1.0)):
    tris = blade(spin, 0.0) + blade(spin, math.pi) + hub()
    write(here / name, tris)
    print(f"{name}: {len(tris)} triangles")
