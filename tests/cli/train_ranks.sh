#!/usr/bin/env bash
# Data-parallel training on this machine (Gloo over 127.0.0.1), through teach-train:
#   equality METHOD  2 ranks x 8 samples give the loss curve of 1 rank x 16 (<= 1e-5 relative)
#                    over 20 steps of configs/METHOD_small.json, dropout 0 (the masks are drawn
#                    per rank, not per sample)
#   fault            rank 1 of 2 SIGKILLed mid-run: rank 0 exits within the timeout with one line
#                    naming rank 1, no partial checkpoint; --resume gives the uninterrupted curve;
#                    a SIGSTOPped (hung) rank is named the same way
#   torchrun         the 2-rank run started by Debian's torchrun gives the --nproc 2 curve
# Usage: train_ranks.sh TEACH_TRAIN_BIN TEACH_BIN SHARED_DIR SOURCE_DIR MODE [METHOD]
set -euo pipefail
train=$1 teach=$2 shared=$3 src=$4 mode=$5 method=${6:-teach}
work=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT
export TEACH_THREADS=1  # 2 cores: one per rank
bvh=$shared/data/mocap/bvh
printf 'file\trig\ttext\n%s\tcmu_max\twalk\n%s\tboxing\tboxing\n%s\tdeepmimic_humanoid3d\twalk\n' \
  "$bvh/cmu_cgspeed_max/131_01.bvh" "$bvh/assimp_boxing/Boxing_Toes.bvh" "$bvh/deepmimic/humanoid3d_walk.bvh" > "$work/labels.tsv"
"$teach" prepare --bvh-labels "$work/labels.tsv" --val-percent 0 --out "$work/data.npz" --quiet >/dev/null 2>&1
common=(train --config "$src/configs/${method}_small.json" --data "$work/data.npz" --quiet --set steps=20
        --set log_every=1 --set checkpoint_every=5 --set model.dropout=0 --set batch_size=16)
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
strip() { sed -E 's/,"seconds":[0-9.e+-]+//' "$1"; }
# Max relative difference of every logged loss of two runs (same steps required).
compare() {
  python3 - "$1" "$2" "$3" <<'PY'
import json, sys
a, b = ([json.loads(l) for l in open(p)] for p in sys.argv[1:3])
assert [x["step"] for x in a] == [y["step"] for y in b], "different steps"
worst = max(abs(x[k] - y[k]) / max(abs(x[k]), 1e-12) for x, y in zip(a, b) for k in x if k not in ("step", "seconds"))
ok = worst <= 1e-5
print(f"{sys.argv[3]}: {len(a)} steps, max relative difference {worst:.3g} ({'<= 1e-5: ok' if ok else '> 1e-5: FAIL'})")
sys.exit(0 if ok else 1)
PY
}
# Starts one rank by torchrun's variables in the background (its pid in $pids).
start_rank() {
  local rank=$1 port=$2 out=$3 timeout=$4
  shift 4
  RANK=$rank WORLD_SIZE=2 LOCAL_RANK=$rank MASTER_ADDR=127.0.0.1 MASTER_PORT=$port \
    "$train" "${common[@]}" --out "$out" --timeout "$timeout" "$@" >/dev/null 2>"$work/rank$rank.err" &
  pids+=($!)
}

case $mode in
  equality)
    "$train" "${common[@]}" --out "$work/one" >/dev/null
    "$train" "${common[@]}" --nproc 2 --out "$work/two" >/dev/null
    compare "$work/one/metrics.jsonl" "$work/two/metrics.jsonl" "$method: 2 ranks x 8 vs 1 rank x 16"
    ;;
  fault)
    "$train" "${common[@]}" --nproc 2 --out "$work/full" >/dev/null
    for sig in KILL STOP; do
      rm -rf "$work/cut"
      port=$(free_port) timeout=5
      start_rank 0 "$port" "$work/cut" $timeout
      r0=${pids[-1]}
      start_rank 1 "$port" "$work/cut" $timeout
      r1=${pids[-1]}
      for _ in $(seq 1 600); do grep -q '"step":12' "$work/cut/metrics.jsonl" 2>/dev/null && break; sleep 0.1; done
      kill -$sig "$r1"
      t0=$(date +%s.%N)
      rc=0
      wait "$r0" || rc=$?
      dt=$(python3 -c "print(f'{$(date +%s.%N) - $t0:.1f}')")
      kill -9 "$r1" 2>/dev/null || true
      err=$(cat "$work/rank0.err")
      [ "$rc" -ne 0 ] || { echo "rank 0 exited 0 after rank 1 got SIG$sig"; exit 1; }
      [ "$(printf '%s\n' "$err" | grep -c '')" -eq 1 ] || { echo "rank 0 printed more than one line:"; echo "$err"; exit 1; }
      [[ "$err" == *"rank 1 of 2"* ]] || { echo "rank 0's line does not name rank 1: $err"; exit 1; }
      python3 -c "import sys; sys.exit(0 if $dt <= $timeout + 5 else 1)" || { echo "rank 0 took $dt s"; exit 1; }
      if ls -a "$work/cut" | grep -q '\.tmp'; then echo "a partial checkpoint was left: $(ls -a "$work/cut")"; exit 1; fi
      echo "SIG$sig to rank 1: rank 0 exited $rc after $dt s (timeout $timeout s): $err"
    done
    "$train" "${common[@]}" --nproc 2 --out "$work/cut" --resume >/dev/null
    if diff <(strip "$work/full/metrics.jsonl") <(strip "$work/cut/metrics.jsonl") >/dev/null; then
      echo "resumed 2-rank curve equals the uninterrupted one ($(wc -l <"$work/full/metrics.jsonl") steps)"
    else
      echo "resumed curve differs"; diff <(strip "$work/full/metrics.jsonl") <(strip "$work/cut/metrics.jsonl") | head -4; exit 1
    fi
    ;;
  torchrun)
    "$train" "${common[@]}" --nproc 2 --out "$work/nproc" >/dev/null
    # --redirects/--tee/--log_dir: Debian's torchrun 1.13 crashes on Python 3.11 without them.
    torchrun --nnodes 1 --nproc_per_node 2 --master_addr 127.0.0.1 --master_port "$(free_port)" \
      --redirects 1 --tee 1 --log_dir "$work/torchrun_logs" --no_python "$train" "${common[@]}" --out "$work/torchrun" \
      >/dev/null 2>"$work/torchrun.err" || { echo "torchrun failed:"; grep -h "error" "$work/torchrun.err" "$work"/torchrun_logs/*/*/*/*.log | head -5; exit 1; }
    compare "$work/nproc/metrics.jsonl" "$work/torchrun/metrics.jsonl" "$method: torchrun vs --nproc 2"
    ;;
  *) echo "train_ranks.sh: unknown mode $mode"; exit 2 ;;
esac
