#!/usr/bin/env python3
"""Writes the bad-input catalogue of test/data/ (committed with its output): malformed and
degenerate STL files, each with the exit code and message `cutcell mesh` must give
(bad/expected.txt: file|exit code|text the one-line error must contain), plus files that look
odd but are valid (good/)."""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
BOX = [((0, 0, 0), (0, 1, 0), (1, 1, 0)), ((0, 0, 0), (1, 1, 0), (1, 0, 0)), ((0, 0, 1), (1, 0, 1), (1, 1, 1)),
       ((0, 0, 1), (1, 1, 1), (0, 1, 1)), ((0, 0, 0), (1, 0, 0), (1, 0, 1)), ((0, 0, 0), (1, 0, 1), (0, 0, 1)),
       ((0, 1, 0), (0, 1, 1), (1, 1, 1)), ((0, 1, 0), (1, 1, 1), (1, 1, 0)), ((0, 0, 0), (0, 0, 1), (0, 1, 1)),
       ((0, 0, 0), (0, 1, 1), (0, 1, 0)), ((1, 0, 0), (1, 1, 0), (1, 1, 1)), ((1, 0, 0), (1, 1, 1), (1, 0, 1))]


def binary(tris, header=b"binary", count=None, attr=b"\0\0"):
    out = header.ljust(80, b" ")[:80] + struct.pack("<I", len(tris) if count is None else count)
    for t in tris:
        out += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *v) for v in t) + attr
    return out


def ascii(tris, name="part", fmt="%r"):
    s = f"solid {name}\n"
    for t in tris:
        s += "facet normal 0 0 0\n outer loop\n" + "".join("  vertex " + " ".join(fmt % c for c in v) + "\n" for v in t)
        s += " endloop\nendfacet\n"
    return s + f"endsolid {name}\n"


def shifted(tris, d):
    return [tuple(tuple(c + d[i] for i, c in enumerate(v)) for v in t) for t in tris]


CUBE_POINTS = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
CUBE_QUADS = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]


def off(points=CUBE_POINTS, faces=CUBE_QUADS, header="OFF", counts=None):
    nv, nf = counts or (len(points), len(faces))
    return (f"{header}\n# a unit cube of quads\n{nv} {nf} 0\n" + "".join("%r %r %r\n" % p for p in points) +
            "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in faces)).encode()


def obj(points=CUBE_POINTS, faces=None):
    faces = faces if faces is not None else [" ".join(str(i + 1) for i in f) for f in CUBE_QUADS]
    return ("".join("v %r %r %r\n" % p for p in points) + "".join(f"f {f}\n" for f in faces)).encode()


def ply(fmt="ascii", points=CUBE_POINTS, faces=CUBE_QUADS, vertex_count=None, before=""):
    head = (f"ply\nformat {fmt} 1.0\n{before}element vertex {len(points) if vertex_count is None else vertex_count}\n"
            "property float x\nproperty float y\nproperty float z\n"
            f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n")
    if fmt == "ascii":
        return (head + "".join("%r %r %r\n" % p for p in points) +
                "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in faces)).encode()
    e = "<" if fmt == "binary_little_endian" else ">"
    return (head.encode() + b"".join(struct.pack(e + "3f", *p) for p in points) +
            b"".join(struct.pack(e + "B%di" % len(f), len(f), *f) for f in faces))


BAD = {
    "empty.stl": (b"", 2, "empty"),
    "tiny.stl": (b"\x01\x02garbage", 2, "not an STL"),
    "truncated_binary.stl": (binary(BOX)[:-20], 2, "does not match"),
    "count_too_big.stl": (binary(BOX, count=13), 2, "does not match"),
    "count_too_small.stl": (binary(BOX, count=11), 2, "does not match"),
    "count_ffffffff.stl": (binary(BOX, count=0xFFFFFFFF), 2, "does not match"),
    "count_wraps_32bit.stl": (binary(BOX, count=(2**32 - 84) // 50 + 1)[:84] + binary(BOX)[84:], 2, "does not match"),
    "zero_facets.stl": (binary([]), 2, "zero facets"),
    "header_only_solid.stl": (b"solid x" + b" " * 77, 2, "solid 'x' has no facets"),
    "nan_binary.stl": (binary(BOX[:3] + [((float("nan"), 0, 0), (1, 0, 0), (0, 1, 0))] + BOX[4:]), 2, "facet 4 has a non-finite"),
    "inf_binary.stl": (binary(BOX[:6] + [((float("inf"), 0, 0), (1, 0, 0), (0, 1, 0))] + BOX[7:]), 2, "facet 7 has a non-finite"),
    "nan_ascii.stl": (ascii(BOX).replace("vertex 1 1 0", "vertex nan 1 0", 1).encode(), 2, "facet 1: number 'nan' is out of range or not finite"),
    "overflow_ascii.stl": (ascii(BOX).replace("vertex 1 1 0", "vertex 1e999 1 0", 1).encode(), 2, "out of range"),
    "comma_decimal.stl": (ascii(BOX).replace("vertex 1 1 0", "vertex 1,5 1 0", 1).encode(), 2, "expected a number"),
    "missing_coordinate.stl": (ascii(BOX).replace("vertex 1 1 0", "vertex 1 1", 1).encode(), 2, "expected a number"),
    "four_vertices.stl": (ascii(BOX).replace(" endloop", "  vertex 2 2 2\n endloop", 1).encode(), 2, "more than three vertices"),
    "truncated_ascii.stl": (ascii(BOX)[:300].encode(), 2, "at the end of the file (truncated?)"),
    "garbage_token.stl": (ascii(BOX).replace("outer loop", "outer lop", 1).encode(), 2, "expected 'loop'"),
    "open_box.stl": (binary(BOX[:-1]), 2, "not closed"),
    "non_manifold.stl": (binary(BOX + shifted(BOX, (1, 1, 0))), 2, "non-manifold"),
    "duplicate_facet.stl": (binary(BOX + [BOX[4]]), 2, "duplicate facets 5 and 13"),
    "self_intersecting.stl": (ascii(BOX + shifted(BOX, (0.5, 0.5, 0.5)), "two").encode(), 3, "intersects itself"),
    "nested_same_orientation.stl": (ascii(BOX + [tuple(tuple(0.25 + 0.5 * c for c in v) for v in t) for t in BOX]).encode(), 3,
                                    "nested with the same orientation"),
    "degenerate_only.stl": (binary([((0, 0, 0), (0, 0, 0), (1, 1, 1))] * 3), 2, "no usable facets"),
    "sliver_t_junction.stl": (binary([t for t in BOX if t != ((0, 0, 1), (1, 1, 1), (0, 1, 1))] +
                                     [((0, 0, 1), (0.5, 0.5, 1), (0, 1, 1)), ((0.5, 0.5, 1), (1, 1, 1), (0, 1, 1)),
                                      ((0, 0, 1), (1, 1, 1), (0.5, 0.5, 1))]), 2, "facet 14 has zero area"),
    "zero_thickness_sheet.stl": (ascii([((0, 0, 0), (1, 0, 0), (0, 1, 0)), ((0, 0, 0), (0, 1, 0), (1, 0, 0))]).encode(), 2,
                                 "facets 1 and 2 are the same triangle facing both ways"),
    "garbage_bytes_after_endsolid.stl": (ascii(BOX).encode() + b"\x01\x02junk", 2, "expected 'solid', found '\\x01\\x02junk'"),
    "collinear_only.stl": (binary([((0, 0, 0), (1, 1, 1), (2, 2, 2)), ((0, 0, 0), (2, 2, 2), (1, 1, 1))]), 2, "every facet has zero area"),
    # OFF, OBJ and PLY: the cases CGAL 5.5's readers get wrong and the fuzzer's kinds of input.
    "off_corner_count_huge.off": (off().replace(b"4 0 3 2 1", b"3333333333333300 0 3 2 1"), 2, "declares 3333333333333300 corners"),
    "off_counts_too_big.off": (off(counts=(4000000000, 6)), 2, "cannot fit"),
    "off_index_out_of_range.off": (off(faces=CUBE_QUADS[:-1] + [(3, 0, 4, 9)]), 2, "refers to vertex 10 of 8"),
    "off_nan.off": (off(points=CUBE_POINTS[:-1] + [(float("nan"), 1, 1)]), 2, "not finite"),
    "off_binary.off": (b"OFF BINARY\n" + b"\0" * 64, 2, "binary OFF is not supported"),
    "off_truncated.off": (off()[:-10], 2, "unexpected end of the file"),
    "off_truncated_counts.off": (off()[:-30], 2, "cannot fit in the 78 bytes"),
    "off_bad_keyword.off": (b"OFX\n8 6 0\n", 2, "not an OFF file"),
    "obj_zero_index.obj": (obj(faces=["0 1 2"]), 2, "bad face corner '0'"),
    "obj_back_past_first.obj": (obj(faces=["-9 -1 -2"]), 2, "counts back past the first vertex"),
    "obj_two_corners.obj": (obj(faces=["1 2"]), 2, "has 2 corners"),
    "obj_no_vertices.obj": (b"# nothing\ng group\n", 2, "no vertices"),
    "obj_bad_number.obj": (obj().replace(b"v 1 0 0", b"v 1,0 0 0", 1), 2, "expected a number"),
    "ply_property_before_element.ply": (ply(before="property float w\n"), 2, "'property' before any 'element'"),
    "ply_count_huge.ply": (ply(vertex_count=4000000000), 2, "cannot fit in the file"),
    "ply_no_end_header.ply": (b"ply\nformat ascii 1.0\nelement vertex 3\n", 2, "no 'end_header'"),
    "ply_truncated_binary.ply": (ply("binary_little_endian")[:-10], 2, "ends early"),
    "ply_point_cloud.ply": (ply(faces=[]), 2, "no faces"),
    "ply_negative_index.ply": (ply(faces=CUBE_QUADS[:-1] + [(3, 0, 4, -7)]), 2, "negative or huge vertex index"),
    "ply_unknown_format.ply": (ply("binary_middle_endian"), 2, "unknown PLY format"),
    "float_collapse.stl": (binary([tuple(tuple(1e9 + c * 1e-3 for c in v) for v in t) for t in BOX]), 2, "float32 rounding"),
}

GOOD = {
    "binary_header_says_solid.stl": binary(BOX, header=b"solid but actually binary"),
    "binary_all_bytes_below_128.stl": binary([tuple(tuple(c * 2.0 + 0.25 for c in v) for v in t) for t in BOX], header=b"x" * 80),
    "ascii_bom_crlf_tabs.stl": b"\xef\xbb\xbf" + ascii(BOX, "My Part v2 (final)").replace("\n", "\r\n").replace(" ", "\t", 3).encode(),
    "ascii_upper_case.stl": ascii(BOX).upper().replace("NAN", "nan").encode(),
    "ascii_two_solids.stl": (ascii(BOX, "a") + ascii(shifted(BOX, (3, 0, 0)), "b")).encode(),
    "ascii_no_endsolid.stl": ascii(BOX).rsplit("endsolid", 1)[0].encode(),
    "minus_zero.stl": ascii(BOX).replace("vertex 0 0 0", "vertex -0.0 0 -0", 1).encode(),
    "inward_box.stl": binary([(t[0], t[2], t[1]) for t in BOX]),
    "flipped_facet.stl": binary(BOX[:5] + [(BOX[5][0], BOX[5][2], BOX[5][1])] + BOX[6:]),
    "shells_touching_at_a_vertex.stl": binary(BOX + shifted(BOX, (1, 1, 1))),
    "one_shell_inverted.stl": binary(BOX + [(t[0], t[2], t[1]) for t in shifted(BOX, (3, 0, 0))]),
    "hollow_box_all_inverted.stl": binary([(t[0], t[2], t[1]) for t in BOX] + [tuple(tuple(0.25 + 0.5 * c for c in v) for v in t) for t in BOX]),
    "nul_padding_after_endsolid.stl": ascii(BOX).encode() + b"\0" * 64,
    "zero_area_pair.stl": binary(BOX + [((2, 0, 0), (3, 0, 0), (4, 0, 0)), ((2, 0, 0), (4, 0, 0), (3, 0, 0))]),
    "cube_quads.off": off(),
    "cube_colour.off": off(header="COFF").replace(b"0 0 0\n", b"0 0 0 255 0 0 255\n"),
    "cube_slashes_negative.obj": b"# exported\nmtllib part.mtl\no part\n" + obj(faces=[]) + b"vn 0 0 1\nvt 0 0\n" +
        b"".join(b"f " + b" ".join(b"%d/1/1" % (i - 8) for i in q) + b"\n" for q in CUBE_QUADS),
    "cube_crlf.ply": ply().replace(b"\n", b"\r\n"),
    "cube_binary_big_endian.ply": ply("binary_big_endian"),
    "cube_binary_little_endian.ply": ply("binary_little_endian"),
    "far_from_origin.stl": ascii(shifted(BOX, (1e9, 1e9, 1e9)), fmt="%.17g").encode(),
}


def main():
    bad = os.path.join(HERE, "bad")
    good = os.path.join(HERE, "good")
    os.makedirs(bad, exist_ok=True)
    os.makedirs(good, exist_ok=True)
    lines = []
    for name, (content, code, text) in BAD.items():
        with open(os.path.join(bad, name), "wb") as f:
            f.write(content)
        lines.append(f"{name}|{code}|{text}")
    with open(os.path.join(bad, "expected.txt"), "w") as f:
        f.write("\n".join(lines) + "\n")
    for name, content in GOOD.items():
        with open(os.path.join(good, name), "wb") as f:
            f.write(content)


if __name__ == "__main__":
    main()
