#!/usr/bin/env bash
# Times the cases a fix changed with an older revision and with this tree, alternating the two
# binaries case by case on the same machine, and writes bench/before_after.jsonl (make_table.py
# prints it in RESULTS.md). The old revision is built in Release in a temporary git worktree.
# Usage: bench/before_after.sh REV [RUNS]    (AFTER_BUILD=... reuses this tree's Release build)
set -euo pipefail
cd "$(dirname "$0")/.."
rev=$(git rev-parse --short "${1:?usage: bench/before_after.sh REV [RUNS]}")
runs=${2:-10}
export TEACH_THREADS=${TEACH_THREADS:-2}
old=/tmp/teach-before-$rev
after=${AFTER_BUILD:-build-release}
release() { cmake -S "$1" -B "$2" -DCMAKE_BUILD_TYPE=Release -DTEACH_BUILD_TESTS=OFF -DTEACH_BUILD_BENCH=ON >/dev/null
            flock /tmp/teach-build.lock cmake --build "$2" -j2 --target bench_generate >/dev/null; }
[ -d "$old" ] || git worktree add --detach "$old" "$rev" >/dev/null
release "$old" "$old/build"
[ -n "${AFTER_BUILD:-}" ] || release . "$after"
py=/usr/bin/python3
raw=bench/before_after.jsonl
: > "$raw.tmp"
one() {  # which binary args...
  local which=$1 bin; shift
  if [ "$which" = before ]; then bin=$old/build/bench/bench_generate; else bin=$after/bench/bench_generate; fi
  local r; r=$("$bin" "$@")
  "$py" -c 'import json,sys; d=json.loads(sys.argv[1]); d.update(json.loads(sys.argv[2])); print(json.dumps(d))' \
    "$r" "{\"which\":\"$which\",\"rev\":\"$([ "$which" = before ] && echo "$rev" || git rev-parse --short HEAD)\",\"src\":\"$3\"}" >> "$raw.tmp"
  tail -1 "$raw.tmp" | cut -c1-120 >&2
}
for k in 8 16 32; do
  for w in before after; do one $w gen --model models/joint/model.pt --k $k --runs "$runs" --synthetic-text; done
done
for k in 16 32; do
  for w in before after; do one $w gen --config configs/joint_paper.json --k $k --runs "$runs" --synthetic-text; done
done
for w in before after; do one $w gen --model models/teach/model.pt --k 32 --runs "$runs" --synthetic-text; done
for w in before after; do one $w gen --config configs/teach_paper.json --k 32 --runs "$runs" --synthetic-text; done
for src in "--model models/teach/model.pt" "--model models/joint/model.pt" "--config configs/teach_paper.json"; do
  # shellcheck disable=SC2086
  for w in before after; do one $w train $src --runs 5; done
done
mv "$raw.tmp" "$raw"
echo "wrote $raw" >&2
