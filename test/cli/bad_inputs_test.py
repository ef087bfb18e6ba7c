#!/usr/bin/env python3
"""Runs `cutcell mesh` on every file of the bad-input catalogue (test/data/bad, expected.txt) and
of the odd-but-valid files (test/data/good): each run ends within seconds, bad files exit with the
expected code and one error line naming the file and the problem, and no cells.txt is written.

usage: bad_inputs_test.py CUTCELL_BINARY SOURCE_DIR
"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

BIN, SRC = sys.argv[1], sys.argv[2]
DATA = os.path.join(SRC, "test", "data")


def run(path, out):
    return subprocess.run([BIN, "mesh", path, "--cells", "3000", "-o", out, "-q"], capture_output=True, text=True, timeout=30)


class BadInputs(unittest.TestCase):
    def test_catalogue(self):
        with open(os.path.join(DATA, "bad", "expected.txt")) as f:
            cases = [l.strip().split("|") for l in f if l.strip()]
        self.assertGreater(len(cases), 20)
        for name, code, text in cases:
            with self.subTest(name), tempfile.TemporaryDirectory() as out:
                p = run(os.path.join(DATA, "bad", name), out)
                self.assertEqual(p.returncode, int(code), p.stderr)
                errors = [l for l in p.stderr.splitlines() if "error" in l]
                self.assertEqual(len(errors), 1, p.stderr)
                self.assertIn(name, errors[0])
                self.assertIn(text, errors[0])
                self.assertEqual(os.listdir(out), [], "nothing may be written on error")

    def test_regressions_of_other_readers(self):
        """Inputs the fuzzers found (test/data/bad_ccm): clear errors, no crash."""
        for name in sorted(os.listdir(os.path.join(DATA, "bad_ccm"))):
            with self.subTest(name), tempfile.TemporaryDirectory() as out:
                path = os.path.join(DATA, "bad_ccm", name)
                p = subprocess.run([BIN, "fill", path, "--level", "0", "-o", out], capture_output=True, text=True, timeout=30)
                self.assertEqual(p.returncode, 2, p.stderr)
                self.assertIn(name, p.stderr)
                self.assertEqual(os.listdir(out), [])

    def test_paths_that_are_not_models(self):
        with tempfile.TemporaryDirectory() as tmp:
            folder = os.path.join(tmp, "looks_like.stl")
            os.mkdir(folder)
            plain = os.path.join(tmp, "model")
            with open(plain, "w") as f:
                f.write("solid x\nendsolid x\n")
            cases = [(folder, "is a folder"), (plain, "no file extension"), (os.path.join(DATA, "bad", "expected.txt"), "unknown model format '.txt'"),
                     (os.path.join(tmp, "missing.stl"), "cannot open file")]
            for path, text in cases:
                with self.subTest(path), tempfile.TemporaryDirectory() as out:
                    p = run(path, out)
                    self.assertEqual(p.returncode, 2, p.stderr)
                    errors = [l for l in p.stderr.splitlines() if "error" in l]
                    self.assertEqual(len(errors), 1, p.stderr)
                    self.assertIn(path, errors[0])
                    self.assertIn(text, errors[0])
                    self.assertEqual(os.listdir(out), [])

    def test_odd_but_valid_files(self):
        volumes = {"ascii_two_solids.stl": 2.0, "shells_touching_at_a_vertex.stl": 2.0,
                   "one_shell_inverted.stl": 2.0, "hollow_box_all_inverted.stl": 0.875}
        for name in sorted(os.listdir(os.path.join(DATA, "good"))):
            with self.subTest(name), tempfile.TemporaryDirectory() as out:
                p = run(os.path.join(DATA, "good", name), out)
                self.assertEqual(p.returncode, 0, p.stderr)
                with open(os.path.join(out, "summary.json")) as f:
                    s = json.load(f)
                want = volumes.get(name, 8.0 if "below_128" in name else 1.0)
                self.assertAlmostEqual(s["volumes"]["mesh"], want, delta=1e-12 * want)
                self.assertLess(abs(s["volumes"]["relative_difference"]), 1e-12)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
