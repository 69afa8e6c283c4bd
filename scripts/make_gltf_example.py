#!/usr/bin/env python3
"""Writes scenes/gltf/crate.gltf, the "your own glTF model" example of the README: a small
Z-up asset as a modelling tool exports it without converting axes (Blender's own +Z up).

  mesh 'crate'  two primitives: a 1 x 1 x 0.6 box standing on z = 0 (material "Body") and a
                0.8 x 0.8 x 0.1 lid on top of it (material "Lid"); each face has its own
                vertices, outward normals and UVs over [0, 1]^2, so a relief covers every face
  materials     "Body": a rough red-brown dielectric; "Lid": a grey one
  camera        node 'eye': a perspective camera (yfov 0.7) at (2.2, -2.6, 1.7) in the
                asset's axes, looking at (0, 0, 0.35) with +Z up

Standard library only; run from anywhere:
  python3 scripts/make_gltf_example.py            # scenes/gltf/crate.gltf
  python3 scripts/make_gltf_example.py --out DIR
"""
import argparse
import base64
import json
import math
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def box(lo, hi):
    """24 vertices (4 per face, outward normals, UVs) and 12 triangles of an axis box."""
    positions, normals, uvs, indices = [], [], [], []
    for axis in range(3):
        for sign in (-1, 1):
            n = [0.0, 0.0, 0.0]
            n[axis] = float(sign)
            u_axis, v_axis = (axis + 1) % 3, (axis + 2) % 3  # u x v = +axis
            if sign < 0:
                u_axis, v_axis = v_axis, u_axis  # keep the winding counter-clockwise outside
            base = len(positions)
            for (a, b) in ((0, 0), (1, 0), (1, 1), (0, 1)):
                p = [0.0, 0.0, 0.0]
                p[axis] = hi[axis] if sign > 0 else lo[axis]
                p[u_axis] = hi[u_axis] if a else lo[u_axis]
                p[v_axis] = hi[v_axis] if b else lo[v_axis]
                positions.append(p)
                normals.append(n)
                uvs.append((float(a), 1.0 - float(b)))
            indices += [base, base + 1, base + 2, base, base + 2, base + 3]
    return positions, normals, uvs, indices


def look_at_quaternion(eye, target, up):
    """The rotation (x, y, z, w) turning a glTF camera (looking down -Z, +Y up) toward target."""
    def norm(v):
        length = math.sqrt(sum(c * c for c in v))
        return [c / length for c in v]

    def cross(a, b):
        return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]

    back = norm([e - t for e, t in zip(eye, target)])
    right = norm(cross(up, back))
    true_up = cross(back, right)
    m = [[right[0], true_up[0], back[0]], [right[1], true_up[1], back[1]],
         [right[2], true_up[2], back[2]]]
    w = math.sqrt(max(0.0, 1 + m[0][0] + m[1][1] + m[2][2])) / 2
    return [(m[2][1] - m[1][2]) / (4 * w), (m[0][2] - m[2][0]) / (4 * w),
            (m[1][0] - m[0][1]) / (4 * w), w]


def primitive_parts(positions, normals, uvs, indices):
    return [b"".join(struct.pack("<3f", *p) for p in positions),
            b"".join(struct.pack("<3f", *n) for n in normals),
            b"".join(struct.pack("<2f", *t) for t in uvs),
            b"".join(struct.pack("<H", k) for k in indices)]


def build(out):
    parts = [box((-0.5, -0.5, 0.0), (0.5, 0.5, 0.6)), box((-0.4, -0.4, 0.6), (0.4, 0.4, 0.7))]
    blob, views, accessors, primitives = b"", [], [], []
    for material, part in enumerate(parts):
        attributes = {}
        for name, data, kind, target in zip(
                ("POSITION", "NORMAL", "TEXCOORD_0", None), primitive_parts(*part),
                ("VEC3", "VEC3", "VEC2", "SCALAR"), (34962, 34962, 34962, 34963)):
            views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data),
                          "target": target})
            accessor = {"bufferView": len(views) - 1,
                        "componentType": 5126 if name else 5123,
                        "count": len(part[3]) if name is None else len(part[0]), "type": kind}
            if name == "POSITION":
                accessor["min"] = [min(p[k] for p in part[0]) for k in range(3)]
                accessor["max"] = [max(p[k] for p in part[0]) for k in range(3)]
            accessors.append(accessor)
            blob += data + b"\0" * (-len(data) % 4)
            if name:
                attributes[name] = len(accessors) - 1
        primitives.append({"attributes": attributes, "indices": len(accessors) - 1,
                           "material": material})
    eye = [2.2, -2.6, 1.7]
    doc = {
        "asset": {"version": "2.0", "generator": "relief scripts/make_gltf_example.py"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"name": "crate", "mesh": 0},
                  {"name": "eye", "camera": 0, "translation": eye,
                   "rotation": look_at_quaternion(eye, [0, 0, 0.35], [0, 0, 1])}],
        "cameras": [{"type": "perspective",
                     "perspective": {"yfov": 0.7, "znear": 0.05, "aspectRatio": 1.5}}],
        "meshes": [{"name": "crate", "primitives": primitives}],
        "materials": [
            {"name": "Body", "pbrMetallicRoughness": {
                "baseColorFactor": [0.55, 0.25, 0.15, 1], "metallicFactor": 0,
                "roughnessFactor": 0.7}},
            {"name": "Lid", "pbrMetallicRoughness": {
                "baseColorFactor": [0.5, 0.5, 0.5, 1], "metallicFactor": 0,
                "roughnessFactor": 0.5}}],
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64,"
                     + base64.b64encode(blob).decode()}],
        "bufferViews": views,
        "accessors": accessors,
    }
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "crate.gltf")
    with open(path + ".tmp", "w") as f:
        json.dump(doc, f, separators=(",", ":"))
        f.write("\n")
    os.replace(path + ".tmp", path)
    return path


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join(HERE, "..", "scenes", "gltf"))
    path = build(parser.parse_args().out)
    print(f"wrote {os.path.normpath(path)} ({os.path.getsize(path)} bytes)")


if __name__ == "__main__":
    main()
