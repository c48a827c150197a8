#!/usr/bin/env bash
# End to end through the CLI with the shipped model: the outputs exist, Debian's numpy reads
# the npz files with the documented keys and shapes, and bad inputs give one-line errors, a
# non-zero exit and no output file.
# Usage: generate_e2e.sh TEACH_BIN
set -euo pipefail
teach=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$teach" generate "walk" 2 "punch/strike" 1.5 -o "$work" --name g -f npz,amass,bvh >/dev/null
/usr/bin/python3 - "$work" <<'PY'
import sys, numpy as np
d = np.load(sys.argv[1] + "/g.npz")
T = 105
assert d["rots"].shape == (T, 22, 3, 3), d["rots"].shape
assert d["transl"].shape == (T, 3) and d["joints"].shape == (T, 22, 3)
assert list(d["texts"]) == ["walk", "punch/strike"] and list(d["lengths"]) == [60, 45]
assert float(d["fps"]) == 30.0
R = d["rots"].reshape(-1, 3, 3)
assert np.abs(R @ R.transpose(0, 2, 1) - np.eye(3)).max() < 1e-6
a = np.load(sys.argv[1] + "/g_amass.npz")
assert a["poses"].shape == (T, 66) and a["trans"].shape == (T, 3)
assert float(a["mocap_framerate"]) == 30.0 and a["betas"].shape == (16,) and str(a["gender"]) == "neutral"
print("numpy reads the npz files")
PY
head -c 9 "$work/g.bvh" | grep -q HIERARCHY
# -f takes one token: the actions after it stay actions, repeated -f adds formats.
"$teach" generate -f npz -f bvh "walk" 2 -o "$work" --name f >/dev/null
[ -s "$work/f.npz" ] && [ -s "$work/f.bvh" ] && [ ! -e "$work/f.glb" ]
# --input - reads standard input in each of the three formats: the same motion as the arguments.
"$teach" generate "walk" 2 "sit down" 1.5 -f npz -o "$work" --name s0 >/dev/null
printf 'walk # 2\nsit down # 1.5\n' | "$teach" generate -i - -f npz -o "$work" --name s1 >/dev/null
printf 'text,seconds\nwalk,2\n"sit down",1.5\n' | "$teach" generate -i - -f npz -o "$work" --name s2 >/dev/null
printf '{"text": ["walk", "sit down"], "lengths": [60, 45]}' | "$teach" generate -i - -f npz -o "$work" --name s3 >/dev/null
for k in 1 2 3; do cmp -s "$work/s0.npz" "$work/s$k.npz" || { echo "stdin format $k differs"; exit 1; }; done
# Foot grounding is on by default: nothing under the floor; --no-ground keeps the decoded
# height (the shipped model sinks a few centimetres), with the same rotations and path.
"$teach" generate "walk" 2 "sit down" 1.5 -f npz -o "$work" --name raw --no-ground >/dev/null
/usr/bin/python3 - "$work" <<'PY'
import sys, numpy as np
g, r = np.load(sys.argv[1] + "/s0.npz"), np.load(sys.argv[1] + "/raw.npz")
assert g["joints"][:, :, 2].min() >= -1e-6, g["joints"][:, :, 2].min()
assert np.abs(g["transl"][:, 2] - r["transl"][:, 2]).max() > 1e-3
assert np.array_equal(g["rots"], r["rots"]) and np.array_equal(g["transl"][:, :2], r["transl"][:, :2])
print("grounded: lowest joint %.4f m, --no-ground: %.4f m" % (g["joints"][:, :, 2].min(), r["joints"][:, :, 2].min()))
PY

fail() {  # expects a one-line error, exit != 0, no file left
  local out rc
  set +e
  out=$("$teach" generate "$@" -o "$work/bad" --name b -f npz 2>&1 >/dev/null)
  rc=$?
  set -e
  [ $rc -ne 0 ] || { echo "accepted: $*"; exit 1; }
  [ "$(printf '%s\n' "$out" | grep -c .)" -eq 1 ] || { echo "not one line for $*: $out"; exit 1; }
  case "$out" in "teach: error: "*) ;; *) echo "not a teach error for $*: $out"; exit 1;; esac
  ! ls "$work/bad"/b* >/dev/null 2>&1 || { echo "an output file was left for: $*"; exit 1; }
  echo "ok: $out"
}
fail "walk" 0.2
fail "walk"
fail "walk" abc
fail "" 2
fail "walk" 2 --model "$work/none.pt"
echo "not a model" > "$work/junk.pt"
fail "walk" 2 --model "$work/junk.pt"
printf '{"text": ["walk"], "lengths": [1.5]}' > "$work/bad.json"
fail --input "$work/bad.json"
printf '{"text": ["walk\\nfast"], "lengths": [3]}' > "$work/newline.json"  # a text with a newline, too short
fail --input "$work/newline.json"
fail "walk" 2 --formats npz,fbx
fail "walk" 2 --slerp -3
fail "walk" 9999
fail "walk" -2
fail "walk" 2 "sit down" 150
fail --input "$work/missing.csv"
: > "$work/empty.txt"
fail --input "$work/empty.txt"
printf 'walk forward\n' > "$work/noseconds.csv"
fail --input "$work/noseconds.csv"
printf 'walk forward 2\n' > "$work/nohash.txt"
fail --input "$work/nohash.txt"
fail "walk" 2 --samples 0
fail "walk" 2 --align sideways
fail "walk" 2 --bvh-scale 0
fail "walk" 2 --input "$work/bad.json"
echo "generate end to end: ok"
