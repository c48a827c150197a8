"""Why generated motion travels less than the real data: root speed of real pairs against the
model's samples and mean-latent decodes (train and held-out pairs), and how much speed survives
averaging each text's velocity over its pairs in the canonical frame the features use (what a
decoder that regresses to the mean of a text's motions would produce), in the released frame
and in the travel frame of the training config's facing=travel; the same for the second action in
the frames action_frame=travel chooses between; and each model's speed over time within an action.

Run with Debian's python3 (numpy) and the build's module:
  PYTHONPATH=build/python /usr/bin/python3 bench/travel.py out/dataset.npz [MODEL.safetensors ...]
"""
import collections
import sys

import numpy as np
from teach import _teach as native

ds = np.load(sys.argv[1])
trans, rot, starts, val = ds["trans"], ds["rot6d"], ds["clip_start"], ds["clip_val"]
pc, pa, pb, pe = ds["pair_clip"], ds["pair_a_begin"], ds["pair_b_begin"], ds["pair_b_end"]
ta, tb = ds["pair_text_a"], ds["pair_text_b"]


def speed(tr):  # mean horizontal root speed (m/s at 30 fps)
    return float(np.linalg.norm(np.diff(tr[:, :2], axis=0), axis=1).mean() * 30)


def matrix(r6):  # rot6d = the first two rows, Gram-Schmidt
    a, b = r6[:3] / np.linalg.norm(r6[:3]), r6[3:]
    b = b - a * (a @ b)
    b /= np.linalg.norm(b)
    return np.stack([a, b, np.cross(a, b)])


def axis_angle_z(R):  # the released code's heading: z of the axis-angle
    ang = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    if ang < 1e-8:
        return 0.0
    return ang * (R[1, 0] - R[0, 1]) / (2 * np.sin(ang))


def turn(h):  # R^T of Rz(h), acting on xy rows
    return np.array([[np.cos(h), np.sin(h)], [-np.sin(h), np.cos(h)]])


print("Per text (training pairs, first 30 frames of action A): mean speed, and the speed of the"
      " mean velocity over the text's pairs in the canonical frame (released heading | true facing |"
      " the first action's direction of travel, training config facing=travel)")
frames = collections.defaultdict(lambda: collections.defaultdict(list))
for k in range(len(pc)):
    if val[pc[k]] or pb[k] - pa[k] < 30:
        continue
    s = starts[pc[k]] + pa[k]
    R0 = matrix(rot[s, 0])
    v = np.diff(trans[s:s + 30, :2], axis=0) * 30
    f = R0[:, 2]  # the body's forward axis in the world
    d = trans[s + 29, :2] - trans[s, :2]  # features/rfeats.h travel_turn over these frames
    moving = np.linalg.norm(d) >= 0.1 * 29 / 30
    by_text = frames[str(ta[k])]
    by_text["released"].append(v @ turn(axis_angle_z(R0) + np.pi / 2).T)
    by_text["facing"].append(v @ turn(np.arctan2(f[1], f[0]) - np.pi / 2).T)
    by_text["travel"].append(v @ turn(np.arctan2(d[1], d[0]) + np.pi if moving else axis_angle_z(R0) + np.pi / 2).T)
print("| text | pairs | mean speed | mean velocity, released heading | mean velocity, true facing | mean velocity, travel |")
print("|---|---|---|---|---|---|")
for t, by in sorted(frames.items(), key=lambda kv: -len(kv[1]["released"]))[:12]:
    V = np.stack(by["released"])
    cols = [np.linalg.norm(np.stack(by[c]).mean(0), axis=1).mean() for c in ("released", "facing", "travel")]
    print(f"| {t} | {len(V)} | {np.linalg.norm(V, axis=2).mean():.3f} | " + " | ".join(f"{x:.3f}" for x in cols) + " |")

print("\nPer text (training pairs, first 30 frames of action B): mean speed, and the speed of the mean"
      " velocity over the text's pairs in: the first action's travel frame (facing=travel, action_frame"
      " shared) | the direction action A ended travelling (its last 15 frames: what generation can know) |"
      " action B's own travel (action_frame travel)")
frames_b = collections.defaultdict(lambda: collections.defaultdict(list))


def onto_minus_x(v, d):  # velocities in the frame that puts displacement d on -x
    return v @ turn(np.arctan2(d[1], d[0]) + np.pi).T


for k in range(len(pc)):
    if val[pc[k]] or pe[k] - pb[k] < 30:
        continue
    s = starts[pc[k]]
    A, B = trans[s + pa[k]:s + pb[k], :2], trans[s + pb[k]:s + pb[k] + 30, :2]
    v = np.diff(np.concatenate([A[-1:], B]), axis=0) * 30
    n = min(len(A), 60)
    by = frames_b[str(tb[k])]
    by["speed"].append(np.linalg.norm(v, axis=1).mean())
    by["first"].append(onto_minus_x(v, A[n - 1] - A[0]))
    by["a_end"].append(onto_minus_x(v, A[-1] - A[-min(len(A), 15)]))
    by["own"].append(onto_minus_x(v, B[-1] - B[0]))
print("| text | pairs | mean speed | first action's travel | where A ended travelling | B's own travel |")
print("|---|---|---|---|---|---|")
totals, weight = collections.Counter(), 0
for t, by in sorted(frames_b.items(), key=lambda kv: -len(kv[1]["speed"])):
    cols = [np.linalg.norm(np.stack(by[c]).mean(0), axis=1).mean() for c in ("first", "a_end", "own")]
    n = len(by["speed"])
    totals.update({"speed": n * np.mean(by["speed"]), **{c: n * x for c, x in zip(("first", "a_end", "own"), cols)}})
    weight += n
    if n >= 18:
        print(f"| {t} | {n} | {np.mean(by['speed']):.3f} | " + " | ".join(f"{x:.3f}" for x in cols) + " |")
print(f"| every text (weighted by pairs) | {weight} | " +
      " | ".join(f"{totals[c] / weight:.3f}" for c in ("speed", "first", "a_end", "own")) + " |")

for path in sys.argv[2:]:
    m = native.Model.load(path, "")
    print(f"\n{path}: root speed (m/s) of real pairs, samples (seed k) and mean-latent decodes, no grounding")
    print("| split | pairs | real | sampled | mean latent | sampled, action A | sampled, action B | real A | real B |")
    print("|---|---|---|---|---|---|---|---|---|")
    for split in (0, 1):
        rows = []
        for k in range(len(pc)):
            if val[pc[k]] != split:
                continue
            s = starts[pc[k]]
            real = trans[s + pa[k]: s + pe[k]]
            la, lb = int(pb[k] - pa[k]), int(pe[k] - pb[k])
            texts = [str(ta[k]), str(tb[k])]
            g = m.generate(texts, [la, lb], k, 8, "full", False, 1, False)["translation"]
            gm = m.generate(texts, [la, lb], k, 8, "full", True, 1, False)["translation"]
            rows.append((speed(real), speed(g), speed(gm), speed(g[:la]), speed(g[la:]), speed(real[:la]),
                         speed(real[la:])))
        r = np.array(rows).mean(0)
        print(f"| {'held-out' if split else 'train'} | {len(rows)} | " + " | ".join(f"{x:.3f}" for x in r) + " |")
    print("\nHeld-out root speed (m/s) by time within each action (15-frame bins; W = 8 Slerp frames open"
          " action B, where the root stands: the released alignment starts B at A's last position)")
    bins = collections.defaultdict(lambda: collections.defaultdict(list))
    for k in range(len(pc)):
        if not val[pc[k]]:
            continue
        s = starts[pc[k]]
        real = trans[s + pa[k]: s + pe[k]]
        la, lb = int(pb[k] - pa[k]), int(pe[k] - pb[k])
        g = m.generate([str(ta[k]), str(tb[k])], [la, lb], k, 8, "full", False, 1, False)["translation"]
        for key, tr in (("real A", real[:la]), ("generated A", g[:la]), ("real B", real[la:]),
                        ("generated B", g[la:])):
            for i, v in enumerate(np.linalg.norm(np.diff(tr[:, :2], axis=0), axis=1) * 30):
                bins[key][min(i // 15, 4)].append(v)
    print("| | 0-14 | 15-29 | 30-44 | 45-59 | 60+ |")
    print("|---|---|---|---|---|---|")
    for key in ("real A", "generated A", "real B", "generated B"):
        print(f"| {key} | " + " | ".join(f"{np.mean(bins[key][b]):.3f}" for b in range(5)) + " |")
