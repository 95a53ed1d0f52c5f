#!/usr/bin/env python3
"""Issue 11's three untried rate-distortion directions, measured on what a stream codes before any of them is built
(prototypes: none of this is in the format). On a vertex cache (every shown frame is one morph target at weight 1,
as in ../shared/corpus/classic/), the default stream is decoded by the spec's reference decoder, and
  1. coefficients: the residual DCT coefficients q (all bands, zeros included, so the end-of-block counts are part
     of it) coded without prediction, with today's prediction from the previous vertex in stream order, and from the
     mean of the vertex's mesh neighbours that come earlier in stream order; and q under today's contexts (previous
     band, previous vertex) against a context from those neighbours' magnitudes (and the vertex's earlier axes);
  2. affine maps: today's predictors (previous frame, linear extrapolation) against also subtracting the same
     frame's prediction residual of the most alike earlier cluster (its index sent per cluster), and an ideal
     third-order linear predictor fitted per coefficient track (its coefficients not counted);
  3. transform: the residual trajectories (original - affine prediction) under today's block DCT against a temporal
     KLT (the PCA of the whole sequence's trajectories, its basis quantised per component so that its error weighs
     about as much as the coefficients', each basis column coded as differences, lstsq coefficients for the
     quantised basis), at equal quantiser step, then compared at equal squared error.
Sizes are static zero-order entropies (bytes) of the coded integers, one model per band class (as the coder's
contexts) unless a row says otherwise. They estimate relative changes: the adaptive coder of the real stream is
calibrated in the first table (stream parts from `compress --json`).

The stream is written with --no-draco so that its vertex order is the input's and the originals line up with it,
--transform dct so that its rows are DCT bands, and --keep-frames so that its frames are the input's targets
(the order Draco chooses gives a stream within 1.5 % of this one on Cow).

  usage: tests/bench/rd_prototypes.py GLTF_TDCT INPUT.glb     (needs python3-numpy; takes about a minute on Cow)
"""
import json
import math
import os
import subprocess
import sys
import tempfile
from collections import Counter

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "spec"))
sys.path.insert(0, os.path.join(HERE, "..", "..", "extension_spec", "conformance"))
import gltf_io  # noqa: E402
import reference_decoder as ref  # noqa: E402


def entropy_bytes(values):
    """Static zero-order entropy of a sequence of integers, in bytes."""
    counts = np.array(list(Counter(np.asarray(values).ravel().tolist()).values()), dtype=float)
    if counts.size == 0:
        return 0.0
    p = counts / counts.sum()
    return float(-(counts * np.log2(p)).sum() / 8)


def conditional_bytes(values, contexts):
    """Static entropy of values given a context per value, in bytes."""
    values = np.asarray(values).ravel(); contexts = np.asarray(contexts).ravel()
    total = 0.0
    for c in np.unique(contexts):
        total += entropy_bytes(values[contexts == c])
    return total


class AdaptiveCost:
    """The coded size of today's coefficient syntax (spec: end of block, then bands; code_band in tdct_syntax.h)
    without coefficient prediction, from the adaptive binary models' probabilities: -log2 p per decision, direct
    bits at 1 bit, fresh models per block. What today's entropy coder would spend on other coefficients."""

    def __init__(self):
        self.bits = 0.0

    def decision(self, models, k, b):
        p = models[k]
        self.bits -= math.log2((4096 - p) / 4096 if b else p / 4096)
        models[k] = p - (p >> 5) if b else p + ((4096 - p) >> 5)

    def uint(self, prefix, value):
        v1 = value + 1; n = v1.bit_length() - 1
        for length in range(min(n, 30) + 1):
            if length == 30:
                break
            self.decision(prefix, length, 1 if length < n else 0)
        self.bits += n

    def block(self, rows):
        """rows: bands x 3V integers of one block."""
        rows = [list(map(int, r)) for r in rows]
        n, width = len(rows), len(rows[0])
        eob = [0] * width
        for band in range(n):
            for i, x in enumerate(rows[band]):
                if x:
                    eob[i] = band + 1
        counts = [[2048] * 31 for _ in range(8)]
        for i in range(width):
            self.uint(counts[min(7, eob[i - 3].bit_length()) if i >= 3 else 0], eob[i])
        sig = [[2048] * 9 for _ in range(8)]; sign = [2048] * 8
        g1 = [[2048] * 9 for _ in range(8)]; g2 = [[2048] * 9 for _ in range(8)]
        rest = [[2048] * 31 for _ in range(8)]
        small = lambda x: 2 if abs(x) >= 2 else (1 if x else 0)
        for band in range(n):
            bc = 0 if band == 0 else min(7, band.bit_length())
            row = rows[band]; previous = rows[band - 1] if band else None
            for i in range(width):
                if eob[i] <= band:
                    continue
                ctx = (3 * small(previous[i]) if previous else 0) + (small(row[i - 3]) if i >= 3 else 0)
                x = row[i]
                if band + 1 != eob[i]:
                    self.decision(sig[bc], ctx, 1 if x else 0)
                if not x:
                    continue
                self.decision(sign, bc, 1 if x < 0 else 0)
                m = abs(x)
                self.decision(g1[bc], ctx, 1 if m > 1 else 0)
                if m > 1:
                    self.decision(g2[bc], ctx, 1 if m > 2 else 0)
                    if m > 2:
                        self.uint(rest[bc], m - 3)
        return self

    def bytes(self):
        return self.bits / 8


def band_classes(T, N):
    """The coder's band class (spec: band_class) of each of the T coefficient rows of blocks of N frames."""
    band = np.arange(T) % N
    return np.array([0 if b == 0 else min(7, int(b).bit_length()) for b in band])


def dct_matrix(n):
    """Orthonormal DCT-II, rows = bands (the spec's basis)."""
    k = np.arange(n)[:, None]; l = np.arange(n)[None, :]
    m = np.cos(math.pi * (2 * l + 1) * k / (2 * n)) * math.sqrt(2.0 / n)
    m[0] /= math.sqrt(2.0)
    return m


def quantise(x, step, rounding):
    return np.sign(x) * np.floor(np.abs(x) / step + rounding)


def block_dct_cost(residual, step, N, rounding):
    """The residual rows (frames x 3V) under the block DCT of N frames, quantised with `step` and `rounding`:
    today's coefficient syntax's bytes (`AdaptiveCost`) and the coefficient error, rows x 3V (the blocks are
    orthonormal, so it is the error in time too)."""
    T = len(residual)
    c = np.zeros_like(residual)
    for b in range(0, T, N):
        n = min(N, T - b)
        c[b:b + n] = dct_matrix(n) @ residual[b:b + n]
    q = quantise(c, step, rounding)
    cost = AdaptiveCost()
    for b in range(0, T, N):
        cost.block(q[b:b + min(N, T - b)])
    return cost.bytes(), c - q * step


def load_vertex_cache(tool, path, work):
    """The default stream of `path` (one POSITION channel; see the module's docstring for the flags), decoded by the
    reference decoder with its inner state, the input's frames and triangles, the `compress --json` primitive and
    the stream's stored quality."""
    out = os.path.join(work, "out.glb")
    report = json.loads(subprocess.run([tool, "compress", path, out, "--no-draco", "--transform", "dct",
                                        "--keep-frames", "--json"], check=True,
                                       capture_output=True, text=True).stdout)
    doc = gltf_io.Gltf(out); source = gltf_io.Gltf(path)
    for m, mesh in enumerate(doc.json["meshes"]):
        for p, prim in enumerate(mesh["primitives"]):
            ext = prim.get("extensions", {}).get(gltf_io.EXTENSION)
            if ext is None:
                continue
            stream = doc.view_bytes(ext["bufferView"])
            state = {}
            h, _ = ref.decode(stream, None, inspect=state)
            original = source.json["meshes"][m]["primitives"][p]
            base = np.array(source.accessor_values(original["attributes"]["POSITION"])).reshape(-1, 3)
            frames = [base]
            for t in ext["frameTargets"]:
                frames.append(base + np.array(source.accessor_values(original["targets"][t]["POSITION"])).reshape(-1, 3))
            triangles = np.array(source.accessor_values(original["indices"], as_float=False)).reshape(-1, 3)
            parts = next(q for q in report["primitives"] if q.get("mesh") == m and q.get("primitive") == p)
            return h, state, np.stack(frames), triangles, parts, ext["quality"]
    sys.exit("rd_prototypes: %s has no compressed primitive" % path)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    tool, path = sys.argv[1], sys.argv[2]
    with tempfile.TemporaryDirectory() as work:
        h, state, frames, triangles, parts, quality = load_vertex_cache(tool, path, work)
    V, F, N, K = h["V"], h["F"], h["N"], h["K"]
    T = F - 1; W = 3 * V
    if h["ch"][0]["pred"] != 0 or h["C"] != 1:
        sys.exit("rd_prototypes: expects one POSITION channel with affine prediction")
    step = h["ch"][0]["step"]
    rows = np.zeros((T, W))
    for (ch, b, band), row in state["rows"].items():
        if ch == 0:
            rows[b * N + band] = row
    q = rows.astype(np.int64).reshape(T, V, 3)
    labels = np.array(state["labels"])
    maps = np.array([[state["maps"][k, g] for g in range(T)] for k in range(K)], dtype=np.int64)  # K x T x 12

    # Affine prediction (float64; the stream's is float32) and the residual trajectories it leaves.
    affine_step = 0.5 ** h["A"]; center = np.array(h["center"])
    linear = maps[:, :, [0, 1, 2, 4, 5, 6, 8, 9, 10]].reshape(K, T, 3, 3) * affine_step
    offset = center + maps[:, :, [3, 7, 11]] * (h["scale"] * affine_step)
    x0 = frames[0] - center
    prediction = np.einsum("vtij,vj->tvi", linear[labels], x0) + offset[labels].transpose(1, 0, 2)
    residual = (frames[1:] - prediction).reshape(T, W)
    # Self-check: the stream's own reconstruction from these values must have the stream's stored rmse.
    spectra = rows * step; decoded_residual = np.zeros_like(residual)
    for s in range(0, T, N):
        n = min(N, T - s)
        decoded_residual[s:s + n] = dct_matrix(n).T @ spectra[s:s + n]
    err = (decoded_residual - residual).reshape(T, V, 3)
    rmse = float(np.sqrt((err ** 2).sum(axis=2).mean(axis=1)).mean())  # world units, as the stored quality
    if not 0.67 < rmse / quality["rmse"] < 1.5:
        sys.exit("rd_prototypes: the frames do not line up with the stream (rmse %.4g against the stored %.4g): "
                 "is every shown frame one morph target at weight 1?" % (rmse, quality["rmse"]))

    print("## %s: V = %d, F = %d, K = %d, block %d, step %.4g, affine bits %d\n" %
          (os.path.basename(path), V, F, K, N, step, h["A"] + 2))
    mp = parts["motion_parts"]
    print("Stream (--no-draco --transform dct, `compress --json`): %d B = affine maps %d + labels %d + end of block %d + "
          "coefficients %d + header %d; rmse %.4g %% (recomputed here: %.4g %%).\n" %
          (parts["motion_bytes"], mp["affine_maps"], mp["labels"], mp["end_of_block"], mp["coefficients"],
           mp["header"], 100 * quality["rmse"] / quality["bboxDiagonal"], 100 * rmse / quality["bboxDiagonal"]))

    # 1. Coefficients.
    classes = band_classes(T, N)

    def by_class(values):
        return sum(entropy_bytes(np.clip(values[classes == c], -64, 64)) for c in np.unique(classes))

    neighbours = [[] for _ in range(V)]
    for a, b, c in triangles:
        for x, y in ((a, b), (b, c), (c, a)):
            neighbours[x].append(y); neighbours[y].append(x)
    earlier = [sorted({w for w in neighbours[v] if w < v}) for v in range(V)]
    previous = np.zeros_like(q); previous[:, 1:] = q[:, :-1]
    mean = previous.copy(); magnitude = np.zeros_like(q)
    for v in range(V):
        if earlier[v]:
            mean[:, v] = np.round(q[:, earlier[v]].mean(axis=1))
            magnitude[:, v] = np.abs(q[:, earlier[v]]).sum(axis=1)
    simulated = AdaptiveCost()
    for b in range(0, T, N):
        simulated.block(rows[b:b + min(N, T - b)])
    print("Today's coder on the stream's coefficients without prediction (fresh models per block, `AdaptiveCost`): "
          "%d B; the stream's end of block + coefficients: %d B (%s).\n" %
          (simulated.bytes(), mp["end_of_block"] + mp["coefficients"],
           "with prediction from the previous vertex" if h["ch"][0]["cpred"] else "no prediction"))
    none_bytes = by_class(q)
    print("### 1. Coefficients: prediction from mesh neighbours\n")
    print("| coded | bytes | of no prediction |\n|---|---:|---:|")
    for name, coded in (("q (no prediction)", q), ("q - q(previous vertex) (today's option)", q - previous),
                        ("q - round(mean of earlier neighbours)", q - mean)):
        size = by_class(coded)
        print("| %s | %d | %.3f |" % (name, size, size / none_bytes))

    def small(x):
        return np.minimum(np.abs(x), 2)

    def log_class(x):
        return np.minimum(np.ceil(np.log2(x + 1)).astype(int), 5)

    previous_band = np.zeros_like(q); previous_band[1:] = q[:-1]; previous_band[np.arange(T) % N == 0] = 0
    earlier_axes = np.zeros_like(q)
    earlier_axes[:, :, 1] = np.abs(q[:, :, 0]); earlier_axes[:, :, 2] = np.abs(q[:, :, 0]) + np.abs(q[:, :, 1])
    today = small(previous_band) * 3 + small(previous)
    cls = np.broadcast_to(classes[:, None, None], q.shape)
    clipped = np.clip(q, -20, 20)
    today_bytes = conditional_bytes(clipped, cls * 100 + today)
    print("\n| q given | bytes | of today's contexts |\n|---|---:|---:|")
    for name, ctx in (("today's contexts (previous band, previous vertex)", today),
                      ("previous band, earlier neighbours' magnitude", small(previous_band) * 8 + log_class(magnitude)),
                      ("the same and the vertex's earlier axes",
                       (small(previous_band) * 8 + log_class(magnitude)) * 8 + log_class(earlier_axes))):
        size = conditional_bytes(clipped, cls * 1000 + ctx)
        print("| %s | %d | %.3f |" % (name, size, size / today_bytes))

    # 2. Affine maps.
    coefficient_class = np.array([2 if j % 4 == 3 else (0 if j // 4 == j % 4 else 1) for j in range(12)])
    identity = np.zeros(12, dtype=np.int64); identity[[0, 5, 10]] = 1 << h["A"]
    track = np.concatenate([np.tile(identity, (K, 1, 1)), maps], axis=1)  # frame 0 = identity

    def map_bytes(e):
        return sum(entropy_bytes(e[:, :, coefficient_class == c]) for c in range(3))

    delta = track[:, 1:] - track[:, :-1]
    before = np.concatenate([np.tile(identity, (K, 1, 1)), track[:, :-2]], axis=1)
    extrapolated = track[:, 1:] - (2 * track[:, :-1] - before)
    innovation = extrapolated if map_bytes(extrapolated) < map_bytes(delta) else delta
    map_base = map_bytes(innovation)
    cross = innovation.copy(); referenced = 0
    for k in range(1, K):
        costs = [np.abs(innovation[k] - innovation[j]).sum() for j in range(k)]
        j = int(np.argmin(costs))
        if costs[j] < np.abs(innovation[k]).sum():
            cross[k] = innovation[k] - innovation[j]; referenced += 1
    lpc = innovation.copy(); x = track.astype(float)
    for k in range(K):
        for j in range(12):
            y = x[k, :, j]
            if len(y) < 8:
                continue
            design = np.stack([y[2:-1], y[1:-2], y[:-3]], 1)
            coefficients = np.linalg.lstsq(design, y[3:], rcond=None)[0]
            lpc[k, 2:, j] = (y[3:] - np.round(design @ coefficients)).astype(np.int64)
    print("\n### 2. Affine maps\n")
    print("| coded | bytes | of today's predictor |\n|---|---:|---:|")
    print("| previous frame (kAffineDelta) | %d | %.3f |" % (map_bytes(delta), map_bytes(delta) / map_base))
    print("| linear extrapolation (kAffineExtrapolate) | %d | %.3f |" %
          (map_bytes(extrapolated), map_bytes(extrapolated) / map_base))
    size = map_bytes(cross) + K * math.log2(max(K, 2)) / 8
    print("| the better of those, minus the most alike earlier cluster's (%d of %d clusters; index sent) | %d | %.3f |"
          % (referenced, K, size, size / map_base))
    print("| ideal third-order predictor per coefficient track (its coefficients not counted) | %d | %.3f |" %
          (map_bytes(lpc), map_bytes(lpc) / map_base))

    # 3. Temporal transform.
    rounding = 0.35
    u, singular, _ = np.linalg.svd(residual, full_matrices=False)

    def dct_point(s):
        size, error = block_dct_cost(residual, s, N, rounding)
        return size, float((error ** 2).sum())

    def klt_point(s):
        coarse = np.zeros_like(u); basis_bytes = 0.0; kept = []
        first = u.T @ residual
        for c in range(T):
            if not (np.abs(first[c]) / s + rounding >= 1).any():
                continue
            d = 0.5 * s * math.sqrt(W / T) / max(singular[c], 1e-30)
            column = np.round(u[:, c] / d)
            if not column.any():
                continue
            basis_bytes += entropy_bytes(np.diff(np.concatenate([[0], column]))) + 2  # + its step
            coarse[:, c] = column * d; kept.append(c)
        basis = coarse[:, kept]
        a = np.linalg.lstsq(basis, residual, rcond=None)[0]
        qq = quantise(a, s, rounding)
        size = AdaptiveCost().block(qq).bytes()  # the components as the bands of one block
        return size, basis_bytes, float(((residual - basis @ (qq * s)) ** 2).sum()), len(kept)

    print("\n### 3. Temporal transform: today's block DCT against a sequence KLT\n")
    print("Rounding %.2f (dead zone) on both. Bytes: today's coder (`AdaptiveCost`), the KLT's components taking the "
          "place of the bands; the basis by static entropy. Squared error summed over the sequence (world units^2).\n"
          % rounding)
    print("| step | DCT: bytes | DCT: squared error | KLT: coefficients + basis (components) | KLT: squared error | "
          "DCT at the KLT's error (log-linear) | KLT / DCT |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    scales = (0.7, 1.0, 1.4, 2.0, 2.8)
    dct = [dct_point(step * m) for m in scales]
    for m, (dct_bytes, dct_error) in zip(scales, dct):
        size, basis_bytes, error, kept = klt_point(step * m)
        # Our DCT curve at the KLT's error: log-linear between the two DCT points around it.
        at = None
        for (s0, e0), (s1, e1) in zip(dct, dct[1:]):
            if e0 <= error <= e1:
                at = math.exp(math.log(s0) + (math.log(s1) - math.log(s0)) *
                              (math.log(error) - math.log(e0)) / (math.log(e1) - math.log(e0)))
        print("| %.2f x | %d | %.4g | %d + %d (%d) | %.4g | %s | %s |" %
              (m, dct_bytes, dct_error, size, basis_bytes, kept, error, "%d" % at if at else "n/a",
               "%.3f" % ((size + basis_bytes) / at) if at else "n/a"))


if __name__ == "__main__":
    main()
