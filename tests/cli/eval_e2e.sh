#!/usr/bin/env bash
# teach eval end to end with the shipped models on a dataset prepared from the shared corpus:
# every table is printed, the JSON holds finite numbers for every run, results do not depend
# on the number of worker threads, and bad inputs give one-line errors with no file left.
# Usage: eval_e2e.sh TEACH_BIN SHARED_DIR MODELS_DIR
set -euo pipefail
teach=$1 shared=$2 models=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$teach" prepare --bvh-labels "$shared/data/mocap/labels.tsv" --out "$work/ds.npz" >/dev/null 2>&1
common=(--data "$work/ds.npz" --model "teach=$models/teach/model.safetensors" --model "independent=$models/independent/model.safetensors"
        --model "joint=$models/joint/model.safetensors" --max-pairs 6 --faith-texts 3 --faith-samples 2)
# One torch thread per worker either way: the thread count changes float32 rounding (~1e-6),
# the number of workers must change nothing.
TEACH_THREADS=1 "$teach" eval "${common[@]}" --jobs 2 --json "$work/e2.json" --markdown "$work/e2.md" > "$work/stdout.md" 2>/dev/null
TEACH_THREADS=1 "$teach" eval "${common[@]}" --jobs 1 --json "$work/e1.json" > /dev/null 2>&1
cmp -s "$work/stdout.md" "$work/e2.md" || { echo "--markdown differs from stdout"; exit 1; }
for t in "Table 1" "Table 2" "Jerk around the transition" "Physical plausibility" "Text faithfulness" "Per text"; do
  grep -q "^$t" "$work/e2.md" || { echo "missing: $t"; exit 1; }
done
/usr/bin/python3 - "$work/e1.json" "$work/e2.json" <<'PY'
import json, math, statistics, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for d in (a, b):
    d.pop("seconds")
assert a == b, "results depend on the number of worker threads"
assert a["pairs"] == 6 and a["samples"] == 1
runs = a["runs"]
# teach and independent: main + no-Slerp with/without alignment; joint: one pass
assert [(r["label"], r["slerp_window"], r["align"]) for r in runs] == [
    ("teach", 8, "full"), ("teach", 0, "full"), ("teach", 0, "none"),
    ("independent", 8, "full"), ("independent", 0, "full"), ("independent", 0, "none"),
    ("joint", 0, "n/a")], runs
def numbers(x):
    if isinstance(x, dict):
        for v in x.values():
            yield from numbers(v)
    elif isinstance(x, list):
        for v in x:
            yield from numbers(v)
    elif isinstance(x, (int, float)) and not isinstance(x, bool):
        yield x
assert all(math.isfinite(v) for v in numbers(a))
for r in runs:
    assert r["sequences"] == 6 and r["APE"]["root"] > 0 and r["transition_distance"] > 0
# Slerp fills the gap: the step across the boundary is smaller than without it
t = {(r["label"], r["slerp_window"], r["align"]): r for r in runs}
assert t[("teach", 8, "full")]["peak_jerk"] < t[("teach", 0, "full")]["peak_jerk"]
f = a["faithfulness"]
assert len(f["texts"]) == 3 and [m["samples"] for m in f["models"]] == [6, 6, 6]
# Per text: every sample is taken for one of the reference texts, the correct ones for its own;
# amplitudes are metres of movement, the real windows' well above zero.
assert len(f["real_amplitude"]) == 3 and all(0.005 < x < 0.5 for x in f["real_amplitude"]), f["real_amplitude"]
for m in f["models"]:
    for t in f["texts"]:
        taken = m["taken_for_per_text"][t]
        assert sum(taken.values()) == f["samples_per_text"] and set(taken) <= set(f["texts"]), (t, taken)
        assert taken.get(t, 0) == m["correct_per_text"][t], (t, taken)
        assert 0 <= m["amplitude_per_text"][t] < 0.5, m["amplitude_per_text"]
    assert sum(m["correct_per_text"].values()) == round(m["top1_all"] * m["samples"])
    held = m["correct_heldout_per_text"]
    assert set(held) <= set(f["texts"]) and sum(held.values()) == round(m["top1_heldout"] * m["heldout_samples"])
    # the standard errors take the texts as the unit (sample std of the per-text rates / sqrt(texts))
    for rates, se in (([m["correct_per_text"][t] / f["samples_per_text"] for t in f["texts"]], m["top1_all_se"]),
                      ([c / f["samples_per_text"] for c in held.values()], m["top1_heldout_se"])):
        want = statistics.stdev(rates) / math.sqrt(len(rates)) if len(rates) > 1 else 0.0
        assert abs(se - want) < 1e-9, (rates, se, want)
# The held-out column's ceiling: one share per held-out text, their mean and standard error.
c = f["real_training_vs_heldout"]
assert len(c["per_text"]) == len(f["heldout_texts"]) and all(0 <= x <= 1 for x in c["per_text"]), c
if c["per_text"]:
    assert abs(c["top1"] - statistics.mean(c["per_text"])) < 1e-12, c
    want = statistics.stdev(c["per_text"]) / math.sqrt(len(c["per_text"])) if len(c["per_text"]) > 1 else 0.0
    assert abs(c["top1_se"] - want) < 1e-9, c
print("eval json ok")
PY

fail() {  # expects a one-line error, exit != 0, no file left
  local out rc
  set +e
  out=$("$teach" eval "$@" --json "$work/bad.json" 2>&1 >/dev/null)
  rc=$?
  set -e
  [ $rc -ne 0 ] || { echo "accepted: $*"; exit 1; }
  [ "$(printf '%s\n' "$out" | grep -c .)" -eq 1 ] || { echo "not one line for $*: $out"; exit 1; }
  case "$out" in "teach: error: "*) ;; *) echo "not a teach error for $*: $out"; exit 1;; esac
  [ ! -e "$work/bad.json" ] || { echo "an output file was left for: $*"; exit 1; }
  echo "ok: $out"
}
m="teach=$models/teach/model.safetensors"
fail --model "$m"
fail --data "$work/ds.npz"
fail --data "$work/ds.npz" --model teach
fail --data "$work/ds.npz" --model "=$models/teach/model.safetensors"
fail --data "$work/ds.npz" --model "teach=$work/none.pt"
fail --data "$work/ds.npz" --model "$m" --model "$m"
fail --data "$work/none.npz" --model "$m"
echo "not a dataset" > "$work/junk.npz"
fail --data "$work/junk.npz" --model "$m"
echo "not a model" > "$work/junk.pt"
fail --data "$work/ds.npz" --model "teach=$work/junk.pt"
fail --data "$work/ds.npz" --model "$m" --split test
fail --data "$work/ds.npz" --model "$m" --samples 0
fail --data "$work/ds.npz" --model "$m" --slerp -1
fail --data "$work/ds.npz" --model "$m" --align sideways
fail --data "$work/ds.npz" --model "$m" --faith-seconds 0
echo "eval end to end: ok"
