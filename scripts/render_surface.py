#!/usr/bin/env python3
"""Renders VTK XML PolyData surfaces (raw appended, as cutcell writes them) to a PNG contact sheet.

usage: render_surface.py OUT.png FILE.vtp [FILE.vtp ...] [--size W H] [--view AZIMUTH ELEVATION]
Free surface (part 0) is drawn blue, wetted wall (part 1) orange, body faces without a part grey.
Pure Python (z-buffer, flat shading), so the check images need nothing but python3.
"""
import math
import struct
import sys
import xml.etree.ElementTree as ET
import zlib


def read_vtp(path):
    data = open(path, "rb").read()
    start = data.index(b"<AppendedData")
    under = data.index(b"_", start) + 1
    root = ET.fromstring(data[:start].decode() + "</VTKFile>")
    arrays = {}
    for el in root.iter("DataArray"):
        off = under + int(el.get("offset"))
        (n,) = struct.unpack_from("<Q", data, off)
        raw = data[off + 8: off + 8 + n]
        fmt = {"Float64": "d", "Int64": "q", "UInt8": "B", "Int32": "i"}[el.get("type")]
        arrays[el.get("Name")] = struct.unpack("<%d%s" % (n // struct.calcsize(fmt), fmt), raw)
    pts = arrays["Points"]
    offsets = arrays["offsets"]
    conn = arrays["connectivity"]
    part = arrays.get("part")
    polys, start = [], 0
    for k, end in enumerate(offsets):
        polys.append(([pts[3 * conn[i]: 3 * conn[i] + 3] for i in range(start, end)], part[k] if part else 2))
        start = end
    return polys


def write_png(path, w, h, rgb):
    raw = b"".join(b"\x00" + bytes(rgb[y * w * 3:(y + 1) * w * 3]) for y in range(h))
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")
    open(path, "wb").write(png)


def render(polys, w, h, az, el, bounds):
    ca, sa, ce, se = math.cos(az), math.sin(az), math.cos(el), math.sin(el)
    def view(p):
        x, y, z = p
        x1 = ca * x - sa * y
        y1 = sa * x + ca * y
        return (x1, ce * z - se * y1, se * z + ce * y1)  # screen x, screen y, depth (towards viewer)
    corners = [view((x, y, z)) for x in bounds[0] for y in bounds[1] for z in bounds[2]]
    xs = [c[0] for c in corners]
    ys = [c[1] for c in corners]
    scale = 0.92 * min(w / (max(xs) - min(xs)), h / (max(ys) - min(ys)))
    cx, cy = (max(xs) + min(xs)) / 2, (max(ys) + min(ys)) / 2
    zbuf = [-1e300] * (w * h)
    rgb = bytearray([255] * (w * h * 3))
    light = (0.3, 0.5, 0.8)
    colours = {0: (70, 130, 230), 1: (235, 140, 50), 2: (180, 180, 180)}
    for poly, part in polys:
        vp = [view(p) for p in poly]
        for k in range(1, len(vp) - 1):
            a, b, c = vp[0], vp[k], vp[k + 1]
            n = ((b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]),
                 (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]),
                 (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
            ln = math.sqrt(sum(v * v for v in n)) or 1
            shade = 0.35 + 0.65 * abs(sum(n[i] * light[i] for i in range(3)) / ln)
            col = [int(v * shade) for v in colours.get(part, colours[2])]
            sx = [(q[0] - cx) * scale + w / 2 for q in (a, b, c)]
            sy = [h / 2 - (q[1] - cy) * scale for q in (a, b, c)]
            x0, x1 = max(0, int(min(sx))), min(w - 1, int(max(sx)) + 1)
            y0, y1 = max(0, int(min(sy))), min(h - 1, int(max(sy)) + 1)
            den = (sy[1] - sy[2]) * (sx[0] - sx[2]) + (sx[2] - sx[1]) * (sy[0] - sy[2])
            if den == 0:
                continue
            for py in range(y0, y1 + 1):
                for px in range(x0, x1 + 1):
                    l0 = ((sy[1] - sy[2]) * (px - sx[2]) + (sx[2] - sx[1]) * (py - sy[2])) / den
                    l1 = ((sy[2] - sy[0]) * (px - sx[2]) + (sx[0] - sx[2]) * (py - sy[2])) / den
                    l2 = 1 - l0 - l1
                    if l0 < 0 or l1 < 0 or l2 < 0:
                        continue
                    z = l0 * a[2] + l1 * b[2] + l2 * c[2]
                    i = py * w + px
                    if z > zbuf[i]:
                        zbuf[i] = z
                        rgb[3 * i: 3 * i + 3] = bytes(col)
    return rgb


def main():
    args = sys.argv[1:]
    w, h, az, el = 360, 270, math.radians(-35), math.radians(30)
    if "--size" in args:
        i = args.index("--size"); w, h = int(args[i + 1]), int(args[i + 2]); del args[i:i + 3]
    if "--view" in args:
        i = args.index("--view"); az, el = math.radians(float(args[i + 1])), math.radians(float(args[i + 2])); del args[i:i + 3]
    out, files = args[0], args[1:]
    sets = [read_vtp(f) for f in files]
    allp = [p for s in sets for poly, _ in s for p in poly]
    bounds = [(min(p[a] for p in allp), max(p[a] for p in allp)) for a in range(3)]
    cols = min(len(sets), 3)
    rows = (len(sets) + cols - 1) // cols
    sheet = bytearray([255] * (cols * w * rows * h * 3))
    for k, s in enumerate(sets):
        img = render(s, w, h, az, el, bounds)
        ox, oy = (k % cols) * w, (k // cols) * h
        for y in range(h):
            row = ((oy + y) * cols * w + ox) * 3
            sheet[row: row + 3 * w] = img[y * w * 3:(y + 1) * w * 3]
    write_png(out, cols * w, rows * h, sheet)


if __name__ == "__main__":
    main()
