#!/usr/bin/env python3
"""Animated normals (issue 11, item 4): what coding NORMAL targets costs against what they look like, and a
prototype (not in the stream) of deriving them in the decoder from the decoded positions instead.

For every primitive with non-zero NORMAL morph targets, each target shown alone (weight 1):
  coded, --normal-step S   the stream's NORMAL channel at quantiser step S: motion bytes and the angle between the
                           decoded and the original normal (mean and max over vertices and targets, degrees)
  derived                  the stream without a NORMAL channel (the input's NORMAL targets removed): the loader
                           would compute n_t = normalize(n_0 + N(x_t) - N(x_0)), N the area-weighted vertex normal of
                           the decoded positions (per vertex, or with vertices at the same position welded), so
                           authored base normals stay and only their change is derived
Outputs are written with --no-draco so that the decoded vertex order is the input's (no matching needed); the
motion bytes are the same kind of stream as with Draco.
  usage: tests/bench/normals_prototype.py GLTF_TDCT INPUT.gltf [--target-error PCT]
"""
import json
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile


def load(path):
    """(json, [buffer bytes]) of a .gltf with external buffers or a .glb."""
    data = open(path, "rb").read()
    if data[:4] == b"glTF":
        length = struct.unpack_from("<I", data, 12)[0]
        doc = json.loads(data[20:20 + length])
        rest = data[20 + length:]
        return doc, [rest[8:8 + struct.unpack_from("<I", rest, 0)[0]]] if rest else []
    doc = json.loads(data)
    folder = os.path.dirname(path)
    return doc, [open(os.path.join(folder, b["uri"]), "rb").read() for b in doc.get("buffers", [])]


def accessor(doc, buffers, index):
    a = doc["accessors"][index]
    n = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}[a["type"]]
    count = a["count"]
    if "bufferView" not in a:
        return [[0.0] * n for _ in range(count)]
    view = doc["bufferViews"][a["bufferView"]]
    fmt, size = {5126: ("f", 4), 5125: ("I", 4), 5123: ("H", 2), 5121: ("B", 1)}[a["componentType"]]
    stride = view.get("byteStride", n * size)
    base = view.get("byteOffset", 0) + a.get("byteOffset", 0)
    buf = buffers[view["buffer"]]
    return [list(struct.unpack_from("<%d%s" % (n, fmt), buf, base + i * stride)) for i in range(count)]


def normalize(v):
    length = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return [x / length for x in v] if length > 0 else [0.0, 0.0, 0.0]


def angle(a, b):
    a, b = normalize(a), normalize(b)
    return math.degrees(math.acos(max(-1.0, min(1.0, a[0] * b[0] + a[1] * b[1] + a[2] * b[2]))))


def vertex_normals(positions, triangles, weld):
    """Area-weighted vertex normals; with `weld`, vertices at the same position share theirs (smooth across seams
    and hard edges), else each vertex sums its own triangles (hard edges stay hard where the mesh splits them)."""
    key = [tuple(p) for p in positions] if weld else list(range(len(positions)))
    sums = {}
    for i0, i1, i2 in triangles:
        p0, p1, p2 = positions[i0], positions[i1], positions[i2]
        u = [p1[k] - p0[k] for k in range(3)]
        w = [p2[k] - p0[k] for k in range(3)]
        n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]]
        for i in (i0, i1, i2):
            s = sums.setdefault(key[i], [0.0, 0.0, 0.0])
            for k in range(3):
                s[k] += n[k]
    return [normalize(sums.get(key[i], [0.0, 0.0, 0.0])) for i in range(len(positions))]


def frames(doc, buffers, prim):
    """Base positions and normals, per-target position and normal deltas, and the triangles."""
    pos = accessor(doc, buffers, prim["attributes"]["POSITION"])
    nor = accessor(doc, buffers, prim["attributes"]["NORMAL"])
    targets = prim.get("targets", [])
    dp = [accessor(doc, buffers, t["POSITION"]) if "POSITION" in t else [[0.0] * 3] * len(pos) for t in targets]
    dn = [accessor(doc, buffers, t["NORMAL"]) if "NORMAL" in t else [[0.0] * 3] * len(pos) for t in targets]
    if "indices" in prim:
        flat = [i[0] for i in accessor(doc, buffers, prim["indices"])]
    else:
        flat = list(range(len(pos)))
    return pos, nor, dp, dn, [flat[i:i + 3] for i in range(0, len(flat) - 2, 3)]


def stats(errors):
    return (sum(errors) / len(errors), max(errors)) if errors else (0.0, 0.0)


def run(cli, args):
    result = subprocess.run([cli] + args, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit("%s failed: %s" % (" ".join(args), result.stderr))
    return result.stdout


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    cli, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    extra = sys.argv[3:]
    doc, buffers = load(source)
    work = tempfile.mkdtemp()
    try:
        animated = []
        for m, mesh in enumerate(doc.get("meshes", [])):
            for p, prim in enumerate(mesh["primitives"]):
                if "NORMAL" in prim["attributes"] and any(
                        "NORMAL" in t and any(any(x != 0 for x in v) for v in accessor(doc, buffers, t["NORMAL"]))
                        for t in prim.get("targets", [])):
                    animated.append((m, p))
        if not animated:
            print("%s: no animated normals" % source)
            return
        original = {(m, p): frames(doc, buffers, doc["meshes"][m]["primitives"][p]) for m, p in animated}

        def motion_bytes(report):
            j = json.loads(report)
            return sum(q["motion_bytes"] for q in j["primitives"]
                       if q.get("compressed") and (q["mesh"], q["primitive"]) in original)

        def decoded(out):
            plain = os.path.join(work, "plain.glb")
            run(cli, ["decompress", out, plain, "--quiet"])
            d, b = load(plain)
            return {(m, p): frames(d, b, d["meshes"][m]["primitives"][p]) for m, p in animated}

        print("| %s | motion bytes (primitives with animated normals) | normal angle mean / max (deg) |" %
              os.path.basename(source))
        print("|---|---|---|")
        for step in ["0.0078125", "0.015625", "0.03125", "0.0625"]:
            out = os.path.join(work, "coded.glb")
            report = run(cli, ["compress", source, out, "--no-draco", "--normal-step", step, "--json"] + extra)
            dec = decoded(out)
            errors = []
            for key, (pos, nor, dp, dn, tris) in original.items():
                _, dnor, _, ddn, _ = dec[key]
                for t in range(len(dn)):
                    for v in range(len(pos)):
                        o = [nor[v][k] + dn[t][v][k] for k in range(3)]
                        c = [dnor[v][k] + ddn[t][v][k] for k in range(3)]
                        errors.append(angle(o, c))
            mean, worst = stats(errors)
            print("| coded, --normal-step %s | %d | %.3f / %.2f |" % (step, motion_bytes(report), mean, worst))
        # The input without NORMAL targets (its buffers copied beside it, so relative URIs resolve).
        stripped = json.loads(json.dumps(doc))
        for m, p in animated:
            for t in stripped["meshes"][m]["primitives"][p].get("targets", []):
                t.pop("NORMAL", None)
        if source.endswith(".glb"):
            sys.exit("the prototype reads .gltf inputs (external buffers)")
        for b in doc.get("buffers", []):
            shutil.copy(os.path.join(os.path.dirname(source), b["uri"]), os.path.join(work, b["uri"]))
        stripped_path = os.path.join(work, "no_normal_targets.gltf")
        json.dump(stripped, open(stripped_path, "w"))
        out = os.path.join(work, "derived.glb")
        report = run(cli, ["compress", stripped_path, out, "--no-draco", "--json"] + extra)
        dec = decoded(out)
        for weld in (False, True):
            errors, errors_static = [], []
            for key, (pos, nor, dp, dn, tris) in original.items():
                dpos, dnor, ddp, _, dtris = dec[key]
                n0 = vertex_normals(dpos, dtris, weld)
                for t in range(len(dn)):
                    xt = [[dpos[v][k] + ddp[t][v][k] for k in range(3)] for v in range(len(dpos))]
                    nt = vertex_normals(xt, dtris, weld)
                    for v in range(len(pos)):
                        o = [nor[v][k] + dn[t][v][k] for k in range(3)]
                        derived = [dnor[v][k] + nt[v][k] - n0[v][k] for k in range(3)]
                        errors.append(angle(o, derived))
                        errors_static.append(angle(o, dnor[v]))
            mean, worst = stats(errors)
            print("| derived from decoded positions%s (no NORMAL channel) | %d | %.3f / %.2f |" %
                  (", welded" if weld else "", motion_bytes(report), mean, worst))
        mean, worst = stats(errors_static)
        print("| base normals only (NORMAL targets dropped) | %d | %.3f / %.2f |" % (motion_bytes(report), mean, worst))
    finally:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
