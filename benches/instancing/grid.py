#!/usr/bin/env python3
"""Scene files for the instancing measurements of docs/instancing.md.

    grid.py MESH.obj COUNT OUT.toml [--flatten FLAT.obj | --flatten-f64 FLAT.obj]

writes OUT.toml: COUNT [[mesh.instance]] placements of MESH.obj (for instance the displaced
sphere of `lumiere gen`, radius about 1) on a grid of pitch 2.6 (40 x 25 for 1 000, 5 x 2 for
10), instance k turned by 11 k degrees about y and stretched in y by 0.80 + 0.02 (k mod 20); a
camera above the grid and one point light, both scaled with the grid's width.

With --flatten, also writes FLAT.obj, every placement's vertices transformed and merged into one
mesh, and FLAT.toml next to it: the same camera and light with `obj = FLAT.obj`. The vertices are
the world corners the renderer shades with: the placement's map composed in double precision and
rounded once to single precision (as `Transform::new` does), applied in single precision in
glam's order ((x_axis x + y_axis y) + z_axis z) + translation (numpy float32), written with 9
significant digits (exact for single precision). `--flatten-f64` applies the map in double
precision instead (each vertex rounded once). Only `v` and `f` lines of MESH.obj are read (no
normals, materials or texture coordinates).
"""

import math
import os
import sys

PITCH = 2.6


def grid_shape(count):
    """Columns and rows: 40 x 25 for 1 000, 5 x 2 for 10; near 8 : 5 otherwise."""
    cols = max(1, round(math.sqrt(count * 8 / 5)))
    while count % cols:
        cols += 1
    return cols, count // cols


def placements(count):
    cols, rows = grid_shape(count)
    out = []
    for k in range(count):
        i, j = divmod(k, rows)
        x = (i - (cols - 1) / 2) * PITCH
        z = (j - (rows - 1) / 2) * PITCH
        out.append(((x, 0.0, z), (11 * k) % 360, 0.80 + 0.02 * (k % 20)))
    return out, (cols - 1) / 2 * PITCH


def header(half):
    h = max(half, 3.0)
    intensity = 20000 * (h / 50.7) ** 2
    return (
        "[camera]\n"
        f"eye = [0, {0.9 * h:.3f}, {-1.5 * h:.3f}]\n"
        f"look_at = [0, 0, {0.1 * h:.3f}]\n"
        "fov = 50\n"
        "[[point_light]]\n"
        f"position = [{0.2 * h:.3f}, {1.6 * h:.3f}, {-0.8 * h:.3f}]\n"
        f"intensity = [{intensity:.3f}, {intensity:.3f}, {intensity:.3f}]\n"
    )


def write_scene(mesh, count, out):
    places, half = placements(count)
    with open(out, "w") as f:
        f.write(f"# {count} instances of {os.path.basename(mesh)} (benches/instancing/grid.py)\n")
        f.write(header(half))
        f.write(f"[[mesh]]\nfile = {os.path.abspath(mesh)!r}\n".replace("'", '"'))
        for (x, y, z), deg, sy in places:
            f.write(
                "[[mesh.instance]]\n"
                f"translate = [{x:.2f}, {y}, {z:.2f}]\n"
                f"rotate = {{ axis = [0, 1, 0], degrees = {deg} }}\n"
                f"scale = [1, {sy:.2f}, 1]\n"
            )


def write_flat(mesh, count, flat, f64=False):
    import numpy as np

    verts, faces = [], []
    with open(mesh) as f:
        for line in f:
            if line.startswith("v "):
                verts.append([float(c) for c in line.split()[1:4]])
            elif line.startswith("f "):
                faces.append([int(w.split("/")[0]) for w in line.split()[1:]])
    ty = np.float64 if f64 else np.float32
    v = np.array(verts, dtype=np.float32).astype(ty)
    places, half = placements(count)
    with open(flat, "w") as f:
        f.write(f"# {count} placements of {os.path.basename(mesh)} flattened by grid.py\n")
        for (tx, _, tz), deg, sy in places:
            # The values the scene file holds, as the renderer reads them (two decimals).
            tx, tz, sy = float(f"{tx:.2f}"), float(f"{tz:.2f}"), float(f"{sy:.2f}")
            c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
            # translate . rotate_y . scale(1, sy, 1): the columns of the linear part.
            x_axis = np.array([c, 0.0, -s], dtype=ty)
            y_axis = np.array([0.0, sy, 0.0], dtype=ty)
            z_axis = np.array([s, 0.0, c], dtype=ty)
            t = np.array([tx, 0.0, tz], dtype=ty)
            w = ((x_axis * v[:, 0:1] + y_axis * v[:, 1:2]) + z_axis * v[:, 2:3]) + t
            for p in w:
                f.write(f"v {float(p[0]):.9g} {float(p[1]):.9g} {float(p[2]):.9g}\n")
        n = len(verts)
        for k in range(count):
            for face in faces:
                f.write("f " + " ".join(str(i + k * n) for i in face) + "\n")
    toml = os.path.splitext(flat)[0] + ".toml"
    with open(toml, "w") as f:
        f.write(f"# {count} placements of {os.path.basename(mesh)}, flattened\n")
        f.write(f"obj = {os.path.abspath(flat)!r}\n".replace("'", '"'))
        f.write(header(half))


def main(argv):
    flags = ("--flatten", "--flatten-f64")
    if len(argv) not in (4, 6) or (len(argv) == 6 and argv[4] not in flags):
        sys.exit(__doc__)
    mesh, count, out = argv[1], int(argv[2]), argv[3]
    write_scene(mesh, count, out)
    if len(argv) == 6:
        write_flat(mesh, count, argv[5], f64=argv[4] == "--flatten-f64")


if __name__ == "__main__":
    main(sys.argv)
