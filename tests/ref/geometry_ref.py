#!/usr/bin/python3
"""Independent numpy reference for teach's geometry, FK and slerp (test-only).

Written from the textbook definitions, not from the C++: Rodrigues for axis-angle -> matrix,
the log map for matrix -> axis-angle, Bar-Itzhack's eigenvector method for matrix ->
quaternion, scalar loops for slerp (DEFINITIONS §6.2) and FK (DEFINITIONS §1). Prints one JSON object with
the inputs it drew (seeded) and the expected outputs.
"""
import json
import sys

import numpy as np

rng = np.random.default_rng(20221212)


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def rodrigues(aa):
    th = np.linalg.norm(aa)
    if th < 1e-12:
        return np.eye(3) + skew(aa)
    k = skew(aa / th)
    return np.eye(3) + np.sin(th) * k + (1 - np.cos(th)) * k @ k


def log_map(R):
    c = np.clip((np.trace(R) - 1) / 2, -1, 1)
    th = np.arccos(c)
    if th < 1e-9:
        return np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2
    if np.pi - th < 1e-6:
        # Near 180 degrees: R = 2 n n^T - I, take the best column.
        B = (R + np.eye(3)) / 2
        i = np.argmax(np.diag(B))
        n = B[:, i] / np.sqrt(B[i, i])
        return n * th
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2 * np.sin(th))
    return w * th


def quat_bar_itzhack(R):
    # The unit quaternion is the eigenvector of K with the largest eigenvalue.
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = R
    K = np.array([
        [m00 - m11 - m22, m10 + m01, m20 + m02, m21 - m12],
        [m10 + m01, m11 - m00 - m22, m21 + m12, m02 - m20],
        [m20 + m02, m21 + m12, m22 - m00 - m11, m10 - m01],
        [m21 - m12, m02 - m20, m10 - m01, m00 + m11 + m22],
    ]) / 3.0
    vals, vecs = np.linalg.eigh(K)
    x, y, z, w = vecs[:, np.argmax(vals)]
    q = np.array([w, x, y, z])
    return q if q[0] >= 0 else -q


def slerp(q0, q1, t):
    q0 = q0 / np.linalg.norm(q0)
    q1 = q1 / np.linalg.norm(q1)
    d = float(np.dot(q0, q1))
    if d < 0:
        q1, d = -q1, -d
    if 1 - d < 0.01:
        out = (1 - t) * q0 + t * q1
    else:
        om = np.arccos(d)
        out = np.sin((1 - t) * om) / np.sin(om) * q0 + np.sin(t * om) / np.sin(om) * q1
    return out / np.linalg.norm(out)


PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19]
OFFSETS = np.array([
    [-0.001795, -0.223333, 0.028219], [0.069520, -0.091407, -0.006815],
    [-0.067671, -0.090522, -0.004320], [-0.002533, 0.108963, -0.026696],
    [0.034276, -0.375198, -0.004496], [-0.038290, -0.382569, -0.008850],
    [0.005487, 0.135180, 0.001092], [-0.013595, -0.397961, -0.043693],
    [0.015774, -0.398415, -0.042312], [0.001457, 0.052922, 0.025425],
    [0.026358, -0.055791, 0.119288], [-0.025372, -0.048144, 0.123348],
    [-0.002778, 0.213871, -0.042857], [0.078845, 0.121750, -0.034090],
    [-0.081759, 0.118833, -0.038615], [0.005152, 0.064969, 0.051349],
    [0.090977, 0.030469, -0.008868], [-0.096012, 0.032551, -0.009144],
    [0.259612, -0.012772, -0.027456], [-0.253742, -0.013329, -0.021400],
    [0.249234, 0.008986, -0.001171], [-0.255299, 0.007773, -0.005560],
])


def fk(rots, trans):
    T = rots.shape[0]
    out = np.zeros((T, 22, 3))
    for t in range(T):
        G = [None] * 22
        for i in range(22):
            p = PARENTS[i]
            if p < 0:
                G[i] = rots[t, 0]
                out[t, 0] = trans[t] + OFFSETS[0]
            else:
                G[i] = G[p] @ rots[t, i]
                out[t, i] = out[t, p] + G[p] @ OFFSETS[i]
    return out


def random_aa(n, max_angle=np.pi):
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = rng.uniform(0, max_angle, size=(n, 1))
    return axes * angles


def main():
    aa = random_aa(64, 3.1)
    mats = np.stack([rodrigues(a) for a in aa])
    quats = np.stack([quat_bar_itzhack(R) for R in mats])
    logs = np.stack([log_map(R) for R in mats])

    q0 = np.stack([quat_bar_itzhack(rodrigues(a)) for a in random_aa(16)])
    q1 = np.stack([quat_bar_itzhack(rodrigues(a)) for a in random_aa(16)])
    q1[::3] *= -1  # exercise the negative-dot flip
    q1[1] = q0[1] + 1e-3 * rng.normal(size=4)  # near-identical pair: the lerp branch
    ts = rng.uniform(0, 1, size=16)
    slerps = np.stack([slerp(q0[i], q1[i], ts[i]) for i in range(16)])

    T = 5
    pose_aa = random_aa(T * 22, 1.5).reshape(T, 22, 3)
    rots = np.stack([[rodrigues(pose_aa[t, j]) for j in range(22)] for t in range(T)])
    trans = rng.normal(size=(T, 3))
    joints = fk(rots, trans)

    json.dump({
        "aa": aa.tolist(), "matrix": mats.tolist(), "quaternion": quats.tolist(),
        "log": logs.tolist(),
        "slerp_q0": q0.tolist(), "slerp_q1": q1.tolist(), "slerp_t": ts.tolist(),
        "slerp": slerps.tolist(),
        "fk_rots": rots.tolist(), "fk_trans": trans.tolist(), "fk_joints": joints.tolist(),
    }, sys.stdout)


if __name__ == "__main__":
    main()
