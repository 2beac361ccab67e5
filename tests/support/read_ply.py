#!/usr/bin/env python3
"""An independent reader of clps' binary PLY meshes (struct only, no numpy): checks the file's
structure and prints one JSON line: vertex and face counts, colours, the z range, and the fraction
of faces whose vertex normals agree with the triangle's winding (counter-clockwise seen from +z)."""
import json
import struct
import sys

data = open(sys.argv[1], "rb").read()
end = data.index(b"end_header\n") + len(b"end_header\n")
lines = data[:end].decode("ascii").splitlines()
assert lines[0] == "ply" and lines[1] == "format binary_little_endian 1.0", lines[:2]
counts, props, element = {}, [], None
for line in lines:
    w = line.split()
    if w and w[0] == "element":
        element = w[1]
        counts[element] = int(w[2])
    elif w and w[0] == "property" and element == "vertex":
        props.append((w[2], {"float": "f", "uchar": "B"}[w[1]]))
    elif w and w[0] == "property" and element == "face":
        assert w[1:] == ["list", "uchar", "int", "vertex_indices"], w
vfmt = "<" + "".join(t for _, t in props)
names = [n for n, _ in props]
size = struct.calcsize(vfmt)
off, verts = end, []
for _ in range(counts["vertex"]):
    verts.append(dict(zip(names, struct.unpack_from(vfmt, data, off))))
    off += size
agree = 0
for _ in range(counts["face"]):
    (k,) = struct.unpack_from("<B", data, off)
    idx = struct.unpack_from("<%di" % k, data, off + 1)
    off += 1 + 4 * k
    assert k == 3 and all(0 <= i < len(verts) for i in idx), idx
    a, b, c = (verts[i] for i in idx)
    u = [b[q] - a[q] for q in "xyz"]
    v = [c[q] - a[q] for q in "xyz"]
    n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    agree += sum(n[i] * sum(p["n" + "xyz"[i]] for p in (a, b, c)) for i in range(3)) > 0
assert off == len(data), (off, len(data))
zs = [p["z"] for p in verts]
print(json.dumps({"vertices": len(verts), "faces": counts["face"], "colours": "red" in names,
                  "z_min": min(zs), "z_max": max(zs), "faces_agreeing": agree / max(1, counts["face"])}))
