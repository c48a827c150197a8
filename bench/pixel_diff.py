"""Pixel difference of two renders of the same frames (raw BGRA, W x H, frame after frame), as one
JSON row for bench/render.sh: pixels that differ, by how much (the largest channel difference,
in 8-bit levels), and where the largest is.
Usage: pixel_diff.py BEFORE.bgra AFTER.bgra WIDTH HEIGHT"""
import json
import sys

import numpy as np

a_path, b_path, w, h = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
size = w * h * 4
a, b = np.memmap(a_path, np.uint8, "r"), np.memmap(b_path, np.uint8, "r")
if len(a) != len(b) or len(a) % size:
    sys.exit(f"pixel_diff: {a_path} and {b_path} hold different frame counts")
hist = np.zeros(256, np.int64)
worst = (0, 0)
for f in range(len(a) // size):
    fa = a[f * size:(f + 1) * size].reshape(h, w, 4)[:, :, :3].astype(np.int16)
    fb = b[f * size:(f + 1) * size].reshape(h, w, 4)[:, :, :3].astype(np.int16)
    d = np.abs(fa - fb).max(axis=2)
    hist += np.bincount(d.ravel(), minlength=256)
    if d.max() > worst[0]:
        worst = (int(d.max()), f)
differing = int(hist[1:].sum())
print(json.dumps({"mode": "pixels", "frames": len(a) // size, "pixels": int(hist.sum()), "differing": differing,
                  "max_levels": worst[0], "max_frame": worst[1],
                  "mean_levels_differing": float((np.arange(256) * hist).sum() / max(1, differing)),
                  "over_4_levels": int(hist[5:].sum())}))
