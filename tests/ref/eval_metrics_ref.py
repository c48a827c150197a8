#!/usr/bin/python3
"""Independent numpy implementation of the paper's metrics (DEFINITIONS §7), for golden tests.

Written from the released TEMOS/TEACH metric code's definitions (Rifke transform, its inverse
in ComputeMetrics.transform, the soft minimum floor, APE/AVE sums) and FlowMDM's jerk, in
array form (einsum, cumsum) rather than the C++ per-frame loops.

Input: an npz with, for each sequence i, gen_i and gt_i (T, 22, 3; Y up, metres) and
bounds_i (int64 boundary frames). Output (stdout): JSON with per-sequence canonical arrays of
sequence 0 and the accumulated metrics.
"""
import json
import sys

import numpy as np

LH, RH, LA, RA, LF, RF, LS, RS = 1, 2, 7, 8, 10, 11, 16, 17


def softmin(x, softness):
    # released: softmin(x) = -softmax(-x); softmax(y) = max(y) + log(softness + exp(min(y) - max(y)))
    y = -x
    return -(y.max() + np.log(softness + np.exp(y.min() - y.max())))


def matrix_of_angles(cos, sin, inv):
    sin = -sin if inv else sin
    return np.stack((np.stack((cos, -sin), axis=-1), np.stack((sin, cos), axis=-1)), axis=-2)


def rifke_transform(joints):
    poses = joints.copy()
    floor = softmin(poses[:, (LA, RA, LF, RF), 1].min(-1), 0.5)
    poses[..., 1] -= floor
    translation = poses[:, 0, :].copy()
    root_y = translation[:, 1]
    trajectory = translation[:, [0, 2]]
    poses = poses[:, 1:, :]
    poses[..., [0, 2]] -= trajectory[:, None, :]
    vel_trajectory = np.diff(trajectory, axis=0)
    vel_trajectory = np.concatenate((0 * vel_trajectory[[0]], vel_trajectory), axis=0)
    # hips and shoulders (DEFINITIONS §7), indices of the full skeleton minus the removed root
    across = (poses[:, RH - 1] - poses[:, LH - 1]) + (poses[:, RS - 1] - poses[:, LS - 1])
    forward = np.stack((-across[:, 2], across[:, 0]), axis=-1)
    forward = forward / np.linalg.norm(forward, axis=-1, keepdims=True)
    angles = np.arctan2(forward[:, 0], forward[:, 1])
    vel_angles = np.concatenate(([0.0], np.diff(angles)))
    rot_inv = matrix_of_angles(forward[:, 1], forward[:, 0], inv=True)
    local_xz = np.einsum("tlj,tjk->tlk", poses[..., [0, 2]], rot_inv)
    poses_local = np.stack((local_xz[..., 0], poses[..., 1], local_xz[..., 1]), axis=-1)
    vel_local = np.einsum("tj,tjk->tk", vel_trajectory, rot_inv)
    # inverse (ComputeMetrics.transform)
    ang = np.cumsum(vel_angles)
    ang = ang - ang[0]
    rot = matrix_of_angles(np.cos(ang), np.sin(ang), inv=False)
    g_xz = np.einsum("tlj,tjk->tlk", poses_local[..., [0, 2]], rot)
    g = np.stack((g_xz[..., 0], poses_local[..., 1], g_xz[..., 1]), axis=-1)
    traj = np.cumsum(np.einsum("tj,tjk->tk", vel_local, rot), axis=0)
    traj = traj - traj[[0]]
    root = np.stack((traj[:, 0], root_y, traj[:, 1]), axis=-1)
    g = np.concatenate((0 * g[:, [0]], g), axis=1)
    g[:, 0, 1] = root_y
    g[..., [0, 2]] += traj[:, None, :]
    return {"root": root, "traj": traj, "local": poses_local, "global": g, "floor": floor}


def variance(x):
    return ((x - x.mean(0)) ** 2).sum(0) / (len(x) - 1)


def jerk(j):
    d3 = np.diff(j, n=3, axis=0)
    return np.abs(d3).sum(-1).max(-1)


def main():
    z = np.load(sys.argv[1])
    n = len([k for k in z.files if k.startswith("gen_")])
    ape = {"root": 0.0, "traj": 0.0, "local": np.zeros(21), "global": np.zeros(22)}
    ave = {"root": 0.0, "traj": 0.0, "local": np.zeros(21), "global": np.zeros(22)}
    frames = 0
    trans = []
    win_g, win_r = np.zeros(30), np.zeros(30)
    windows = 0
    first = None
    for i in range(n):
        gen, gt, bounds = z[f"gen_{i}"], z[f"gt_{i}"], z[f"bounds_{i}"]
        T = min(len(gen), len(gt))
        a, b = rifke_transform(gen[:T]), rifke_transform(gt[:T])
        if first is None:
            first = a
        frames += T
        for k in ("root", "traj"):
            ape[k] += np.linalg.norm(a[k] - b[k], axis=-1).sum()
            ave[k] += np.linalg.norm(variance(a[k]) - variance(b[k]))
        for k in ("local", "global"):
            ape[k] += np.linalg.norm(a[k] - b[k], axis=-1).sum(0)
            ave[k] += np.linalg.norm(variance(a[k]) - variance(b[k]), axis=-1)
        for bd in bounds:
            trans.append(float(np.linalg.norm(gen[bd] - gen[bd - 1], axis=-1).mean()))
        jg, jr = jerk(a["global"]), jerk(b["global"])
        for bd in bounds:
            lo = bd - 15
            if lo < 0 or lo + 30 > min(len(jg), len(jr)):
                continue
            win_g += jg[lo:lo + 30]
            win_r += jr[lo:lo + 30]
            windows += 1
    cg, cr = win_g / windows, win_r / windows
    out = {
        "ape_root": ape["root"] / frames, "ape_traj": ape["traj"] / frames,
        "ape_local": float(ape["local"].mean() / frames), "ape_global": float(ape["global"].mean() / frames),
        "ave_root": ave["root"] / n, "ave_traj": ave["traj"] / n,
        "ave_local": float(ave["local"].mean() / n), "ave_global": float(ave["global"].mean() / n),
        "transitions": trans, "peak_jerk": float(cg.max()), "auj": float(np.abs(cg - cr).sum()),
        "windows": windows, "jerk_0": jerk(z["gen_0"]).tolist(),
        "canon_0": {k: np.asarray(v).ravel().tolist() for k, v in first.items()},
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
