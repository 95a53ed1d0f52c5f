#!/usr/bin/env python3
"""Prototype, not in the format: the affine maps coded on a temporal basis (issue 11's "transform coding of the
affine-map tracks over time", the spec design note's first untried direction).

Today each cluster's 12 map coefficients are coded frame by frame as the difference to the previous frame (or a
linear extrapolation). On a vertex cache those K x 12 trajectories move together (a gait): the principal
components of the trajectories may carry them in far fewer numbers, as the coded basis (format 2.1) does for the
residuals. Measured closed loop on the default stream's own values (decoded by the spec's reference decoder, as
tests/bench/rd_prototypes.py does):
  - the maps D (K x 12 trajectories of T frames, in map steps, minus the identity) are replaced by
    round((C_q s) B_q): B_q the first r right singular vectors of D, each quantised with a step that keeps its error
    about 1/64 of its coefficients' (as the 2.1 coded basis), C_q the least-squares coefficients on B_q quantised
    with step s (map steps);
  - the affine prediction is recomputed with those maps, the residual trajectories transformed by the stream's
    block DCT and quantised at the stream's step (dead zone 0.35), and costed with today's coefficient syntax
    (`AdaptiveCost`, fresh adaptive models per block);
  - maps by static zero-order entropy: today's innovations (the better of the two predictors) per coefficient class,
    the basis variant's coefficients per (coefficient class, component) and its basis columns as differences.
Totals (maps + coefficients + basis) are compared with today's maps + coefficients at equal squared error: today's
curve is swept over the coefficient step (0.8-1.25 x) and read log-linearly at the variant's error.

The stream is written as rd_prototypes.py writes it: --no-draco (vertex order = the input's), --transform dct (the
residual rows are DCT bands), --keep-frames (its frames are the input's targets).

  usage: tests/bench/map_basis_prototype.py GLTF_TDCT INPUT.glb     (needs python3-numpy; a minute or two on Cow)
"""
import math
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rd_prototypes import block_dct_cost, entropy_bytes, load_vertex_cache  # noqa: E402

ROUNDING = 0.35


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    tool, path = sys.argv[1], sys.argv[2]
    with tempfile.TemporaryDirectory() as work:
        h, state, frames, _, parts, quality = load_vertex_cache(tool, path, work)
    V, F, N, K = h["V"], h["F"], h["N"], h["K"]
    T = F - 1; W = 3 * V
    if h["ch"][0]["pred"] != 0 or h["C"] != 1:
        sys.exit("map_basis_prototype: expects one POSITION channel with affine prediction")
    step = h["ch"][0]["step"]
    labels = np.array(state["labels"])
    maps = np.array([[state["maps"][k, g] for g in range(T)] for k in range(K)], dtype=np.int64)  # K x T x 12
    affine_step = 0.5 ** h["A"]; center = np.array(h["center"])
    x0 = frames[0] - center
    diagonal = quality["bboxDiagonal"]

    def residual_of(m):
        linear = m[:, :, [0, 1, 2, 4, 5, 6, 8, 9, 10]].reshape(K, T, 3, 3) * affine_step
        offset = center + m[:, :, [3, 7, 11]] * (h["scale"] * affine_step)
        prediction = np.einsum("vtij,vj->tvi", linear[labels], x0) + offset[labels].transpose(1, 0, 2)
        return (frames[1:] - prediction).reshape(T, W)

    def coefficient_point(residual, s):
        size, error = block_dct_cost(residual, s, N, ROUNDING)
        err = error.reshape(T, V, 3)
        rmse = float(np.sqrt((err ** 2).sum(axis=2).mean(axis=1)).mean())
        return size, float((err ** 2).sum()), 100 * rmse / diagonal

    coefficient_class = np.array([2 if j % 4 == 3 else (0 if j // 4 == j % 4 else 1) for j in range(12)])
    identity = np.zeros(12, dtype=np.int64); identity[[0, 5, 10]] = 1 << h["A"]

    def today_map_bytes():
        track = np.concatenate([np.tile(identity, (K, 1, 1)), maps], axis=1)
        delta = track[:, 1:] - track[:, :-1]
        before = np.concatenate([np.tile(identity, (K, 1, 1)), track[:, :-2]], axis=1)
        extrapolated = track[:, 1:] - (2 * track[:, :-1] - before)
        return min(sum(entropy_bytes(e[:, :, coefficient_class == c]) for c in range(3)) for e in (delta, extrapolated))

    print("## %s: V = %d, F = %d, K = %d, block %d, step %.4g, affine bits %d\n" %
          (os.path.basename(path), V, F, K, N, step, h["A"] + 2))
    mp = parts["motion_parts"]
    today_maps = today_map_bytes()
    print("Stream (--no-draco --transform dct, `compress --json`): %d B = affine maps %d + labels %d + end of block %d"
          " + coefficients %d + header %d. Static entropy of today's map innovations: %d B.\n" %
          (parts["motion_bytes"], mp["affine_maps"], mp["labels"], mp["end_of_block"], mp["coefficients"], mp["header"],
           today_maps))

    residual = residual_of(maps)
    scales = (0.8, 0.9, 1.0, 1.12, 1.25)
    today = []
    for m in scales:
        size, error, rmse = coefficient_point(residual, step * m)
        today.append((today_maps + size, error, rmse, size))
    print("Today's maps + coefficients over the coefficient step:\n")
    print("| step | maps (static) | coefficients (`AdaptiveCost`) | total | rmse % |\n|---|---:|---:|---:|---:|")
    for m, (total, _, rmse, size) in zip(scales, today):
        print("| %.2f x | %d | %d | %d | %.4f |" % (m, today_maps, size, total, rmse))

    def today_at(error):
        pts = sorted((e, t) for t, e, _, _ in today)
        for (e0, t0), (e1, t1) in zip(pts, pts[1:]):
            if e0 <= error <= e1:
                return math.exp(math.log(t0) + (math.log(t1) - math.log(t0)) *
                                (math.log(error) - math.log(e0)) / (math.log(e1) - math.log(e0)))
        return None

    # The maps' principal components over time.
    d = (maps - identity[None, None, :]).transpose(0, 2, 1).reshape(K * 12, T).astype(float)
    _, singular, vt = np.linalg.svd(d, full_matrices=False)
    energy = np.cumsum(singular ** 2) / (singular ** 2).sum()
    print("\nEnergy of the map trajectories (minus the identity) in the first r components: %s.\n" %
          ", ".join("r = %d: %.4f" % (r, energy[r - 1]) for r in (1, 2, 4, 8, 16, 32) if r <= len(energy)))

    print("| components r | coefficient step s (map steps) | maps: coefficients + basis | map rmse (map steps) | "
          "coefficients | total | rmse % | today at that error | ratio |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    best = None
    for r in (4, 8, 12, 16, 24, 32, T):
        if r > min(T, K * 12):
            continue
        for s in (1.0, 2.0, 4.0, 8.0):
            basis = np.zeros((r, T)); basis_bytes = 0.0
            coefficients = d @ vt[:r].T
            for c in range(r):
                # Error of a basis column about 1/64 of its coefficients' (their rms times the column step).
                rms = math.sqrt((coefficients[:, c] ** 2).mean()) if coefficients[:, c].any() else 1.0
                column_step = s / 8.0 / max(rms, 1e-30)
                column = np.round(vt[c] / column_step)
                basis_bytes += entropy_bytes(np.diff(np.concatenate([[0], column]))) + 2
                basis[c] = column * column_step
            a = np.linalg.lstsq(basis.T, d.T, rcond=None)[0].T  # K*12 x r
            aq = np.round(a / s)
            classes = np.tile(coefficient_class, K)
            map_bytes = sum(entropy_bytes(aq[classes == cc, c]) for cc in range(3) for c in range(r))
            approx = (aq * s) @ basis
            map_rmse = float(np.sqrt(((approx - d) ** 2).mean()))
            m2 = np.rint(approx).reshape(K, 12, T).transpose(0, 2, 1).astype(np.int64) + identity[None, None, :]
            size, error, rmse = coefficient_point(residual_of(m2), step)
            total = map_bytes + basis_bytes + size
            at = today_at(error)
            ratio = total / at if at else None
            if ratio and (best is None or ratio < best[0]):
                best = (ratio, r, s)
            print("| %d | %g | %d + %d | %.2f | %d | %d | %.4f | %s | %s |" %
                  (r, s, map_bytes, basis_bytes, map_rmse, size, total, rmse, "%d" % at if at else "n/a",
                   "%.3f" % ratio if ratio else "n/a"))
    if best:
        print("\nBest: %.3f of today's maps + coefficients (r = %d, s = %g), at equal squared error." % best)


if __name__ == "__main__":
    main()
