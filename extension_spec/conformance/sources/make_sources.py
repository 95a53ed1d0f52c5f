#!/usr/bin/env python3
"""Writes the hand-made source glTFs of the conformance vectors (run once; the outputs are committed).

The vectors are built from the committed .gltf files, not from this script: its floats come from the platform's
libm (math.sin, math.cos), which may differ in the last bit elsewhere. Kept to show how the sources were made.

  morph_wave.gltf  a 10 x 10 grid (100 vertices) with POSITION, NORMAL, TANGENT and 24 morph targets of all three:
                   the left half turns as a rigid plate, the right half bends in a travelling wave (several
                   motions, so the affine clusters and both position and direction predictors are used); one
                   STEP weights animation shows the targets one after another (a vertex cache).
  morph_walk.gltf  an 8 x 8 grid (64 vertices), POSITION only, 20 morph targets: the two halves move rigidly by
                   independent random walks (a fixed linear congruential sequence), so each frame's affine map
                   is best predicted by the previous frame's (kAffineDelta) rather than extrapolated.
  morph_walk_quantized.gltf  morph_walk with its base POSITION as normalised SHORT (KHR_mesh_quantization).
  morph_pair.gltf  two walk meshes (6 x 6, 12 targets; 5 x 5, 8 targets) on two nodes, each with its weights
                   animation: a file with two compressed primitives and two animations.
  tracks.gltf      four nodes with a small static cube each and one animation whose samplers hit every
                   keyed-track coding: uniform, delta and raw key times; DCT translations, rotations and
                   CUBICSPLINE rotations; constant scales and a constant rotation that renormalising would change.
"""
import base64, json, math, os, struct, sys

def f32(x): return struct.unpack('<f', struct.pack('<f', x))[0]

class Builder:
    def __init__(self):
        self.data = bytearray(); self.views = []; self.accessors = []
    def add(self, floats_or_ints, ctype, gtype, count, minmax=False, target=None):
        while len(self.data) % 4: self.data.append(0)
        fmt = {5126: 'f', 5125: 'I', 5123: 'H'}[ctype]
        raw = struct.pack('<%d%s' % (len(floats_or_ints), fmt), *floats_or_ints)
        view = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(raw)}
        if target: view["target"] = target
        self.views.append(view); self.data += raw
        acc = {"bufferView": len(self.views) - 1, "componentType": ctype, "count": count, "type": gtype}
        if minmax:
            n = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[gtype]
            cols = [floats_or_ints[c::n] for c in range(n)]
            acc["min"] = [min(c) for c in cols]; acc["max"] = [max(c) for c in cols]
        self.accessors.append(acc)
        return len(self.accessors) - 1
    def document(self, **parts):
        doc = {"asset": {"version": "2.0", "generator": "extension_spec/conformance/sources/make_sources.py"}}
        doc.update(parts)
        doc["accessors"] = self.accessors; doc["bufferViews"] = self.views
        doc["buffers"] = [{"byteLength": len(self.data),
                           "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(self.data)).decode()}]
        return doc

def normalize(v):
    n = math.sqrt(sum(x * x for x in v)); return [x / n for x in v] if n > 0 else [0.0, 0.0, 1.0]
def cross(a, b): return [a[1]*b[2]-a[2]*b[1], a[2]*b[0]-a[0]*b[2], a[0]*b[1]-a[1]*b[0]]
def sub(a, b): return [a[i] - b[i] for i in range(3)]

def morph_wave():
    n = 10; frames = 25                                  # frame 0 is the base, 24 targets
    def shape(f):
        t = f / 24.0; pts = []
        for j in range(n):
            for i in range(n):
                x = i / (n - 1) - 0.5; y = j / (n - 1) - 0.5
                if x < 0:                                # rigid plate turning about the y axis at x = 0
                    a = 0.6 * math.sin(2 * math.pi * t)
                    pts.append([x * math.cos(a), y, -x * math.sin(a)])
                else:                                    # travelling wave
                    pts.append([x, y, 0.15 * x * math.sin(6.0 * x - 2 * math.pi * t + y)])
        return pts
    tris = []
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i; tris += [a, a + 1, a + n, a + 1, a + n + 1, a + n]
    def directions(pts):
        normals = [[0.0, 0.0, 0.0] for _ in pts]
        for k in range(0, len(tris), 3):
            a, b, c = tris[k:k + 3]; fn = cross(sub(pts[b], pts[a]), sub(pts[c], pts[a]))
            for v in (a, b, c): normals[v] = [normals[v][d] + fn[d] for d in range(3)]
        tangents = []
        for j in range(n):
            for i in range(n):
                l = j * n + max(i - 1, 0); r = j * n + min(i + 1, n - 1)
                tangents.append(normalize(sub(pts[r], pts[l])))
        return [normalize(v) for v in normals], tangents
    shapes = [shape(f) for f in range(frames)]
    dirs = [directions(p) for p in shapes]
    flat = lambda rows: [f32(x) for r in rows for x in r]
    b = Builder()
    pos = b.add(flat(shapes[0]), 5126, "VEC3", n * n, minmax=True, target=34962)
    nrm = b.add(flat(dirs[0][0]), 5126, "VEC3", n * n, target=34962)
    tan = b.add([f32(x) for t in dirs[0][1] for x in t + [1.0]], 5126, "VEC4", n * n, target=34962)
    idx = b.add(tris, 5123, "SCALAR", len(tris), target=34963)
    targets = []
    for f in range(1, frames):
        dp = [f32(f32(shapes[f][v][d]) - f32(shapes[0][v][d])) for v in range(n * n) for d in range(3)]
        dn = [f32(f32(dirs[f][0][v][d]) - f32(dirs[0][0][v][d])) for v in range(n * n) for d in range(3)]
        dt = [f32(f32(dirs[f][1][v][d]) - f32(dirs[0][1][v][d])) for v in range(n * n) for d in range(3)]
        targets.append({"POSITION": b.add(dp, 5126, "VEC3", n * n, minmax=True),
                        "NORMAL": b.add(dn, 5126, "VEC3", n * n), "TANGENT": b.add(dt, 5126, "VEC3", n * n)})
    T = frames - 1
    times = b.add([f32(k / 24.0) for k in range(T)], 5126, "SCALAR", T, minmax=True)
    weights = b.add([1.0 if t == k else 0.0 for k in range(T) for t in range(T)], 5126, "SCALAR", T * T)
    return b.document(
        scene=0, scenes=[{"nodes": [0]}], nodes=[{"mesh": 0, "name": "wave"}],
        meshes=[{"primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm, "TANGENT": tan}, "indices": idx,
                                 "targets": targets, "material": 0}], "weights": [0.0] * T}],
        materials=[{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0]}}],
        animations=[{"channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}],
                     "samplers": [{"input": times, "output": weights, "interpolation": "STEP"}]}])

def morph_walk(n=8, frames=21, first_seed=12345):
    seed = [first_seed]
    def rand():                                          # uniform in [-1, 1), a fixed LCG (no libm, no platform)
        seed[0] = (seed[0] * 1103515245 + 12345) % (1 << 31); return seed[0] / float(1 << 30) - 1.0
    base = [[i / (n - 1) - 0.5, j / (n - 1) - 0.5, 0.0] for j in range(n) for i in range(n)]
    state = [[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]   # per half: dx, dy, dz, angle about z
    shapes = [base]
    for f in range(1, frames):
        for h in state:
            for k in range(4): h[k] += 0.05 * rand()
        pts = []
        for x, y, z in base:
            dx, dy, dz, a = state[0 if x < 0 else 1]
            c, s_ = math.cos(a), math.sin(a)
            pts.append([c * x - s_ * y + dx, s_ * x + c * y + dy, z + dz])
        shapes.append(pts)
    tris = []
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i; tris += [a, a + 1, a + n, a + 1, a + n + 1, a + n]
    b = Builder()
    pos = b.add([f32(x) for p in base for x in p], 5126, "VEC3", n * n, minmax=True, target=34962)
    idx = b.add(tris, 5123, "SCALAR", len(tris), target=34963)
    targets = []
    for f in range(1, frames):
        d = [f32(f32(shapes[f][v][k]) - f32(base[v][k])) for v in range(n * n) for k in range(3)]
        targets.append({"POSITION": b.add(d, 5126, "VEC3", n * n, minmax=True)})
    T = frames - 1
    times = b.add([f32(k / 24.0) for k in range(T)], 5126, "SCALAR", T, minmax=True)
    weights = b.add([1.0 if t == k else 0.0 for k in range(T) for t in range(T)], 5126, "SCALAR", T * T)
    return b.document(
        scene=0, scenes=[{"nodes": [0]}], nodes=[{"mesh": 0, "name": "walk"}],
        meshes=[{"primitives": [{"attributes": {"POSITION": pos}, "indices": idx, "targets": targets}],
                 "weights": [0.0] * T}],
        animations=[{"channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}],
                     "samplers": [{"input": times, "output": weights, "interpolation": "STEP"}]}])

def merged(a, b):
    """One document with the scenes' nodes, meshes and animations of `a` and of `b` (b's indices shifted), one buffer."""
    import copy
    a = copy.deepcopy(a); b = copy.deepcopy(b)
    data = bytearray(base64.b64decode(a["buffers"][0]["uri"].split(",", 1)[1]))
    while len(data) % 4: data.append(0)
    shift_data = len(data); data += base64.b64decode(b["buffers"][0]["uri"].split(",", 1)[1])
    views, accessors, nodes, meshes = (len(a[k]) for k in ("bufferViews", "accessors", "nodes", "meshes"))
    materials = len(a.get("materials", []))
    for v in b["bufferViews"]: v["byteOffset"] = v.get("byteOffset", 0) + shift_data
    for acc in b["accessors"]: acc["bufferView"] += views
    for mesh in b["meshes"]:
        for prim in mesh["primitives"]:
            prim["attributes"] = {k: i + accessors for k, i in prim["attributes"].items()}
            prim["indices"] += accessors
            prim["targets"] = [{k: i + accessors for k, i in t.items()} for t in prim.get("targets", [])]
            if "material" in prim: prim["material"] += materials
    for node in b["nodes"]:
        if "mesh" in node: node["mesh"] += meshes
    for anim in b.get("animations", []):
        for sampler in anim["samplers"]: sampler["input"] += accessors; sampler["output"] += accessors
        for channel in anim["channels"]: channel["target"]["node"] += nodes
    for key in ("bufferViews", "accessors", "nodes", "meshes", "animations", "materials"):
        if key in a or key in b: a[key] = a.get(key, []) + b.get(key, [])
    a["scenes"][0]["nodes"] += [i + nodes for i in b["scenes"][0]["nodes"]]
    a["buffers"][0] = {"byteLength": len(data),
                       "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(data)).decode()}
    return a

def quantized(doc):
    """The document with its first primitive's POSITION as a normalised SHORT accessor (KHR_mesh_quantization),
    stride 8; the morph targets stay FLOAT."""
    import copy
    doc = copy.deepcopy(doc)
    data = bytearray(base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1]))
    index = doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
    acc = doc["accessors"][index]; view = doc["bufferViews"][acc["bufferView"]]
    values = struct.unpack_from("<%df" % (3 * acc["count"]), data, view["byteOffset"])
    q = [max(-32767, min(32767, round(v * 32767))) for v in values]
    raw = b"".join(struct.pack("<4h", q[3 * i], q[3 * i + 1], q[3 * i + 2], 0) for i in range(acc["count"]))
    while len(data) % 4: data.append(0)
    doc["bufferViews"].append({"buffer": 0, "byteOffset": len(data), "byteLength": len(raw), "byteStride": 8,
                               "target": 34962})
    data += raw
    acc.update(bufferView=len(doc["bufferViews"]) - 1, componentType=5122, normalized=True,
               min=[min(q[c::3]) for c in range(3)], max=[max(q[c::3]) for c in range(3)])
    doc["extensionsUsed"] = doc["extensionsRequired"] = ["KHR_mesh_quantization"]
    doc["buffers"][0] = {"byteLength": len(data),
                         "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(data)).decode()}
    return doc

def quat_axis_angle(axis, angle):
    axis = normalize(axis); s = math.sin(angle / 2)
    return [axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2)]

def tracks():
    b = Builder()
    cube_p = [f32(x * 0.1) for v in [(-1,-1,-1),(1,-1,-1),(1,1,-1),(-1,1,-1),(-1,-1,1),(1,-1,1),(1,1,1),(-1,1,1)] for x in v]
    cube_i = [0,2,1,0,3,2, 4,5,6,4,6,7, 0,1,5,0,5,4, 2,3,7,2,7,6, 1,2,6,1,6,5, 0,4,7,0,7,3]
    pos = b.add(cube_p, 5126, "VEC3", 8, minmax=True, target=34962)
    idx = b.add(cube_i, 5123, "SCALAR", 36, target=34963)
    samplers = []; channels = []
    def sampler(node, path, times, values, gtype, interp="LINEAR"):
        count = len(times)
        key = tuple(times)
        if key not in sampler.inputs: sampler.inputs[key] = b.add(times, 5126, "SCALAR", count, minmax=True)
        out = b.add(values, 5126, gtype, len(values) // {"VEC3": 3, "VEC4": 4}[gtype])
        samplers.append({"input": sampler.inputs[key], "output": out, "interpolation": interp})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": node, "path": path}})
    sampler.inputs = {}
    K = 60
    uniform = [f32(k / 30.0) for k in range(K)]                            # kTimesUniform
    jitter = [f32(k / 30.0 + 0.004 * math.sin(1.7 * k)) for k in range(K)]  # not uniform; small delta changes
    # An order-key difference that changes by more than 2^30 - 1 (0 -> the smallest subnormal -> 3.0): kTimesRaw.
    raw = [0.0, f32(1e-45), 3.0] + [f32(3.0 + k / 10.0) for k in range(1, K - 2)]
    # Node 0: DCT translation and DCT rotation on uniform times.
    sampler(0, "translation", uniform, [f32(x) for k in range(K) for x in
            (0.5 * math.sin(k / 9.0), 0.2 * k / K, 0.3 * math.cos(k / 7.0))], "VEC3")
    sampler(0, "rotation", uniform, [f32(x) for k in range(K) for x in quat_axis_angle((1, 2, 0.5), 2.5 * k / K)], "VEC4")
    # Node 1: constant scale on the jittered times, a DCT translation on them, and a constant rotation (2 rad about
    # z) whose binary32 components change when renormalised in binary32: a decoder must store them as they are.
    sampler(1, "scale", jitter, [f32(x) for k in range(K) for x in (1.0, 2.0, 0.5)], "VEC3")
    sampler(1, "translation", jitter, [f32(x) for k in range(K) for x in (1.0 + 0.1 * math.sin(k / 5.0), 0.0, 0.05 * k)], "VEC3")
    sampler(1, "rotation", jitter, [f32(x) for k in range(K) for x in (0.0, 0.0, math.sin(1.0), math.cos(1.0))], "VEC4")
    # Node 2: CUBICSPLINE rotation (in-tangent, value, out-tangent per key) on the raw times.
    cubic = []
    for k in range(K):
        q = quat_axis_angle((0, 1, 0), 1.5 * math.sin(k / 8.0)); tangent = [0.02 * math.cos(k / 8.0 + c) for c in range(4)]
        cubic += [f32(x) for x in tangent + q + tangent]
    sampler(2, "rotation", raw, cubic, "VEC4", "CUBICSPLINE")
    # Node 3: STEP translation on the raw times.
    sampler(3, "translation", raw, [f32(x) for k in range(K) for x in (0.0, 0.4 * math.sin(k / 4.0), -1.0)], "VEC3", "STEP")
    nodes = [{"mesh": 0, "name": "mover"}, {"mesh": 0, "name": "constant", "translation": [1, 0, 0]},
             {"mesh": 0, "name": "cubic", "translation": [0, 1, 0]}, {"mesh": 0, "name": "stepper", "translation": [0, 0, 1]}]
    return b.document(scene=0, scenes=[{"nodes": [0, 1, 2, 3]}], nodes=nodes,
                      meshes=[{"primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]}],
                      animations=[{"channels": channels, "samplers": samplers}])

def main():
    here = os.path.dirname(os.path.abspath(__file__))
    walk = morph_walk()
    for name, doc in (("morph_wave", morph_wave()), ("morph_walk", walk), ("morph_walk_quantized", quantized(walk)),
                      ("morph_pair", merged(morph_walk(6, 13, 777), morph_walk(5, 9, 4242))), ("tracks", tracks())):
        with open(os.path.join(here, name + ".gltf"), "w") as f:
            json.dump(doc, f, separators=(",", ":")); f.write("\n")

if __name__ == "__main__":
    main()
