#!/usr/bin/env python3
"""Largest rotation error (degrees) of B's animation channels against A's, at A's key times, for plain glTF files
(decode compressed ones first: `gltf-tdct decompress`, `node decode_gltf_transform.mjs`). Animations are matched
by name (else index), channels by target node name (else index) and path; B's sampler is evaluated at A's key
times (STEP, LINEAR with shortest-path nlerp, CUBICSPLINE value keys only when the times coincide), so a resampled
or re-keyed B is measured where A has keys. Quaternions are compared up to sign, after normalisation (the angle of
q_a^-1 q_b). Normalised accessors (KHR_mesh_quantization) are read as glTF specifies.
Usage: track_errors.py A B  -> prints JSON {"rotationMaxDegrees": x, "channels": n, "missing": m}"""
import json
import math
import struct
import sys

COMPONENT = {5120: ('b', 1, 127.0), 5121: ('B', 1, 255.0), 5122: ('h', 2, 32767.0), 5123: ('H', 2, 65535.0),
             5125: ('I', 4, None), 5126: ('f', 4, None)}
WIDTH = {'SCALAR': 1, 'VEC2': 2, 'VEC3': 3, 'VEC4': 4, 'MAT4': 16}


def load(path):
    data = open(path, 'rb').read()
    if data[:4] == b'glTF':
        length = struct.unpack_from('<I', data, 12)[0]
        doc = json.loads(data[20:20 + length])
        at = 20 + length
        chunk_length = struct.unpack_from('<I', data, at)[0]
        return doc, [data[at + 8:at + 8 + chunk_length]]
    doc = json.loads(data)
    import base64
    import os
    buffers = []
    for b in doc.get('buffers', []):
        uri = b['uri']
        if uri.startswith('data:'):
            buffers.append(base64.b64decode(uri.split(',', 1)[1]))
        else:
            buffers.append(open(os.path.join(os.path.dirname(path), uri), 'rb').read())
    return doc, buffers


def read_accessor(doc, buffers, index):
    a = doc['accessors'][index]
    fmt, size, scale = COMPONENT[a['componentType']]
    width = WIDTH[a['type']]
    count = a['count']
    values = [0.0] * (count * width)
    if 'bufferView' in a:
        view = doc['bufferViews'][a['bufferView']]
        data = buffers[view.get('buffer', 0)]
        base = view.get('byteOffset', 0) + a.get('byteOffset', 0)
        stride = view.get('byteStride', size * width)
        for i in range(count):
            for c in range(width):
                v = struct.unpack_from('<' + fmt, data, base + i * stride + c * size)[0]
                if a.get('normalized') and scale:
                    v = max(v / scale, -1.0)
                values[i * width + c] = float(v)
    if 'sparse' in a:
        raise SystemExit('sparse sampler accessors are not supported by this script')
    return [values[i * width:(i + 1) * width] for i in range(count)]


def nlerp(a, b, t):
    if sum(x * y for x, y in zip(a, b)) < 0:
        b = [-x for x in b]
    q = [x + (y - x) * t for x, y in zip(a, b)]
    n = math.sqrt(sum(x * x for x in q)) or 1.0
    return [x / n for x in q]


def sample(times, values, interpolation, t):
    if interpolation == 'CUBICSPLINE':
        values = values[1::3]
    if t <= times[0]:
        return values[0]
    if t >= times[-1]:
        return values[-1]
    lo, hi = 0, len(times) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if times[mid] <= t:
            lo = mid
        else:
            hi = mid
    if interpolation == 'STEP' or times[lo] == t:
        return values[lo]
    return nlerp(values[lo], values[hi], (t - times[lo]) / (times[hi] - times[lo]))


def angle(a, b):
    na = math.sqrt(sum(x * x for x in a)) or 1.0
    nb = math.sqrt(sum(x * x for x in b)) or 1.0
    d = abs(sum(x * y for x, y in zip(a, b))) / (na * nb)
    return math.degrees(2 * math.acos(min(1.0, d)))


def rotation_channels(doc, buffers):
    out = {}
    nodes = doc.get('nodes', [])
    for ai, anim in enumerate(doc.get('animations', [])):
        for channel in anim['channels']:
            target = channel['target']
            if target.get('path') != 'rotation' or 'node' not in target:
                continue
            sampler = anim['samplers'][channel['sampler']]
            node = nodes[target['node']]
            key = (anim.get('name') or str(ai), node.get('name') or str(target['node']))
            times = [v[0] for v in read_accessor(doc, buffers, sampler['input'])]
            out[key] = (times, read_accessor(doc, buffers, sampler['output']), sampler.get('interpolation', 'LINEAR'))
    return out


def main():
    a_doc, a_buf = load(sys.argv[1])
    b_doc, b_buf = load(sys.argv[2])
    a, b = rotation_channels(a_doc, a_buf), rotation_channels(b_doc, b_buf)
    worst, missing = 0.0, 0
    for key, (times, values, interpolation) in a.items():
        if key not in b:
            missing += 1
            continue
        bt, bv, bi = b[key]
        originals = values[1::3] if interpolation == 'CUBICSPLINE' else values
        for t, q in zip(times, originals):
            worst = max(worst, angle(q, sample(bt, bv, bi, t)))
    print(json.dumps({'rotationMaxDegrees': worst, 'channels': len(a), 'missing': missing}))


main()
