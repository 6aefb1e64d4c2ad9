#!/usr/bin/env python3
"""Writes a skinned tube as a .glb, the skinning benchmark's load: RINGS x SEGMENTS
vertices along +Y (height 2, radius 0.2), a chain of JOINTS joints, each vertex weighed
between the two joints nearest to it (linear in height), and one 1 s animation that
bends every joint 30 degrees about Z. The default, 400 x 256, is 102,400 vertices.

    python3 bench/skinned_tube.py OUT.glb [RINGS SEGMENTS JOINTS]

Only the standard library: it runs on the GPU machine as well as here.
"""
import json
import math
import struct
import sys


def main():
    out = sys.argv[1]
    rings, segments, joints = (int(a) for a in (sys.argv[2:5] if len(sys.argv) >= 5 else (400, 256, 16)))
    height, radius = 2.0, 0.2
    pos, nrm, jnt, wgt = bytearray(), bytearray(), bytearray(), bytearray()
    step = height / (joints - 1)
    for r in range(rings):
        y = height * r / (rings - 1)
        # Between joint k (at k*step) and k+1.
        k = min(int(y / step), joints - 2)
        t = (y - k * step) / step
        for s in range(segments):
            a = 2.0 * math.pi * s / segments
            x, z = math.cos(a), math.sin(a)
            pos += struct.pack("<3f", radius * x, y, radius * z)
            nrm += struct.pack("<3f", x, 0.0, z)
            jnt += struct.pack("<4H", k, k + 1, 0, 0)
            wgt += struct.pack("<4f", 1.0 - t, t, 0.0, 0.0)
    idx = bytearray()
    for r in range(rings - 1):
        for s in range(segments):
            a, b = r * segments + s, r * segments + (s + 1) % segments
            c, d = a + segments, b + segments
            idx += struct.pack("<6I", a, c, b, b, c, d)
    # Joint j sits at height j*step; its inverse bind matrix undoes that translation.
    ibm = bytearray()
    for j in range(joints):
        ibm += struct.pack("<16f", 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -j * step, 0, 1)
    half = math.radians(30.0) / 2.0
    times = struct.pack("<2f", 0.0, 1.0)
    rots = struct.pack("<8f", 0, 0, 0, 1, 0, 0, math.sin(half), math.cos(half))
    chunks = [pos, nrm, jnt, wgt, idx, ibm, times, rots]
    blob, views = bytearray(), []
    for c in chunks:
        while len(blob) % 4:
            blob.append(0)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(c)})
        blob += c
    n = rings * segments
    lo = [-radius, 0.0, -radius]
    hi = [radius, height, radius]
    accessors = [
        {"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": lo, "max": hi},
        {"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"},
        {"bufferView": 2, "componentType": 5123, "count": n, "type": "VEC4"},
        {"bufferView": 3, "componentType": 5126, "count": n, "type": "VEC4"},
        {"bufferView": 4, "componentType": 5125, "count": len(idx) // 4, "type": "SCALAR"},
        {"bufferView": 5, "componentType": 5126, "count": joints, "type": "MAT4"},
        {"bufferView": 6, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0.0], "max": [1.0]},
        {"bufferView": 7, "componentType": 5126, "count": 2, "type": "VEC4"},
    ]
    # Node 0: the mesh; nodes 1..: the joint chain, each a child of the one below.
    nodes = [{"mesh": 0, "skin": 0}]
    for j in range(joints):
        node = {"translation": [0.0, 0.0 if j == 0 else step, 0.0]}
        if j + 1 < joints:
            node["children"] = [j + 2]
        nodes.append(node)
    samplers = [{"input": 6, "output": 7, "interpolation": "LINEAR"}]
    channels = [{"sampler": 0, "target": {"node": 1 + j, "path": "rotation"}} for j in range(joints)]
    doc = {
        "asset": {"version": "2.0", "generator": "kagami bench/skinned_tube.py"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": nodes,
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "JOINTS_0": 2, "WEIGHTS_0": 3}, "indices": 4}]}],
        "skins": [{"joints": list(range(1, joints + 1)), "inverseBindMatrices": 5, "skeleton": 1}],
        "animations": [{"name": "bend", "samplers": samplers, "channels": channels}],
        "buffers": [{"byteLength": len(blob)}],
        "bufferViews": views,
        "accessors": accessors,
    }
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    blob += b"\0" * (-len(blob) % 4)
    total = 12 + 8 + len(text) + 8 + len(blob)
    with open(out, "wb") as f:
        f.write(struct.pack("<4sII", b"glTF", 2, total))
        f.write(struct.pack("<I4s", len(text), b"JSON") + text)
        f.write(struct.pack("<I4s", len(blob), b"BIN\0") + blob)
    print(f"{out}: {n} vertices, {len(idx) // 12} triangles, {joints} joints")


if __name__ == "__main__":
    main()
