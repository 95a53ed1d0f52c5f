#!/usr/bin/env python3
"""Issue 11, "the motion model chosen by rate-distortion": rigid cluster motions (a rotation and a translation, 6
numbers per cluster and frame) against today's affine maps (12), measured on a vertex cache before anything is
built (a prototype: none of this is in the format).

The default stream is written as rd_prototypes.py writes it (--no-draco --transform dct --keep-frames) and decoded by the spec's reference decoder, which
gives its labels, quantised affine maps, step and block length. Then, with the same labels:
  - affine: the stream's own maps (the baseline);
  - rigid: per cluster and frame the least-squares rotation and translation (Kabsch), the rotation as its rotation
    vector quantised on the affine step 2^-A (radians; a rotation vector's unit moves a vertex as far as a unit of a
    linear coefficient does), the translation on the stream's offset grid;
  - per cluster the better of the two (by the size estimate below, one bit per cluster to say which).
Maps: static zero-order entropy of the temporal differences of each coefficient class (as the coder's delta
predictor), scaled by the stream's measured affine-map bytes over the same estimate of its own maps. Residuals:
today's coefficient syntax from its adaptive models' probabilities (rd_prototypes.AdaptiveCost) on the block DCT of
the residual, quantised with rounding 0.4 at 0.8, 1 and 1.25 x the stream's step; sizes compared at equal squared
error (log-linear interpolation over the step).

  usage: tests/bench/rigid_maps_prototype.py GLTF_TDCT INPUT.glb     (needs python3-numpy)
"""
import math
import os
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import rd_prototypes as rd  # noqa: E402


def rotation_vector(R):
    """log(R): axis * angle."""
    c = min(1.0, max(-1.0, (np.trace(R) - 1) / 2))
    angle = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-12:
        return w / 2
    if math.pi - angle < 1e-6:  # near pi: the axis from the symmetric part
        axis = np.sqrt(np.maximum((np.diag(R) + 1) / 2, 0))
        axis *= np.sign(w + (w == 0))
        return axis * angle
    return w * (angle / (2 * math.sin(angle)))


def rotation_matrix(r):
    angle = float(np.linalg.norm(r))
    if angle < 1e-15:
        return np.eye(3)
    k = r / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * (K @ K)


def kabsch(a, b):
    """R, t minimising |R a + t - b|^2 over the rows."""
    ca, cb = a.mean(0), b.mean(0)
    u, _, vt = np.linalg.svd((a - ca).T @ (b - cb))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    R = vt.T @ np.diag([1, 1, d]) @ u.T
    return R, cb - R @ ca


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    tool, path = sys.argv[1], sys.argv[2]
    with tempfile.TemporaryDirectory() as work:
        h, state, frames, _, parts, _ = rd.load_vertex_cache(tool, path, work)
    V, F, N, K, A = h["V"], h["F"], h["N"], h["K"], h["A"]
    T = F - 1; W = 3 * V
    if h["ch"][0]["pred"] != 0 or h["C"] != 1:
        sys.exit("rigid_maps_prototype: expects one POSITION channel with affine prediction")
    step = h["ch"][0]["step"]; center = np.array(h["center"]); scale = h["scale"]
    labels = np.array(state["labels"])
    qa = np.array([[state["maps"][k, g] for g in range(T)] for k in range(K)], dtype=np.int64)  # K x T x 12
    unit = 0.5 ** A
    x0 = frames[0] - center

    def affine_prediction(q):
        linear = q[:, :, [0, 1, 2, 4, 5, 6, 8, 9, 10]].reshape(K, T, 3, 3) * unit
        offset = center + q[:, :, [3, 7, 11]] * (scale * unit)
        return np.einsum("vtij,vj->tvi", linear[labels], x0) + offset[labels].transpose(1, 0, 2)

    # Rigid fits, quantised: rotation vector (3) on 2^-A, translation (3) on the offset grid.
    qr = np.zeros((K, T, 6), dtype=np.int64)
    rigid_linear = np.zeros((K, T, 3, 3)); rigid_offset = np.zeros((K, T, 3))
    for k in range(K):
        members = np.flatnonzero(labels == k)
        if members.size == 0:
            rigid_linear[k] = np.eye(3); rigid_offset[k] = center
            continue
        for t in range(T):
            a = x0[members]; b = frames[t + 1][members] - center
            if members.size >= 3:
                R, tr = kabsch(a, b)
            else:
                R, tr = np.eye(3), (b - a).mean(0)
            r = np.round(rotation_vector(R) / unit).astype(np.int64)
            Rq = rotation_matrix(r * unit)
            # The translation refitted for the quantised rotation (closed loop).
            tq = np.round((b - a @ Rq.T).mean(0) / (scale * unit)).astype(np.int64)
            qr[k, t, :3] = r; qr[k, t, 3:] = tq
            rigid_linear[k, t] = Rq; rigid_offset[k, t] = center + tq * (scale * unit)

    def rigid_prediction(use_rigid):
        linear = qa[:, :, [0, 1, 2, 4, 5, 6, 8, 9, 10]].reshape(K, T, 3, 3) * unit
        offset = center + qa[:, :, [3, 7, 11]] * (scale * unit)
        linear = np.where(use_rigid[:, None, None, None], rigid_linear, linear)
        offset = np.where(use_rigid[:, None, None], rigid_offset, offset)
        return np.einsum("vtij,vj->tvi", linear[labels], x0) + offset[labels].transpose(1, 0, 2)

    # Map sizes: zero-order entropy of the temporal differences per coefficient class, calibrated on the stream.
    affine_class = np.array([2 if j % 4 == 3 else (0 if j // 4 == j % 4 else 1) for j in range(12)])
    identity = np.zeros(12, dtype=np.int64); identity[[0, 5, 10]] = 1 << A

    def differences(q, start):
        track = np.concatenate([np.tile(start, (q.shape[0], 1, 1)), q], axis=1)
        return track[:, 1:] - track[:, :-1]

    def map_estimate(clusters_affine, clusters_rigid):
        total = 0.0
        da = differences(qa[clusters_affine], identity) if clusters_affine.size else None
        dr = differences(qr[clusters_rigid], np.zeros(6, dtype=np.int64)) if clusters_rigid.size else None
        for c in range(3):
            if da is not None:
                total += rd.entropy_bytes(da[:, :, affine_class == c])
        if dr is not None:
            total += rd.entropy_bytes(dr[:, :, :3]) + rd.entropy_bytes(dr[:, :, 3:])
        return total

    all_k = np.arange(K); none = np.array([], dtype=int)
    calibration = parts["motion_parts"]["affine_maps"] / map_estimate(all_k, none)

    def residual_points(prediction, label):
        residual = (frames[1:] - prediction).reshape(T, W)
        c = np.zeros_like(residual)
        for b in range(0, T, N):
            n = min(N, T - b)
            c[b:b + n] = rd.dct_matrix(n) @ residual[b:b + n]
        points = []
        for factor in (0.8, 1.0, 1.25):
            s = step * factor
            qq = rd.quantise(c, s, 0.4)
            cost = rd.AdaptiveCost()
            for b in range(0, T, N):
                cost.block(qq[b:b + min(N, T - b)])
            points.append((cost.bytes(), float(((c - qq * s) ** 2).sum())))
        energy = float((residual ** 2).sum())
        return points, energy

    def at_error(points, sse):
        """Bytes at squared error sse, log-linear in the points (sorted by error)."""
        pts = sorted(points, key=lambda p: p[1])
        for (b0, e0), (b1, e1) in zip(pts, pts[1:]):
            if e0 <= sse <= e1:
                w = (math.log(sse) - math.log(e0)) / (math.log(e1) - math.log(e0))
                return math.exp((1 - w) * math.log(b0) + w * math.log(b1))
        return float("nan")

    # Per cluster: rigid where its maps' saving outweighs its vertices' extra residual energy, judged by the slope
    # of the affine point (bytes per unit of log energy is not known per cluster: use the residual energy ratio).
    base_residual = (frames[1:] - affine_prediction(qa))
    rigid_all = rigid_prediction(np.ones(K, dtype=bool))
    rigid_residual = frames[1:] - rigid_all
    per_cluster_gain = []
    for k in range(K):
        members = labels == k
        ea = float((base_residual[:, members] ** 2).sum()); er = float((rigid_residual[:, members] ** 2).sum())
        per_cluster_gain.append((k, ea, er))

    print("## %s: V = %d, F = %d, K = %d, block %d, step %.4g, affine bits %d\n" % (os.path.basename(path), V, F, K, N,
                                                                                   step, A + 2))
    mp = parts["motion_parts"]
    print("Stream (--no-draco --transform dct, `compress --json`): %d B = affine maps %d + labels %d + end of block %d "
          "+ coefficients %d + header %d.\n" % (parts["motion_bytes"], mp["affine_maps"], mp["labels"],
                                               mp["end_of_block"], mp["coefficients"], mp["header"]))
    affine_points, affine_energy = residual_points(affine_prediction(qa), "affine")
    affine_maps = map_estimate(all_k, none) * calibration
    reference_sse = affine_points[1][1]
    rows = [("affine (the stream's maps)", affine_maps, affine_points, affine_energy, K)]
    rigid_points, rigid_energy = residual_points(rigid_all, "rigid")
    rows.append(("rigid, every cluster", map_estimate(none, all_k) * calibration + K / 8, rigid_points, rigid_energy, 0))
    # Mixed: rigid for the clusters whose residual energy grows least, by thresholds on the ratio.
    for limit in (1.05, 1.2, 1.5):
        rigid_k = np.array([k for k, ea, er in per_cluster_gain if er <= limit * ea + 1e-30], dtype=int)
        affine_k = np.setdiff1d(all_k, rigid_k)
        use = np.zeros(K, dtype=bool); use[rigid_k] = True
        points, energy = residual_points(rigid_prediction(use), "mixed")
        rows.append(("rigid where its residual energy is within %.2f x the affine's (%d clusters)" % (limit, rigid_k.size),
                     map_estimate(affine_k, rigid_k) * calibration + K / 8, points, energy, affine_k.size))
    print("| model | maps B (estimate) | residual energy | residual B at the affine's squared error | total B | of affine |")
    print("|---|---:|---:|---:|---:|---:|")
    base_total = None
    for name, maps_bytes, points, energy, _ in rows:
        residual_bytes = at_error(points, reference_sse)
        total = maps_bytes + residual_bytes
        if base_total is None:
            base_total = total
        print("| %s | %d | %.4g | %d | %d | %.3f |" % (name, maps_bytes, energy, residual_bytes, total, total / base_total))
    print()


if __name__ == "__main__":
    main()
