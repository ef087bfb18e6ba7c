#!/usr/bin/env python3
"""CLI smoke tests: runs the cutcell binary as a user would and reads back every output file.

usage: cli_test.py CUTCELL_BINARY SOURCE_DIR
"""
import glob
import json
import os
import re
import resource
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ET

BIN, SRC = sys.argv[1], sys.argv[2]
IMAGES = sys.argv[3] if len(sys.argv) > 3 else None  # where the check images go
MODELS = os.path.join(SRC, "reference_models")


def slurp(path, mode="r"):
    with open(path, mode) as f:
        return f.read()


def spit(path, content):
    with open(path, "wb" if isinstance(content, bytes) else "w") as f:
        f.write(content)


def run(*args, env=None):
    p = subprocess.run([BIN, *args], capture_output=True, text=True, timeout=300, env=env)
    return p.returncode, p.stdout, p.stderr


def read_stl_triangles(path):
    """The corners of an STL's facets, in file order (ASCII or binary)."""
    data = slurp(path, "rb")
    if data.startswith(b"solid") and b"facet" in data[:400]:
        corners = [tuple(float(x) for x in line.split()[1:4]) for line in data.decode().splitlines() if line.split()[:1] == ["vertex"]]
    else:
        n = struct.unpack("<I", data[80:84])[0]
        corners = [struct.unpack("<3f", data[84 + 50 * i + 12 + 12 * k: 84 + 50 * i + 24 + 12 * k]) for i in range(n) for k in range(3)]
    return [corners[3 * i: 3 * i + 3] for i in range(len(corners) // 3)]


def read_vtk_appended(path):
    """Returns (xml root, {array name: bytes}) of a VTK XML file with one raw appended block."""
    data = slurp(path, "rb")
    start = data.index(b"<AppendedData")
    under = data.index(b"_", start) + 1
    head = data[:start].decode() + "</VTKFile>"
    root = ET.fromstring(head)
    arrays = {}
    for el in root.iter("DataArray"):
        off = under + int(el.get("offset"))
        (n,) = struct.unpack_from("<Q", data, off)
        arrays[el.get("Name")] = data[off + 8: off + 8 + n]
    return root, arrays


def read_ccm(path):
    d = slurp(path, "rb")
    assert d[:8] == b"CUTCELL1", d[:8]
    version, bodies = struct.unpack_from("<II", d, 8)
    origin = struct.unpack_from("<3d", d, 16)
    spacing = struct.unpack_from("<3d", d, 40)
    dims = struct.unpack_from("<3q", d, 64)
    nrec, nfaces, npoints = struct.unpack_from("<3Q", d, 88)
    n = dims[0] * dims[1] * dims[2]
    off = 112
    types = d[off: off + n]
    off += n + 2 * n
    recs = []
    for r in range(nrec):
        cell, body, flags, vf = struct.unpack_from("<qIId", d, off)
        af = struct.unpack_from("<6d", d, off + 24)
        first, count = struct.unpack_from("<QI", d, off + 72)
        recs.append((cell, body, flags, vf, af, first, count))
        off += 88
    faces = []
    for f in range(nfaces):
        body, facet, first, count = struct.unpack_from("<IIQI", d, off)
        faces.append((body, facet, first, count))
        off += 48
    assert off + 24 * npoints == len(d), (off, npoints, len(d))
    points = [struct.unpack_from("<3d", d, off + 24 * i) for i in range(npoints)]
    return dict(version=version, bodies=bodies, origin=origin, spacing=spacing, dims=dims, types=types, records=recs, faces=faces,
                points=points)


class Cli(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="cutcell-cli-")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_help_documents_every_option(self):
        rc, out, _ = run("--help")
        self.assertEqual(rc, 0)
        self.assertIn("mesh", out)
        rc, out, _ = run("mesh", "--help")
        self.assertEqual(rc, 0)
        for opt in ("--cells", "--dx", "--origin", "--dims", "--output", "--precision", "--format", "--threads", "--verify-exact", "--quiet"):
            self.assertIn(opt, out)

    def test_mesh_writes_every_output_consistently(self):
        out = os.path.join(self.tmp, "o")
        model = os.path.join(MODELS, "sphere_32.stl")
        rc, _, err = run("mesh", model, "--cells", "20000", "-o", out, "--precision", "12")
        self.assertEqual(rc, 0, err)
        self.assertEqual(len(err.strip().splitlines()), 1, err)
        self.assertRegex(err, r"cells .* cut, .* inner; volume")
        s = json.loads(slurp(os.path.join(out, "summary.json")))
        vol = s["volumes"]["mesh"]
        self.assertLess(abs(s["volumes"]["relative_difference"]), 1e-12)
        h = s["grid"]["spacing"]
        cellvol = h[0] * h[1] * h[2]
        # cells.txt: the paper's header and one row per cut cell
        lines = slurp(os.path.join(out, "cells.txt")).splitlines()
        self.assertTrue(lines[0].startswith("coordinate : "))
        self.assertEqual(lines[1], "Number of Voxel information : %d %d %d" % tuple(s["grid"]["dims"]))
        self.assertTrue(lines[2].startswith("Size of Voxel : "))
        self.assertEqual(lines[3], "Number of Cast Voxel : %d" % (s["counts"]["cut"] + s["counts"]["inner"]))
        self.assertEqual(lines[4], "i j k stl a_xm a_xp a_ym a_yp a_zm a_zp vol")
        rows = [l.split() for l in lines[5:]]
        self.assertEqual(len(rows), s["counts"]["cut"])
        txt_volume = (sum(float(r[10]) for r in rows) + s["counts"]["inner"]) * cellvol
        self.assertAlmostEqual(txt_volume / vol, 1.0, delta=1e-9)
        # grid.vti: the sum of the volume fractions is the mesh volume
        root, arr = read_vtk_appended(os.path.join(out, "grid.vti"))
        n = s["grid"]["cells"]
        vf = struct.unpack("<%dd" % n, arr["volume_fraction"])
        self.assertAlmostEqual(sum(vf) * cellvol / vol, 1.0, delta=1e-12)
        types = arr["type"]
        self.assertEqual(sum(1 for t in types if t == 1), s["counts"]["cut"])
        self.assertEqual(len(arr["area_fraction"]), 48 * n)
        # surface.vtp: the body faces together are the closed surface again
        root, arr = read_vtk_appended(os.path.join(out, "surface.vtp"))
        pts = struct.unpack("<%dd" % (len(arr["Points"]) // 8), arr["Points"])
        offsets = struct.unpack("<%dq" % (len(arr["offsets"]) // 8), arr["offsets"])
        six_v, start = 0.0, 0
        for end in offsets:
            poly = [pts[3 * i: 3 * i + 3] for i in range(start, end)]
            for k in range(1, len(poly) - 1):
                a, b, c = poly[0], poly[k], poly[k + 1]
                six_v += (a[0] * (b[1] * c[2] - b[2] * c[1]) + a[1] * (b[2] * c[0] - b[0] * c[2]) + a[2] * (b[0] * c[1] - b[1] * c[0]))
            start = end
        self.assertAlmostEqual(six_v / 6 / vol, 1.0, delta=1e-9)
        # ... each polygon in the box of its cell and on the plane of its facet (numbered from 1 in
        # the file), of body 1
        cells = struct.unpack("<%dq" % (len(arr["cell"]) // 8), arr["cell"])
        facets = struct.unpack("<%di" % (len(arr["facet"]) // 4), arr["facet"])
        self.assertEqual(set(struct.unpack("<%di" % (len(arr["body"]) // 4), arr["body"])), {1})
        self.assertEqual(len(cells), len(offsets))
        self.assertEqual(len(facets), len(offsets))
        triangles = read_stl_triangles(model)
        nx, ny, _ = s["grid"]["dims"]
        o = s["grid"]["origin"]
        start = 0
        for end, cell, facet in zip(offsets, cells, facets):
            idx = (cell % nx, (cell // nx) % ny, cell // (nx * ny))
            self.assertTrue(1 <= facet <= len(triangles), facet)
            a, b, c = triangles[facet - 1]
            n = [(b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]), (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]),
                 (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])]
            norm = sum(x * x for x in n) ** 0.5
            for i in range(start, end):
                p = pts[3 * i: 3 * i + 3]
                for k in range(3):
                    lo = o[k] + idx[k] * h[k]
                    self.assertTrue(lo - 1e-9 * h[k] <= p[k] <= lo + h[k] + 1e-9 * h[k], ("point outside its cell", cell, p))
                self.assertLess(abs(sum(n[k] * (p[k] - a[k]) for k in range(3))) / norm, 1e-9 * h[0], ("point off its facet", facet, p))
            start = end
        # mesh.ccm: header, dense types and records agree with the summary
        ccm = read_ccm(os.path.join(out, "mesh.ccm"))
        self.assertEqual(list(ccm["dims"]), s["grid"]["dims"])
        cut_vf = sum(r[3] for r in ccm["records"] if ccm["types"][r[0]] == 1)
        self.assertAlmostEqual((cut_vf + s["counts"]["inner"]) * cellvol / vol, 1.0, delta=1e-12)
        # ... its body faces on the planes of their facets, in the boxes of their records' cells
        self.assertEqual(sum(r[6] for r in ccm["records"]), len(ccm["faces"]))
        for cell, body, _, _, _, first, count in ccm["records"]:
            idx = (cell % nx, (cell // nx) % ny, cell // (nx * ny))
            for body_of_face, facet, first_point, point_count in ccm["faces"][first: first + count]:
                self.assertEqual(body_of_face, body)
                self.assertTrue(1 <= facet <= len(triangles), facet)
                a, b, c = triangles[facet - 1]
                n = [(b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]), (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]),
                     (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])]
                norm = sum(x * x for x in n) ** 0.5
                for p in ccm["points"][first_point: first_point + point_count]:
                    for k in range(3):
                        lo = o[k] + idx[k] * h[k]
                        self.assertTrue(lo - 1e-9 * h[k] <= p[k] <= lo + h[k] + 1e-9 * h[k], ("ccm point outside its cell", cell, p))
                    self.assertLess(abs(sum(n[k] * (p[k] - a[k]) for k in range(3))) / norm, 1e-9 * h[0], ("ccm point off its facet", facet, p))

    def assert_grid_vti_follows_the_records(self, out):
        """grid.vti's dense fractions against mesh.ccm: a cell with records has their sums; a cell
        without has 1/0 by its type and, per face, the value of the record across it, else the
        voxel rule; a face shared by two cells has one value."""
        s = json.loads(slurp(os.path.join(out, "summary.json")))
        nx, ny, nz = s["grid"]["dims"]
        n = nx * ny * nz
        _, arr = read_vtk_appended(os.path.join(out, "grid.vti"))
        vf = struct.unpack("<%dd" % n, arr["volume_fraction"])
        af = struct.unpack("<%dd" % (6 * n), arr["area_fraction"])
        types = arr["type"]
        ccm = read_ccm(os.path.join(out, "mesh.ccm"))
        self.assertEqual(types, ccm["types"])
        merged = {}
        for cell, _, _, rvf, raf, _, _ in ccm["records"]:  # (cell, body) order, as the writer sums
            m = merged.setdefault(cell, [0.0, [0.0] * 6])
            m[0] += rvf
            m[1] = [x + y for x, y in zip(m[1], raf)]
        self.assertTrue(merged)
        stride = (1, nx, nx * ny)
        for c in range(n):
            idx = (c % nx, (c // nx) % ny, c // (nx * ny))
            if c in merged:
                self.assertEqual(vf[c], merged[c][0], c)
                self.assertEqual(list(af[6 * c: 6 * c + 6]), merged[c][1], c)
            else:
                self.assertEqual(vf[c], 1.0 if types[c] == 2 else 0.0, c)
            for d in range(6):
                a, up = d // 2, d % 2
                inside = 0 <= idx[a] + (1 if up else -1) < s["grid"]["dims"][a]
                if not inside:
                    if c not in merged:
                        self.assertEqual(af[6 * c + d], 0.0, (c, d))
                    continue
                nc = c + stride[a] if up else c - stride[a]
                self.assertEqual(af[6 * c + d], af[6 * nc + (d ^ 1)], ("shared face", c, d))
                if c not in merged and nc not in merged:
                    self.assertEqual(af[6 * c + d], 1.0 if types[c] == 2 and types[nc] == 2 else 0.0, (c, d))

    def test_grid_vti_fractions_follow_the_records(self):
        a = os.path.join(MODELS, "cube.stl")
        b = os.path.join(self.tmp, "near.stl")
        # a second cube 0.03 away: with --no-union some cells hold both bodies' records
        spit(b, re.sub(r"vertex (\S+)", lambda m: "vertex %r" % (float(m.group(1)) + 1.03), slurp(a)))
        cases = [[os.path.join(MODELS, "sphere_32.stl"), "--cells", "20000"], [os.path.join(MODELS, "box_rotated.stl"), "--cells", "6000"],
                 [a, b, "--no-union", "--cells", "9000"]]
        for k, args in enumerate(cases):
            out = os.path.join(self.tmp, "g%d" % k)
            rc, _, err = run("mesh", *args, "--format", "vti,ccm", "-o", out, "-q")
            self.assertEqual(rc, 0, err)
            self.assert_grid_vti_follows_the_records(out)

    def test_format_writes_only_the_chosen_files(self):
        out = os.path.join(self.tmp, "f")
        rc, _, err = run("mesh", os.path.join(MODELS, "sphere_32.stl"), "--cells", "5000", "--format", "ccm,cells", "-o", out, "-q")
        self.assertEqual(rc, 0, err)
        self.assertEqual(sorted(os.listdir(out)), ["cells.txt", "mesh.ccm", "summary.json"])
        s = json.loads(slurp(os.path.join(out, "summary.json")))
        self.assertEqual(sorted(s["files"]), ["cells.txt", "mesh.ccm", "summary.json"])
        rc, _, err = run("mesh", os.path.join(MODELS, "sphere_32.stl"), "--cells", "5000", "--format", "ccm,vtk", "-o", out)
        self.assertEqual(rc, 1)
        self.assertIn("unknown name 'vtk'", err)

    def test_union_runs_are_identical_for_any_thread_count(self):
        # A process-level check: the order in which CGAL's corefinement leaves vertices and faces
        # follows the heap's history (the input paths' lengths were enough to change it), so the
        # union is put in a canonical order; the same mesh.ccm must come out for 1 and 2 threads,
        # for relative and absolute paths and on the plain heap: the CLI restarts itself with
        # glibc's huge-page heaps (src/cli/large_pages.cpp) unless the user set the tunable.
        bodies = sorted(glob.glob(os.path.join(MODELS, "casting", "*.stl")))
        relative = [os.path.relpath(b, MODELS) for b in bodies]
        plain_heap = dict(os.environ, GLIBC_TUNABLES="glibc.malloc.hugetlb=0")
        outputs = []
        for threads, env, cwd, inputs in (("1", None, None, bodies), ("2", None, None, bodies), ("2", plain_heap, None, bodies),
                                          ("2", None, MODELS, relative)):
            out = os.path.join(self.tmp, "t%s%d" % (threads, len(outputs)))
            p = subprocess.run([os.path.abspath(BIN), "mesh", *inputs, "--cells", "20000", "--threads", threads, "--format", "ccm", "-o", out, "-q"],
                               capture_output=True, text=True, timeout=300, env=env, cwd=cwd)
            self.assertEqual(p.returncode, 0, p.stderr)
            outputs.append(open(os.path.join(out, "mesh.ccm"), "rb").read())
        for k in range(1, len(outputs)):
            self.assertEqual(outputs[0], outputs[k], k)

    def test_explicit_grid(self):
        out = os.path.join(self.tmp, "o")
        rc, _, err = run("mesh", os.path.join(MODELS, "cube.stl"), "--dx", "0.25", "--origin=-0.5,-0.5,-0.5", "--dims", "8,8,8", "-o", out, "-q")
        self.assertEqual(rc, 0, err)
        s = json.loads(slurp(os.path.join(out, "summary.json")))
        self.assertEqual(s["counts"]["cut"], 0)
        self.assertEqual(s["counts"]["inner"], 64)

    def test_usage_errors_exit_1(self):
        cube = os.path.join(MODELS, "cube.stl")
        for args in (["--cells", "0"], ["--cells", "abc"], ["--dx", "-1"], ["--dx", "1e-300"], ["--cells", "100", "--dx", "1"],
                     ["--dx", "0.1", "--origin", "1,2"], ["--bogus"], []):
            rc, _, err = run("mesh", cube, *args, "-o", os.path.join(self.tmp, "u"))
            self.assertEqual(rc, 1, (args, err))
            self.assertEqual(len(err.strip().splitlines()), 1, err)
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "u", "cells.txt")))

    def test_bad_input_keeps_earlier_outputs(self):
        out = os.path.join(self.tmp, "o")
        rc, _, err = run("mesh", os.path.join(MODELS, "cube.stl"), "--cells", "1000", "-o", out, "-q")
        self.assertEqual(rc, 0, err)
        before = slurp(os.path.join(out, "cells.txt"))
        data = slurp(os.path.join(MODELS, "sphere_8.stl"), "rb")
        bad = {"truncated.stl": data[:-7], "open.stl": data[:84 - 4] + struct.pack("<I", 223) + data[84:-50],
               "garbage.stl": b"solid x\nfacet normal 0 0 0\nouter loop\nvertex 0 0 zero\n", "missing.stl": None}
        for name, content in bad.items():
            path = os.path.join(self.tmp, name)
            if content is not None:
                spit(path, content)
            rc, _, err = run("mesh", path, "--cells", "1000", "-o", out)
            self.assertEqual(rc, 2, (name, err))
            self.assertEqual(len(err.strip().splitlines()), 1, err)
            self.assertIn(name, err)
            self.assertEqual(slurp(os.path.join(out, "cells.txt")), before)
            self.assertEqual([f for f in os.listdir(out) if f.startswith(".")], [])

    def test_a_failed_write_keeps_earlier_outputs(self):
        # A file size limit stands in for a full disk: writes past it fail with EFBIG (SIGXFSZ
        # ignored). Whichever file fails (mesh writes its files side by side), each command must
        # say which and leave every file of the earlier runs as it was, with no temporary files.
        out = os.path.join(self.tmp, "o")
        model = os.path.join(MODELS, "sphere_32.stl")
        rc, _, err = run("mesh", model, "--cells", "2000", "-o", out, "-q")
        self.assertEqual(rc, 0, err)

        fill, mapped = os.path.join(self.tmp, "fill"), os.path.join(self.tmp, "asm")
        rc, _, err = run("fill", os.path.join(out, "mesh.ccm"), "--sequence", "2", "-o", fill)
        self.assertEqual(rc, 0, err)
        rc, _, err = run("asm", os.path.join(out, "mesh.ccm"), os.path.join(fill, "fill_0002.raw"), "-o", mapped, "-q")
        self.assertEqual(rc, 0, err)
        before = {d: {f: slurp(os.path.join(d, f), "rb") for f in os.listdir(d)} for d in (out, fill, mapped)}

        def limited(size):
            def set_limit():
                signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
                resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))
            return set_limit

        for args, size, names in ((["mesh", model, "--cells", "200000", "-o", out, "-q"], 1 << 16, r"(grid\.vti|surface\.vtp|mesh\.ccm|cells\.txt)"),
                                  (["fill", os.path.join(out, "mesh.ccm"), "--sequence", "2", "-o", fill], 4096, r"fill_0001\.raw"),
                                  (["asm", os.path.join(out, "mesh.ccm"), os.path.join(fill, "fill_0002.raw"), "-o", mapped, "-q",
                                    "--format", "vtp,ply"], 4096, r"asm_0001\.vtp")):
            p = subprocess.run([BIN, *args], capture_output=True, text=True, timeout=300, preexec_fn=limited(size))
            self.assertEqual(p.returncode, 2, (args[0], p.stderr))
            self.assertEqual(len(p.stderr.strip().splitlines()), 1, p.stderr)
            self.assertRegex(p.stderr, names + ": write failed")
            for d, files in before.items():
                self.assertEqual(sorted(os.listdir(d)), sorted(files), (args[0], d))
                for f, content in files.items():
                    self.assertEqual(slurp(os.path.join(d, f), "rb"), content, (args[0], f))

    def test_two_bodies_get_their_ids(self):
        out = os.path.join(self.tmp, "o")
        a = os.path.join(MODELS, "cube.stl")
        b = os.path.join(self.tmp, "shifted.stl")
        text = slurp(a)
        text = re.sub(r"vertex (\S+)", lambda m: "vertex %r" % (float(m.group(1)) + 2.5), text)
        spit(b, text)
        rc, _, err = run("mesh", a, b, "--cells", "8000", "-o", out, "-q")
        self.assertEqual(rc, 0, err)
        ids = {l.split()[3] for l in slurp(os.path.join(out, "cells.txt")).splitlines()[5:]}
        self.assertEqual(ids, {"1", "2"})
        # the same body twice: their union is the cube itself
        rc, _, err = run("mesh", a, a, "--cells", "8000", "-o", out, "-q")
        self.assertEqual(rc, 0, err)
        s = json.loads(slurp(os.path.join(out, "summary.json")))
        self.assertEqual(len(s["union"]), 1)
        self.assertAlmostEqual(s["volumes"]["mesh"], 1.0, delta=1e-12)


class Post(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="cutcell-post-")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_fill_and_asm_as_a_user_would(self):
        mesh, fill, out = (os.path.join(self.tmp, d) for d in ("mesh", "fill", "asm"))
        rc, _, err = run("mesh", os.path.join(MODELS, "casting_pulley.stl"), "--cells", "129500", "-o", mesh, "-q")
        self.assertEqual(rc, 0, err)
        rc, _, err = run("fill", os.path.join(mesh, "mesh.ccm"), "--sequence", "4", "-o", fill)
        self.assertEqual(rc, 0, err)
        info = json.loads(slurp(os.path.join(fill, "fill.json")))
        self.assertEqual(len(info["steps"]), 4)
        vols = [s["fluid_volume"] for s in info["steps"]]
        self.assertAlmostEqual(vols[-1] / info["open_volume"], 1.0, delta=1e-9)
        fills = [os.path.join(fill, s["file"]) for s in info["steps"]]
        rc, _, err = run("asm", os.path.join(mesh, "mesh.ccm"), *fills, "-o", out, "--format", "vtp,ply,stl")
        self.assertEqual(rc, 0, err)
        pvd = slurp(os.path.join(out, "asm.pvd"))
        for k in range(1, 5):
            name = "asm_%04d" % k
            self.assertIn(name + ".vtp", pvd)
            for ext in (".vtp", ".ply", ".stl"):
                self.assertTrue(os.path.exists(os.path.join(out, name + ext)))
            _, arr = read_vtk_appended(os.path.join(out, name + ".vtp"))
            self.assertEqual(set(arr["part"]), {0, 1} if k < 4 else {1})
        # enclosed volume reported per step follows the fill volumes within 1 %
        steps = re.findall(r"enclosed volume ([0-9.e+-]+)", err)
        for got, want in zip(map(float, steps), vols):
            self.assertAlmostEqual(got / want, 1.0, delta=0.01)
        if IMAGES:
            os.makedirs(IMAGES, exist_ok=True)
            subprocess.run([sys.executable, os.path.join(SRC, "scripts", "render_surface.py"), os.path.join(IMAGES, "asm_pulley.png"),
                            *[os.path.join(out, "asm_%04d.vtp" % k) for k in range(1, 5)], "--size", "300", "220"], check=True, timeout=300)

    @unittest.skipUnless(IMAGES, "no folder for check images given")
    def test_casting_check_image(self):
        """The metal rising in the shipped casting set: look at check-images/asm_casting.png."""
        mesh, fill, out = (os.path.join(self.tmp, d) for d in ("mesh", "fill", "asm"))
        models = sorted(os.path.join(MODELS, "casting", f) for f in os.listdir(os.path.join(MODELS, "casting")))
        self.assertEqual(run("mesh", *models, "--cells", "129500", "-o", mesh, "-q")[0], 0)
        self.assertEqual(run("fill", os.path.join(mesh, "mesh.ccm"), "--sequence", "6", "-o", fill)[0], 0)
        fills = [os.path.join(fill, "fill_%04d.raw" % k) for k in range(1, 7)]
        self.assertEqual(run("asm", os.path.join(mesh, "mesh.ccm"), *fills, "-o", out, "-q")[0], 0)
        os.makedirs(IMAGES, exist_ok=True)
        subprocess.run([sys.executable, os.path.join(SRC, "scripts", "render_surface.py"), os.path.join(IMAGES, "asm_casting.png"),
                        *[os.path.join(out, "asm_%04d.vtp" % k) for k in range(1, 7)]], check=True, timeout=600)

    def test_bad_fill_inputs(self):
        mesh = os.path.join(self.tmp, "mesh")
        rc, _, err = run("mesh", os.path.join(MODELS, "sphere_8.stl"), "--cells", "2000", "-o", mesh, "-q")
        self.assertEqual(rc, 0, err)
        bad = os.path.join(self.tmp, "bad.raw")
        spit(bad, b"\0" * 12)
        rc, _, err = run("asm", os.path.join(mesh, "mesh.ccm"), bad, "-o", os.path.join(self.tmp, "a"))
        self.assertEqual(rc, 2, err)
        self.assertIn("bad.raw", err)
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "a", "asm.pvd")))
        spit(bad, b"CUTCELL1")
        rc, _, err = run("fill", bad, "--level", "0", "-o", os.path.join(self.tmp, "f"))
        self.assertEqual(rc, 2, err)
        rc, _, err = run("fill", os.path.join(mesh, "mesh.ccm"), "-o", os.path.join(self.tmp, "f"))
        self.assertEqual(rc, 1, err)

    def test_vti_fill_fields_in_every_uncompressed_form(self):
        """A solver's .vti as VTK and ParaView write it: ascii, inline base64, appended raw or base64,
        UInt32 or UInt64 block headers, header and data encoded apart or together."""
        import base64
        mesh = os.path.join(self.tmp, "mesh")
        rc, _, err = run("mesh", os.path.join(MODELS, "sphere_8.stl"), "--cells", "4000", "-o", mesh, "-q")
        self.assertEqual(rc, 0, err)
        ccm = os.path.join(mesh, "mesh.ccm")
        rc, _, err = run("fill", ccm, "--level", "0.1", "-o", os.path.join(self.tmp, "f"))
        self.assertEqual(rc, 0, err)
        raw = slurp(os.path.join(self.tmp, "f", "fill_0001.raw"), "rb")
        n = len(raw) // 4
        dims = read_ccm(ccm)["dims"]

        def vti(array, appended=b"", header="UInt32", extra=""):
            return (f'<?xml version="1.0"?>\n<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" header_type="{header}"{extra}>\n'
                    f'<ImageData WholeExtent="0 {dims[0]} 0 {dims[1]} 0 {dims[2]}" Origin="0 0 0" Spacing="1 1 1">\n'
                    f'<Piece Extent="0 {dims[0]} 0 {dims[1]} 0 {dims[2]}"><CellData>\n'
                    '<DataArray type="Float32" Name="other" format="ascii">0</DataArray>\n'
                    f'{array}\n</CellData></Piece></ImageData>\n').encode() + appended + b"\n</VTKFile>\n"

        h4, h8 = struct.pack("<I", len(raw)), struct.pack("<Q", len(raw))
        values = " ".join("%.9g" % v for v in struct.unpack("<%df" % n, raw))
        forms = {
            "ascii": vti(f'<DataArray type="Float32" Name="fill" format="ascii">{values}</DataArray>'),
            "binary_apart": vti('<DataArray type="Float32" Name="fill" format="binary">' +
                                (base64.b64encode(h4) + base64.b64encode(raw)).decode() + "</DataArray>"),
            "binary_together": vti('<DataArray type="Float32" Name="fill" format="binary">' + base64.b64encode(h8 + raw).decode() +
                                   "</DataArray>", header="UInt64"),
            "appended_raw": vti('<DataArray type="Float32" Name="fill" format="appended" offset="0"/>',
                                b'<AppendedData encoding="raw">_' + h4 + raw + b"</AppendedData>"),
            "appended_base64": vti('<DataArray type="Float32" Name="fill" format="appended" offset="0"/>',
                                   b'<AppendedData encoding="base64">_' + base64.b64encode(h8) + base64.b64encode(raw) +
                                   b"</AppendedData>", header="UInt64"),
        }
        volumes = {}
        for name, content in [("raw", None)] + list(forms.items()):
            path = os.path.join(self.tmp, "f", "fill_0001.raw") if content is None else os.path.join(self.tmp, name + ".vti")
            if content is not None:
                spit(path, content)
            rc, _, err = run("asm", ccm, path, "--fill-array", "fill", "-o", os.path.join(self.tmp, "a_" + name))
            self.assertEqual(rc, 0, (name, err))
            volumes[name] = re.search(r"enclosed volume (\S+),", err).group(1)
        self.assertEqual(len(set(volumes.values())), 1, volumes)
        compressed = os.path.join(self.tmp, "zlib.vti")
        spit(compressed, forms["appended_raw"].replace(b'header_type="UInt32"', b'header_type="UInt32" compressor="vtkZLibDataCompressor"'))
        rc, _, err = run("asm", ccm, compressed, "--fill-array", "fill", "-o", os.path.join(self.tmp, "z"))
        self.assertEqual(rc, 2, err)
        self.assertIn("save the file without compression", err)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
