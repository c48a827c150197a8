"""Independent BVH forward kinematics for the C++ tests (Debian's /usr/bin/python3 + numpy).

  bvh_fk.py FILE FRAME

Prints, per joint in file order, "name px py pz m00 m01 ... m22" (world position and global
rotation, row-major) and for joints with an End Site "name@end ex ey ez". Rotations are built
as unit quaternions composed in channel order (a different route from the C++ matrices), a
joint's translation is its OFFSET plus its position channels.
"""
import sys

import numpy as np


def qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def qmat(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def axis_quat(axis, degrees):
    half = np.radians(degrees) / 2
    q = np.zeros(4)
    q[0] = np.cos(half)
    q[1 + "XYZ".index(axis)] = np.sin(half)
    return q


def parse(path):
    with open(path) as f:
        lines = [ln.split() for ln in f]
    joints, stack, i, end_owner = [], [], 0, None
    while True:
        tok = lines[i]
        i += 1
        if not tok:
            continue
        if tok[0] in ("ROOT", "JOINT"):
            joints.append({"name": " ".join(tok[1:]), "parent": stack[-1] if stack else -1, "end": None})
            pending = len(joints) - 1
        elif tok[0] == "End":
            end_owner = stack[-1]
            pending = None
        elif tok[0] == "{":
            stack.append(pending if pending is not None else -2)
        elif tok[0] == "}":
            stack.pop()
        elif tok[0] == "OFFSET":
            off = np.array([float(v) for v in tok[1:4]])
            if stack[-1] == -2:
                joints[end_owner]["end"] = off
            else:
                joints[stack[-1]]["offset"] = off
        elif tok[0] == "CHANNELS":
            joints[stack[-1]]["channels"] = tok[2:]
        elif tok[0] == "MOTION":
            break
    rows = [ln for ln in lines[i + 2:] if ln]
    return joints, rows


def main(path, frame):
    joints, rows = parse(path)
    values = [float(v) for v in rows[frame]]
    k = 0
    quats, pos = [], []
    for j in joints:
        t = j["offset"].copy()
        q = np.array([1.0, 0, 0, 0])
        for ch in j["channels"]:
            v = values[k]
            k += 1
            if ch.endswith("rotation"):
                q = qmul(q, axis_quat(ch[0], v))
            else:
                t["XYZ".index(ch[0])] += v
        if j["parent"] < 0:
            quats.append(q)
            pos.append(t)
        else:
            qp = quats[j["parent"]]
            quats.append(qmul(qp, q))
            pos.append(pos[j["parent"]] + qmat(qp) @ t)
    for j, q, p in zip(joints, quats, pos):
        m = qmat(q)
        print(j["name"], *(repr(float(v)) for v in p), *(repr(float(v)) for v in m.ravel()))
        if j["end"] is not None:
            e = p + m @ j["end"]
            print(j["name"] + "@end", *(repr(float(v)) for v in e))


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
