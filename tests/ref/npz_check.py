"""numpy side of the npy/npz cross-checks (run with Debian's /usr/bin/python3).

  dump PATH               one line per member of an .npz (sorted by name):
                          name;descr;shape;values, shape as AxB ('-' for 0-d), values comma-separated:
                          floats as their IEEE bit patterns, ints and bools as decimals,
                          strings as hex of their UTF-8 (unicode) or raw bytes.
  write PATH 0|1          a fixed set of arrays via np.savez (0) or np.savez_compressed (1)
  npy DIR                 v1.npy, v2.npy, v3.npy: one float32 3x2 array in formats 1.0/2.0/3.0
  pickle PATH             an .npz whose member 'obj' is an object array
  amass PATH FRAMES FPS   an AMASS-style SMPL-H .npz (gender as a 0-d '<U4', betas 16, dmpls)
  linspace TARGET N:FPS...  per N:FPS pair, one line of the released preprocessing's resampled
                          indices (space-separated)
"""
import sys

import numpy as np


def values(a):
    flat = a.ravel(order="C")
    kind = a.dtype.kind
    if kind == "f":
        bits = flat.view("<u8" if a.dtype.itemsize == 8 else "<u4")
        return [str(int(b)) for b in bits]
    if kind in "iub":
        return [str(int(v)) for v in flat]
    if kind == "U":
        return [str(v).encode("utf-8").hex() for v in flat]
    if kind == "S":
        return [bytes(v).hex() for v in flat]
    raise SystemExit(f"unexpected dtype {a.dtype}")


def dump(path):
    with np.load(path, allow_pickle=False) as z:
        for name in sorted(z.files):
            a = z[name]
            shape = "x".join(str(d) for d in a.shape) if a.ndim else "-"
            print(f"{name};{a.dtype.str};{shape};{','.join(values(a))}")


def fixed_arrays():
    return {
        "f8": np.array([[0.1, -2.5, 1e-300], [np.pi, 6.02e23, -0.0]], dtype="<f8"),
        "f4": (np.arange(12, dtype="<f4").reshape(2, 3, 2) / 7).astype("<f4"),
        "i4": np.array([-(2**31), 0, 2**31 - 1], dtype="<i4"),
        "i8": np.array([[-(2**62), 5], [7, 2**62]], dtype="<i8"),
        "u1": np.array([0, 1, 255], dtype="|u1"),
        "b1": np.array([True, False, True], dtype="|b1"),
        "scalar": np.array(29.97),
        "gender": np.array("female"),
        "words": np.array(["a", "h\u00e9llo", "\u65e5\u672c", "\U0001F600"]),
        "bytes": np.array([b"male", b"female"]),
        "empty": np.zeros((0, 3)),
    }


def write(path, compressed):
    (np.savez_compressed if compressed else np.savez)(path, **fixed_arrays())


def npy(directory):
    a = (np.arange(6, dtype="<f4").reshape(3, 2) - 2.5).astype("<f4")
    for v in (1, 2, 3):
        with open(f"{directory}/v{v}.npy", "wb") as f:
            np.lib.format.write_array(f, a, version=(v, 0))


def pickle_npz(path):
    np.savez(path, ok=np.arange(3.0), obj=np.array([{"a": 1}, None], dtype=object))


def amass(path, frames, fps):
    t = np.arange(frames, dtype=np.float64)
    poses = (np.arange(frames * 156, dtype=np.float64).reshape(frames, 156) % 17) * 0.01 - 0.08
    trans = np.stack([0.01 * t, -0.02 * t, 0.9 + 0 * t], axis=1)
    np.savez(path, poses=poses, trans=trans, betas=np.linspace(-1, 1, 16), gender=np.array("male"),
             mocap_framerate=np.array(float(fps)), dmpls=np.zeros((frames, 8)))


def main(argv):
    cmd = argv[1]
    if cmd == "dump":
        dump(argv[2])
    elif cmd == "write":
        write(argv[2], argv[3] == "1")
    elif cmd == "npy":
        npy(argv[2])
    elif cmd == "pickle":
        pickle_npz(argv[2])
    elif cmd == "amass":
        amass(argv[2], int(argv[3]), float(argv[4]))
    elif cmd == "linspace":
        target = float(argv[2])
        for case in argv[3:]:
            n, fps = int(case.split(":")[0]), float(case.split(":")[1])
            idx = np.linspace(0, n - 1, num=int(target / fps * n), dtype=int)
            print(" ".join(str(i) for i in idx))
    else:
        raise SystemExit(f"unknown command {cmd}")


if __name__ == "__main__":
    main(sys.argv)
