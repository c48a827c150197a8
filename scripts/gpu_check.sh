#!/usr/bin/env bash
# On a machine with an NVIDIA GPU and a CUDA PyTorch: builds teach-train against that
# PyTorch's LibTorch (build-gpu/), trains 50 steps of the small and the paper TEACH config on
# the three-clip fixture on cuda and on cpu, compares the first-step losses (<= 1e-4 relative,
# fp32), reports steps/s for fp32 and bf16 on cuda, and generates with the cuda model through
# the torch-free teach. Not run in CI (no GPU there).
# Usage: scripts/gpu_check.sh [STEPS] (SHARED=../shared, PYTHON=python3)
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-50} shared=${SHARED:-../shared} py=${PYTHON:-python3}
say() { echo "gpu_check: $*"; }
command -v nvidia-smi >/dev/null || { say "no nvidia-smi: not a GPU machine"; exit 1; }
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader
"$py" - <<'PY' || exit 1
import sys, torch
print(f"gpu_check: PyTorch {torch.__version__}, CUDA {torch.version.cuda}, available {torch.cuda.is_available()}")
if not torch.cuda.is_available():
    sys.exit("gpu_check: this PyTorch sees no CUDA device")
# teach's own libraries use the C++11 ABI; a LibTorch built with the old one cannot link with them.
if not torch._C._GLIBCXX_USE_CXX11_ABI:
    sys.exit("gpu_check: this PyTorch's LibTorch uses the pre-C++11 ABI; use a cxx11-ABI build (pip wheels from 2.7 on)")
PY
torch_dir=$("$py" -c 'import torch.utils; print(torch.utils.cmake_prefix_path)')/Torch
say "configuring build-gpu against $torch_dir"
cmake -S . -B build-gpu -DCMAKE_BUILD_TYPE=Release -DTorch_DIR="$torch_dir" -DTEACH_BUILD_TESTS=OFF \
  -DTEACH_BUILD_BENCH=OFF >/dev/null
cmake --build build-gpu -j"$(nproc)" --target teach_cli teach_train_cli >/dev/null
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
bvh=$shared/data/mocap/bvh
printf 'file\trig\ttext\n%s\tcmu_max\twalk\n%s\tboxing\tboxing\n%s\tdeepmimic_humanoid3d\twalk\n' \
  "$bvh/cmu_cgspeed_max/131_01.bvh" "$bvh/assimp_boxing/Boxing_Toes.bvh" "$bvh/deepmimic/humanoid3d_walk.bvh" > "$work/labels.tsv"
build-gpu/teach prepare --bvh-labels "$work/labels.tsv" --val-percent 0 --out "$work/data.npz" --quiet >/dev/null
status=0
for cfg in small paper; do
  for run in "cuda fp32" "cpu fp32" "cuda bf16"; do
    read -r device precision <<<"$run"
    out=$work/$cfg-$device-$precision
    build-gpu/teach-train train --config "configs/teach_$cfg.json" --data "$work/data.npz" --quiet --device "$device" \
      --precision "$precision" --set steps="$steps" --set log_every=1 --out "$out" >/dev/null
    rate=$("$py" -c "import json; r=[json.loads(l) for l in open('$out/metrics.jsonl') if 'total' in l]; \
print(f'{(len(r) - 2) / (r[-1][\"seconds\"] - r[0][\"seconds\"]):.2f}')")
    say "$cfg $device $precision: $rate steps/s (steps 1..$((steps - 1)))"
  done
  "$py" - "$work/$cfg-cuda-fp32/metrics.jsonl" "$work/$cfg-cpu-fp32/metrics.jsonl" "$cfg" <<'PY' || status=1
import json, sys
a, b = (json.loads(open(p).readline()) for p in sys.argv[1:3])
worst = max(abs(a[k] - b[k]) / max(abs(b[k]), 1e-12) for k in a if k not in ("step", "seconds"))
print(f"gpu_check: {sys.argv[3]}: first-step losses cuda vs cpu (fp32): max relative difference {worst:.3g}",
      "ok" if worst <= 1e-4 else "FAIL (> 1e-4)")
sys.exit(0 if worst <= 1e-4 else 1)
PY
  build-gpu/teach generate walk 3 "turn around" 2 --model "$work/$cfg-cuda-fp32/model.safetensors" -o "$work/$cfg.npz" >/dev/null
  say "$cfg: generated with the cuda-trained model through the torch-free teach: $(du -h "$work/$cfg.npz" | cut -f1)"
done
# A CUDA checkpoint resumes on CPU.
build-gpu/teach-train train --config configs/teach_small.json --data "$work/data.npz" --quiet --device cpu \
  --set steps=$((steps + 2)) --set log_every=1 --out "$work/small-cuda-fp32" --resume >/dev/null
say "the cuda checkpoint resumed on cpu"
exit $status
