#!/usr/bin/env python3
"""Prototype, not in the format: rotation tracks coded as three components instead of four.

Today a rotation track (kTrackQuaternions) codes all four quaternion components, each as a blockwise DCT over the
keys, and the decoder renormalises. A unit quaternion has three degrees of freedom: relative to the track's first
key, q' = q_0^-1 q has w' = cos(angle / 2) >= 0 while the bone turns less than 180 degrees from that key, so w'
could be derived (sqrt(1 - x'^2 - y'^2 - z'^2)) and only x', y', z' coded (plus q_0 once per track).

This estimates the gain before building it: for every rotation sampler of the file, sign-continuous as today, the
DCT of the whole track (one block) quantised with one fixed step, and the static zero-order entropy (bytes) of the
quantised coefficients of each component, absolute (today's four) and relative to key 0 (x', y', z' alone; w' and
the first key's cost not counted). Static entropy with one model per component overestimates the adaptive coder's
bytes, the same way for both; the ratio is what to read. Which tracks keep w' away from 0 (largest angle from key
0) is reported too: a track that turns by 180 degrees or more needs today's coding.

  usage: tests/bench/quaternion_prototype.py FILE.glb [STEP]     (needs python3-numpy; STEP default 0.001)
"""
import math
import os
import sys
from collections import Counter

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "spec"))
sys.path.insert(0, os.path.join(HERE, "..", "..", "extension_spec", "conformance"))
import gltf_io  # noqa: E402


def entropy_bytes(values):
    counts = np.array(list(Counter(np.asarray(values).ravel().tolist()).values()), dtype=float)
    p = counts / counts.sum()
    return float(-(counts * np.log2(p)).sum() / 8)


def dct_matrix(n):
    k = np.arange(n)[:, None]; l = np.arange(n)[None, :]
    m = np.cos(math.pi * (2 * l + 1) * k / (2 * n)) * math.sqrt(2.0 / n)
    m[0] /= math.sqrt(2.0)
    return m


def relative_to_first(q):
    """q_0^-1 q for every key (x, y, z, w order, as glTF stores quaternions)."""
    x0, y0, z0, w0 = -q[0, 0], -q[0, 1], -q[0, 2], q[0, 3]
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([w0 * x + x0 * w + y0 * z - z0 * y, w0 * y - x0 * z + y0 * w + z0 * x,
                     w0 * z + x0 * y - y0 * x + z0 * w, w0 * w - x0 * x - y0 * y - z0 * z], 1)


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    path = sys.argv[1]
    step = float(sys.argv[2]) if len(sys.argv) == 3 else 0.001
    doc = gltf_io.Gltf(path)
    absolute = np.zeros(4); relative = np.zeros(4)
    tracks = 0; keys = 0; largest = 0.0; over_180 = 0
    for animation in doc.json.get("animations", []):
        for channel in animation["channels"]:
            if channel["target"].get("path") != "rotation":
                continue
            sampler = animation["samplers"][channel["sampler"]]
            if sampler.get("interpolation", "LINEAR") == "CUBICSPLINE":
                continue
            q = np.array(doc.accessor_values(sampler["output"]), dtype=float).reshape(-1, 4)
            if len(q) < 2:
                continue
            for i in range(1, len(q)):  # sign-continuous, as the encoder makes them
                if np.dot(q[i], q[i - 1]) < 0:
                    q[i] = -q[i]
            r = relative_to_first(q)
            angle = 2 * math.degrees(math.acos(min(1.0, float(np.abs(r[:, 3]).min()))))
            largest = max(largest, angle)
            over_180 += int((r[:, 3] < 0).any())
            d = dct_matrix(len(q))
            absolute += [entropy_bytes(np.round((d @ q)[:, j] / step).astype(int)) for j in range(4)]
            relative += [entropy_bytes(np.round((d @ r)[:, j] / step).astype(int)) for j in range(4)]
            tracks += 1; keys += len(q)
    if not tracks:
        sys.exit("quaternion_prototype: %s has no LINEAR/STEP rotation sampler" % path)
    print("## %s: %d rotation tracks, %d keys, step %g\n" % (os.path.basename(path), tracks, keys, step))
    print("| coded | x | y | z | w | total | of today's |\n|---|---:|---:|---:|---:|---:|---:|")
    print("| today: q, 4 components | %d | %d | %d | %d | %d | 1.000 |" % (*absolute, absolute.sum()))
    print("| q_0^-1 q, 4 components | %d | %d | %d | %d | %d | %.3f |" %
          (*relative, relative.sum(), relative.sum() / absolute.sum()))
    print("| q_0^-1 q, x y z only (w derived) | %d | %d | %d | - | %d | %.3f |" %
          (*relative[:3], relative[:3].sum(), relative[:3].sum() / absolute.sum()))
    print("\nLargest angle of a key from its track's first key: %.1f degrees; tracks that turn past 180 degrees "
          "(w' < 0 somewhere): %d of %d." % (largest, over_180, tracks))


if __name__ == "__main__":
    main()
