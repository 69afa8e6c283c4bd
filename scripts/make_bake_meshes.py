#!/usr/bin/env python3
"""Writes the two glTF models of the `relief bake` example (scenes/bake/).

  low.gltf    a UV sphere of radius 1, 24 segments x 12 rings (528 triangles), with normals
              and UVs (u around from +Z toward +X, v from the north pole down: the seam at
              u = 0/1 is a real UV seam); no tangents (relief generates them, as glTF asks).
  high.gltf   the same sphere finely tessellated (--high-segments, default 160 x 80 = 25,600
              triangles) and pushed out along its normal by rivets: smooth round caps,
              r = 1 + A * sum_k exp(-(1 - d.c_k) / w) over 24 points c_k spread evenly over
              the sphere, A = 0.08, w = 0.01 (caps about 0.3 wide). Heights depend only on the
              direction, not on UVs, so HIGH itself has no seam. Normals from the mesh
              (area-weighted, welded across the seam), UVs as LOW's.

Standard library only; run from anywhere:
  python3 scripts/make_bake_meshes.py                        # scenes/bake/{low,high}.gltf
  python3 scripts/make_bake_meshes.py --high-segments 320 --out /tmp/bake   # 102,400 triangles
"""
import argparse
import base64
import json
import math
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
AMPLITUDE, WIDTH, RIVETS = 0.08, 0.01, 24


def rivet_centres(n):
    """n points spread evenly over the unit sphere (Fibonacci lattice)."""
    golden = math.pi * (3 - math.sqrt(5))
    out = []
    for k in range(n):
        y = 1 - 2 * (k + 0.5) / n
        r = math.sqrt(1 - y * y)
        out.append((r * math.cos(golden * k), y, r * math.sin(golden * k)))
    return out


def uv_sphere(segments, rings, radius_of):
    """Vertices on rings j = 0..rings (poles included), segments + 1 per ring (seam split)."""
    positions, uvs, dirs = [], [], []
    for j in range(rings + 1):
        theta = math.pi * j / rings
        for i in range(segments + 1):
            phi = 2 * math.pi * i / segments
            d = (math.sin(theta) * math.sin(phi), math.cos(theta), math.sin(theta) * math.cos(phi))
            r = radius_of(d)
            positions.append(tuple(r * c for c in d))
            dirs.append(d)
            uvs.append((i / segments, j / rings))
    indices = []
    for j in range(rings):
        for i in range(segments):
            a = j * (segments + 1) + i
            b, c, e = a + 1, a + segments + 1, a + segments + 2
            # Counter-clockwise seen from outside; skip the degenerate halves at the poles.
            if j != 0:
                indices += [a, c, b]
            if j != rings - 1:
                indices += [b, c, e]
    return positions, uvs, dirs, indices


def smooth_normals(positions, indices):
    acc = [[0.0, 0.0, 0.0] for _ in positions]
    for t in range(0, len(indices), 3):
        ia, ib, ic = indices[t:t + 3]
        a, b, c = positions[ia], positions[ib], positions[ic]
        u = [b[k] - a[k] for k in range(3)]
        v = [c[k] - a[k] for k in range(3)]
        n = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
        for i in (ia, ib, ic):
            for k in range(3):
                acc[i][k] += n[k]
    # Vertices split at the seam and the poles share a position: weld their normals.
    by_position = {}
    for i, p in enumerate(positions):
        key = tuple(round(c, 6) for c in p)
        by_position.setdefault(key, []).append(i)
    out = [None] * len(positions)
    for group in by_position.values():
        s = [sum(acc[i][k] for i in group) for k in range(3)]
        length = math.sqrt(sum(c * c for c in s)) or 1.0
        for i in group:
            out[i] = tuple(c / length for c in s)
    return out


def write_gltf(path, positions, normals, uvs, indices, generator):
    count = len(positions)
    wide = count > 65535
    parts = [b"".join(struct.pack("<3f", *p) for p in positions),
             b"".join(struct.pack("<3f", *n) for n in normals)]
    if uvs:
        parts.append(b"".join(struct.pack("<2f", *t) for t in uvs))
    index_bytes = b"".join(struct.pack("<I" if wide else "<H", k) for k in indices)
    parts.append(index_bytes + b"\0" * (-len(index_bytes) % 4))
    views, accessors, offset = [], [], 0
    kinds = [("VEC3", 12), ("VEC3", 12)] + ([("VEC2", 8)] if uvs else [])
    for n, (kind, size) in enumerate(kinds):
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": size * count,
                      "target": 34962})
        acc = {"bufferView": n, "componentType": 5126, "count": count, "type": kind}
        if n == 0:
            acc["min"] = [min(p[k] for p in positions) for k in range(3)]
            acc["max"] = [max(p[k] for p in positions) for k in range(3)]
        accessors.append(acc)
        offset += size * count
    views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(index_bytes),
                  "target": 34963})
    accessors.append({"bufferView": len(views) - 1, "componentType": 5125 if wide else 5123,
                      "count": len(indices), "type": "SCALAR"})
    attributes = {"POSITION": 0, "NORMAL": 1}
    if uvs:
        attributes["TEXCOORD_0"] = 2
    blob = b"".join(parts)
    doc = {
        "asset": {"version": "2.0", "generator": generator},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": attributes, "indices": len(accessors) - 1}]}],
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64,"
                     + base64.b64encode(blob).decode()}],
        "bufferViews": views,
        "accessors": accessors,
    }
    with open(path + ".tmp", "w") as f:
        json.dump(doc, f, separators=(",", ":"))
        f.write("\n")
    os.replace(path + ".tmp", path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=os.path.join(HERE, "..", "scenes", "bake"))
    parser.add_argument("--high-segments", type=int, default=160)
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    generator = "relief scripts/make_bake_meshes.py"

    positions, uvs, dirs, indices = uv_sphere(24, 12, lambda d: 1.0)
    write_gltf(os.path.join(args.out, "low.gltf"), positions, dirs, uvs, indices, generator)

    centres = rivet_centres(RIVETS)

    def rivets(d):
        return 1.0 + AMPLITUDE * sum(
            math.exp(-(1 - (d[0] * c[0] + d[1] * c[1] + d[2] * c[2])) / WIDTH) for c in centres)

    s = args.high_segments
    positions, high_uvs, _, indices = uv_sphere(s, s // 2, rivets)
    normals = smooth_normals(positions, indices)
    write_gltf(os.path.join(args.out, "high.gltf"), positions, normals, high_uvs, indices, generator)
    print(f"low: {24 * 12 * 2 - 48} triangles, high: {len(indices) // 3} triangles -> {args.out}")


if __name__ == "__main__":
    main()
