#!/usr/bin/env python3
"""What a loader of EXT_tdct_compression computes, written from extension_spec/EXT_tdct_compression/README.md
alone (sections Base values, Levels of detail, Filling the morph targets, Keyed animation tracks) on top of the
spec's reference decoder (reference_decoder.py). Standard library only; slow, for tests.

It cannot decode Draco: the base of a Draco-coded primitive is given by the caller (check_conformance.py takes it
from our decoder's output after checking it against the manifest, so the base stays pinned by its hash)."""
import os, sys

import reference_decoder as ref

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "extension_spec", "conformance"))
import gltf_io  # noqa: E402

f32 = ref.f32


def level_order(doc, prim, V):
    """The stream vertex order of a primitive: stream vertex s is base vertex order[s] (spec: Stream vertex order)."""
    ext = prim["extensions"][gltf_io.EXTENSION]
    stream = doc.view_bytes(ext["bufferView"])
    if not stream[7] & 0x02:
        return list(range(V))
    lod = ext["lod"]; L = len(lod["indices"])
    level = [L - 1] * V
    for l in range(L - 2, -1, -1):                      # the smallest l < L - 1 whose indices reference v
        for v in doc.accessor_values(lod["indices"][l], as_float=False):
            level[v] = l
    order = sorted(range(V), key=lambda v: (level[v], v))
    counts = [sum(1 for v in range(V) if level[v] <= l) for l in range(L)]
    if counts != lod["vertexCounts"]:
        raise ValueError("lod.vertexCounts differ from the counts the index accessors define")
    return order


def primitive_targets(doc, prim, bases, layers=None):
    """{("targets", t, name): floats} for a compressed primitive: the morph target values a loader fills.

    bases: {attribute name: base values as the accessor holds them (VEC3, or VEC4 for TANGENT), base order}."""
    ext = prim["extensions"][gltf_io.EXTENSION]
    stream = doc.view_bytes(ext["bufferView"])
    h = ref.parse(stream); V = h["V"]; F = h["F"]
    names = ext["channels"]
    width = {name: (4 if name == "TANGENT" else 3) for name in names}
    order = level_order(doc, prim, V)
    x0 = []                                              # per channel, x, y, z in stream vertex order
    for name in names:
        b = bases[name]; w = width[name]
        x0.append([b[order[s] * w + a] for s in range(V) for a in range(3)])
    # A prefix of J layers decodes min(J, L) of this stream (a file's streams can have different layer counts).
    _, frames = ref.decode(stream, x0, min(layers, h["L"]) if layers else None)
    out = {}
    for f in range(1, F):
        t = ext["frameTargets"][f - 1]
        for c, name in enumerate(names):
            value = frames[c][f]; delta = [0.0] * (3 * V)
            for s in range(V):
                for a in range(3):
                    delta[3 * order[s] + a] = f32(value[3 * s + a] - x0[c][3 * s + a])
            out[(t, name)] = delta
    return out, order


def single_level(doc, prim, level, base_values, targets, order):
    """The level-`level` primitive written alone (spec: A single level written out): every attribute and target
    holds stream vertices 0 .. n_l - 1 in stream order, and the level's indices are renumbered to them.

    base_values: {attribute: (components, floats in base order)}; targets: {(t, name): floats in base order}."""
    ext = prim["extensions"][gltf_io.EXTENSION]
    n = ext["lod"]["vertexCounts"][level]
    kept = {order[s]: s for s in range(n)}
    out = {}
    for name, (w, values) in base_values.items():
        out["attributes." + name] = [values[order[s] * w + a] for s in range(n) for a in range(w)]
    for (t, name), values in targets.items():
        out["targets[%d].%s" % (t, name)] = [values[order[s] * 3 + a] for s in range(n) for a in range(3)]
    out["indices"] = [kept[i] for i in doc.accessor_values(ext["lod"]["indices"][level], as_float=False)]
    return out


def animation_tracks(doc, anim):
    """{accessor index: floats} for an animation with the extension (spec: Keyed animation tracks, Loading)."""
    ext = anim["extensions"][gltf_io.EXTENSION]
    descriptors, tracks = ref.decode_tracks(doc.view_bytes(ext["bufferView"]))
    if len(tracks) != len(ext["accessors"]):
        raise ValueError("track_count differs from the length of accessors")
    out = {}
    for a, values in zip(ext["accessors"], tracks):
        acc = doc.json["accessors"][a]
        if len(values) != acc["count"] * gltf_io.COMPONENTS[acc["type"]]:
            raise ValueError("track of accessor %d decodes to another float count" % a)
        out[a] = values
    return descriptors, out
