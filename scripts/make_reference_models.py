#!/usr/bin/env python3
"""Writes the STL models of reference_models/ and their manifest (exact values).

Every coordinate is rounded to float32 before it is written, so the files hold exactly the
numbers the exact volumes are computed from (rational arithmetic over the rounded vertices:
the divergence theorem over the triangles, so the value is the polyhedron's exact volume).
Smooth shapes also get the analytic volume of the shape they approximate.
Run: scripts/make_reference_models.py [OUTDIR]   (default: reference_models/)
"""
import json
import math
import os
import struct
import sys
from fractions import Fraction


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


class Mesh:
    def __init__(self):
        self.v, self.t = [], []

    def add(self, p):
        self.v.append(tuple(f32(c) for c in p))
        return len(self.v) - 1

    def tri(self, a, b, c):
        if len({a, b, c}) == 3:
            self.t.append((a, b, c))

    def merge(self, other, flip=False):
        off = len(self.v)
        self.v += other.v
        for a, b, c in other.t:
            self.t.append((a + off, c + off, b + off) if flip else (a + off, b + off, c + off))
        return self


def box(lo, hi, rot=None, shift=(0, 0, 0)):
    m = Mesh()
    for k in range(8):
        p = [hi[a] if k >> a & 1 else lo[a] for a in range(3)]
        if rot:
            p = [sum(rot[r][c] * p[c] for c in range(3)) for r in range(3)]
        m.add([p[a] + shift[a] for a in range(3)])
    for q in ((0, 4, 6, 2), (1, 3, 7, 5), (0, 1, 5, 4), (2, 6, 7, 3), (0, 2, 3, 1), (4, 5, 7, 6)):
        m.tri(q[0], q[1], q[2])
        m.tri(q[0], q[2], q[3])
    return m


def rotation(axis, angle):
    n = math.sqrt(sum(x * x for x in axis))
    x, y, z = (a / n for a in axis)
    c, s = math.cos(angle), math.sin(angle)
    t = 1 - c
    return [[t * x * x + c, t * x * y - s * z, t * x * z + s * y],
            [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
            [t * x * z - s * y, t * y * z + s * x, t * z * z + c]]


def revolve(profile, segments, closed, centre=(0, 0, 0)):
    """Surface of revolution about z; `profile` runs bottom to top (poles have r = 0) or is a loop."""
    m = Mesh()
    ids = []
    for r, z in profile:
        if r == 0 and not closed:
            ids.append([m.add((centre[0], centre[1], centre[2] + z))] * segments)
        else:
            ids.append([m.add((centre[0] + r * math.cos(2 * math.pi * s / segments),
                               centre[1] + r * math.sin(2 * math.pi * s / segments), centre[2] + z))
                        for s in range(segments)])
    rows = len(profile) if closed else len(profile) - 1
    for i in range(rows):
        i2 = (i + 1) % len(profile)
        for s in range(segments):
            s2 = (s + 1) % segments
            a, b, c, d = ids[i][s], ids[i][s2], ids[i2][s2], ids[i2][s]
            m.tri(a, b, c)
            m.tri(a, c, d)
    return m


def sphere(r, rings, segments, centre=(0, 0, 0)):
    prof = [(0.0 if i in (0, rings) else r * math.sin(math.pi * (1 - i / rings)), r * math.cos(math.pi * (1 - i / rings)))
            for i in range(rings + 1)]
    return revolve(prof, segments, False, centre)


def pulley():
    """A casting-like wheel blank: hub with a bore, web, rim with a V-groove (about 50,000 triangles)."""
    pts = []
    def line(p, q, n):
        for k in range(n):
            pts.append((p[0] + (q[0] - p[0]) * k / n, p[1] + (q[1] - p[1]) * k / n))
    # closed (r, z) loop, counter-clockwise in the (r, z) half plane
    corners = [(10, -15), (22, -15), (22, -4), (60, -3), (62, -10), (80, -10), (80, -7), (72, 0), (80, 7),
               (80, 10), (62, 10), (60, 3), (22, 4), (22, 15), (10, 15)]
    for k in range(len(corners)):
        line(corners[k], corners[(k + 1) % len(corners)], 4)
    return revolve(pts, 416, True)


def tube(r_in, r_out, z0, z1, segments, centre, steps=8):
    """A cylinder with a bore (a boss with a hole): the rectangle (r_in..r_out, z0..z1) revolved."""
    pts = []
    corners = [(r_in, z0), (r_out, z0), (r_out, z1), (r_in, z1)]
    for k in range(4):
        p, q = corners[k], corners[(k + 1) % 4]
        for i in range(steps):
            pts.append((p[0] + (q[0] - p[0]) * i / steps, p[1] + (q[1] - p[1]) * i / steps))
    return revolve(pts, segments, True, centre)


def cylinder(r, z0, z1, segments, centre, steps=8):
    prof = [(0, z0)] + [(r * i / steps, z0) for i in range(1, steps + 1)] + \
           [(r, z0 + (z1 - z0) * i / steps) for i in range(1, steps)] + \
           [(r * (steps - i) / steps, z1) for i in range(steps)] + [(0, z1)]
    return revolve(prof[:-1] + [(0, z1)], segments, False, centre)


def casting():
    """A gravity-casting set: plate with ribs and bored bosses, plus sprue, runner and gates, each a
    separate overlapping body (about 50,000 triangles in all); cutcell unions them."""
    parts = [("plate", box((-100, -60, 0), (100, 60, 10)))]
    for k, x in enumerate((-60, -20, 20, 60)):
        parts.append((f"rib_{k + 1}", box((x - 3, -55, 8), (x + 3, 55, 30))))
    for k, (x, y) in enumerate(((-85, -45), (85, -45), (-85, 45), (85, 45))):
        parts.append((f"boss_{k + 1}", tube(5, 11, 4, 28, 192, (x, y, 0), steps=5)))
    parts.append(("runner", box((-90, -86, 0), (90, -70, 12))))
    for k, x in enumerate((-50, 0, 50)):
        parts.append((f"gate_{k + 1}", box((x - 8, -74, 1), (x + 8, -56, 6))))
    parts.append(("sprue", cylinder(9, 4, 110, 800, (-75, -78, 0), steps=6)))
    return parts


def volume(m):
    v = [tuple(Fraction(c) for c in p) for p in m.v]
    six = Fraction(0)
    for a, b, c in m.t:
        (ax, ay, az), (bx, by, bz), (cx, cy, cz) = v[a], v[b], v[c]
        six += ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
    return six / 6


def area(m):
    s = 0.0
    for a, b, c in m.t:
        p, q, r = m.v[a], m.v[b], m.v[c]
        u = [q[i] - p[i] for i in range(3)]
        w = [r[i] - p[i] for i in range(3)]
        n = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
        s += math.sqrt(sum(x * x for x in n)) / 2
    return s


def write_binary(path, m):
    with open(path, "wb") as f:
        f.write(b"cutcell reference model".ljust(80, b" "))
        f.write(struct.pack("<I", len(m.t)))
        for t in m.t:
            f.write(struct.pack("<12fH", 0, 0, 0, *[c for i in t for c in m.v[i]], 0))


def write_ascii(path, m, name):
    with open(path, "w") as f:
        f.write(f"solid {name}\n")
        for t in m.t:
            f.write("  facet normal 0 0 0\n    outer loop\n")
            for i in t:
                f.write("      vertex %.17g %.17g %.17g\n" % m.v[i])
            f.write("    endloop\n  endfacet\n")
        f.write(f"endsolid {name}\n")


def extrusion(poly, z0, z1):
    """A prism over a simple polygon (counter-clockwise), triangulated by ear clipping."""
    m = Mesh()
    n = len(poly)
    bot = [m.add((x, y, z0)) for x, y in poly]
    top = [m.add((x, y, z1)) for x, y in poly]
    idx = list(range(n))
    tris = []
    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    while len(idx) > 3:
        for k in range(len(idx)):
            a, b, c = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            if cross(poly[a], poly[b], poly[c]) <= 0:
                continue
            if any(cross(poly[a], poly[b], poly[p]) >= 0 and cross(poly[b], poly[c], poly[p]) >= 0 and cross(poly[c], poly[a], poly[p]) >= 0
                   for p in idx if p not in (a, b, c)):
                continue
            tris.append((a, b, c))
            idx.pop(k)
            break
    tris.append(tuple(idx))
    for a, b, c in tris:
        m.tri(top[a], top[b], top[c])
        m.tri(bot[a], bot[c], bot[b])
    for k in range(n):
        j = (k + 1) % n
        m.tri(bot[k], bot[j], top[j])
        m.tri(bot[k], top[j], top[k])
    return m


def models():
    rot = rotation((1, 2, 3), 0.7)
    yield "cube", box((0, 0, 0), (1, 1, 1)), None, "ascii"
    yield "box_rotated", box((-0.5, -0.3, -0.2), (0.5, 0.3, 0.2), rot, (0.1, 0.2, 0.3)), None, "ascii"
    t = Mesh()
    for p in ((0, 0, 0), (1.1, 0.1, 0), (0.2, 0.9, 0.1), (0.3, 0.2, 1.2)):
        t.add(p)
    for tri in ((0, 2, 1), (0, 1, 3), (1, 2, 3), (0, 3, 2)):
        t.tri(*tri)
    yield "tetrahedron", t, None, "ascii"
    o = Mesh()
    for p in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)):
        o.add(p)
    for tri in ((0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)):
        o.tri(*tri)
    yield "octahedron", o, None, "ascii"
    yield "hollow_box", box((0, 0, 0), (1, 1, 1)).merge(box((0.3, 0.25, 0.35), (0.7, 0.8, 0.6)), flip=True), None, "binary"
    yield "prism", extrusion([(0, 0), (1.3, 0.1), (0.4, 1.1)], -0.2, 0.9), None, "ascii"
    yield "l_bracket", extrusion([(0, 0), (2, 0), (2, 0.4), (0.4, 0.4), (0.4, 1.5), (0, 1.5)], 0, 0.8), None, "ascii"
    for segs in (16, 64):
        yield f"cylinder_{segs}", cylinder(0.5, 0, 1.5, segs, (0, 0, 0), steps=2), math.pi * 0.25 * 1.5, "binary"
    for rings in (8, 32):
        yield f"sphere_{rings}", sphere(1.0, rings, 2 * rings), 4 / 3 * math.pi, "binary"
    for rings in (12, 24, 48):
        yield f"torus_{rings}", revolve([(1 + 0.35 * math.cos(2 * math.pi * i / rings), 0.35 * math.sin(2 * math.pi * i / rings))
                                         for i in range(rings)], 2 * rings, True), 2 * math.pi ** 2 * 1 * 0.35 ** 2, "binary"
    for segs in (16, 32, 128):
        yield f"cone_{segs}", revolve([(0, 0), (1, 0), (0, 1.5)], segs, False), math.pi * 1.5 / 3, "binary"
    yield "casting_pulley", pulley(), None, "binary"


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "reference_models")
    os.makedirs(out, exist_ok=True)
    manifest = []
    for name, m, analytic, fmt in models():
        path = os.path.join(out, name + ".stl")
        (write_ascii(path, m, name) if fmt == "ascii" else write_binary(path, m))
        vol = volume(m)
        entry = {"name": name, "file": name + ".stl", "format": fmt, "triangles": len(m.t),
                 "volume": float(vol), "volume_exact": f"{vol.numerator}/{vol.denominator}",
                 "area": area(m),
                 "how": "rational divergence theorem over the float32 vertices written to the file"}
        if analytic is not None:
            entry["analytic_volume"] = analytic
        manifest.append(entry)
        print(f"{name}: {len(m.t)} triangles, volume {float(vol):.12g}", file=sys.stderr)
    for name, bodies in (("two_cubes", [box((0, 0, 0), (1, 1, 1)), box((1.5, 0.2, 0.1), (2.2, 0.9, 0.8))]),
                         ("cube_stack", [box((0, 0, 0), (1, 1, 1)), box((0, 0, 1), (1, 1, 2)), box((0.25, 0.25, 2), (0.75, 0.75, 2.5))])):
        path = os.path.join(out, name + ".stl")
        with open(path, "w") as f:
            pass
        for k, m in enumerate(bodies):
            write_ascii(path + ".part", m, f"{name}_{k + 1}")
            with open(path, "a") as f, open(path + ".part") as p:
                f.write(p.read())
            os.remove(path + ".part")
        vol = sum((volume(m) for m in bodies), Fraction(0))
        manifest.append({"name": name, "file": name + ".stl", "format": "ascii", "triangles": sum(len(m.t) for m in bodies),
                         "volume": float(vol), "volume_exact": f"{vol.numerator}/{vol.denominator}", "area": sum(area(m) for m in bodies),
                         "how": "one solid block per body; the union of touching bodies has the sum of their volumes"})
    cdir = os.path.join(out, "casting")
    os.makedirs(cdir, exist_ok=True)
    bodies, total = [], 0
    for name, m in casting():
        write_binary(os.path.join(cdir, name + ".stl"), m)
        bodies.append({"file": "casting/" + name + ".stl", "triangles": len(m.t), "volume": float(volume(m))})
        total += len(m.t)
    manifest.append({"name": "casting", "files": "casting/*.stl", "triangles": total, "bodies": bodies,
                     "how": "each body's volume exactly as above; the union's volume is measured by cutcell "
                            "(CGAL exact corefinement) and is below the sum of the bodies"})
    print(f"casting: {len(bodies)} bodies, {total} triangles", file=sys.stderr)
    with open(os.path.join(out, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
