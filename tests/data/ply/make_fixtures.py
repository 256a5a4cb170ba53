#!/usr/bin/env python3
"""Writes the PLY fixtures of tests/bad_input.rs with Python's standard library only (struct),
an encoder independent of lumiere's. Run from this directory: python3 make_fixtures.py"""
import struct

TETRA = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
FACES = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
COLOURS = [(255, 0, 0), (0, 255, 0), (0, 0, 255), (128, 128, 128)]


def header(fmt, nv, nf, vprops, fprop="property list uchar int vertex_indices", extra=""):
    lines = ["ply", f"format {fmt} 1.0", "comment written by make_fixtures.py (struct)",
             f"element vertex {nv}"] + vprops + [f"element face {nf}", fprop]
    return ("\n".join(lines) + "\n" + extra + "end_header\n").encode()


def binary(fmt, verts, faces, vfmt="fff", vprops=None, ffmt="B3i", fprop=None, nf=None):
    end = ">" if fmt == "binary_big_endian" else "<"
    vprops = vprops or ["property float x", "property float y", "property float z"]
    h = header(fmt, len(verts), len(faces) if nf is None else nf, vprops,
               fprop or "property list uchar int vertex_indices")
    body = b"".join(struct.pack(end + vfmt, *v) for v in verts)
    for f in faces:
        body += struct.pack(end + "B%di" % len(f), len(f), *f) if ffmt == "B3i" \
            else struct.pack(end + ffmt % len(f), len(f), *f)
    return h + body


def write(name, data):
    with open(name, "wb") as f:
        f.write(data)


# A valid big-endian file: double coordinates, uchar colours, ushort counts, uint indices.
verts = [v + c for v, c in zip(TETRA, COLOURS)]
write("tetra_be.ply", binary(
    "binary_big_endian", verts, FACES, vfmt="dddBBB",
    vprops=["property double x", "property double y", "property double z",
            "property uchar red", "property uchar green", "property uchar blue"],
    ffmt="H%dI", fprop="property list ushort uint vertex_indices"))

# A valid ASCII file, CR LF line ends, normals, one quad (the tetrahedron's base split by two
# triangles elsewhere), an unknown element with a list.
lines = ["ply", "format ascii 1.0", "comment written by make_fixtures.py",
         "element vertex 5", "property float x", "property float y", "property float z",
         "property float nx", "property float ny", "property float nz",
         "element face 3", "property list uchar int vertex_indices",
         "element note 1", "property list uchar uchar text", "end_header"]
pts = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0.5, 0.5, 1)]
for p in pts:
    lines.append("%g %g %g 0 0 1" % p)
lines += ["4 0 1 2 3", "3 0 1 4", "3 1 2 4", "3 104 105 33"]
write("quad_ascii.ply", ("\r\n".join(lines) + "\r\n").encode())

good = binary("binary_little_endian", TETRA, FACES)
write("truncated.ply", good[:-7])
write("lying_count.ply", binary("binary_little_endian", TETRA, FACES, nf=4000000000000))
write("index_out_of_range.ply", binary("binary_little_endian", TETRA, [(0, 1, 2), (1, 2, 4)]))
write("nan.ply", binary("binary_little_endian",
                        TETRA + [(float("nan"), 0.0, 0.0)], FACES + [(4, 1, 2)]))
write("two_vertex_face.ply", binary("binary_little_endian", TETRA, [(0, 1, 2), (1, 2)]))
write("bad_format.ply", b"ply\nformat binary_middle_endian 1.0\nelement vertex 0\nend_header\n")
write("no_z.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      b"element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      b"0 0\n1 0\n0 1\n3 0 1 2\n")

# Free text in the header without the "comment" keyword, as Blender 2.4x wrote it (third line),
# in an ASCII file with normals and s/t like Blender's and in a binary little-endian file.
BLENDER = "Created by Blender3D 247 - www.blender.org, source file: 'tetra.blend'"
lines = ["ply", "format ascii 1.0", BLENDER, "element vertex 4",
         "property float x", "property float y", "property float z",
         "property float nx", "property float ny", "property float nz",
         "property float s", "property float t",
         "element face 4", "property list uchar uint vertex_indices", "end_header"]
for (x, y, z) in TETRA:
    lines.append("%g %g %g 0 0 1 %g %g" % (x, y, z, x, y))
lines += ["3 %d %d %d" % f for f in FACES]
write("free_text_ascii.ply", ("\n".join(lines) + "\n").encode())
write("free_text_binary.ply", binary("binary_little_endian", TETRA, FACES).replace(
    b"comment written by make_fixtures.py (struct)\n",
    (BLENDER + "\nVCG exported this mesh\n").encode()))
