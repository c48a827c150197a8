#!/usr/bin/python3
"""bench/results.jsonl (bench/run.sh) -> the markdown of bench/RESULTS.md, on stdout.
Usage: make_table.py RESULTS.jsonl TEACH_BIN"""
import datetime
import json
import os
import subprocess
import sys

rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
version = subprocess.run([sys.argv[2], "--version"], capture_output=True, text=True).stdout.strip().splitlines()
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
cores = sum(1 for l in open("/proc/cpuinfo") if l.startswith("processor"))
gemm = next(r for r in rows if r["mode"] == "gemm")
peak = gemm["sizes"][0]["gflops"] * 1e9
ms = lambda s: f"{1e3 * s['median']:.1f} [{1e3 * s['p25']:.1f}-{1e3 * s['p75']:.1f}]"

print("# Benchmarks\n")
print(f"Measured {datetime.date.today()} by `bench/run.sh` (Release build). Machine: {cpu}, {cores} cores; "
      + "; ".join(version) + ". Every case in its own process; medians [p25-p75] over "
      f"{next(r for r in rows if r['mode'] == 'gen')['model']['runs']} runs after 2 warm-up runs.\n")
print("## Matrix multiply (float32, at::mm)\n\n| m x k x n | GFLOP/s |\n|---|---|")
for s in gemm["sizes"]:
    print(f"| {s['m']} x {s['k']} x {s['n']} | {s['gflops']:.1f} |")
print(f"\nThe peak used below is the 1024^3 product: {peak / 1e9:.1f} GFLOP/s. The model's own products "
      "(60 frames x 128-1024) reach only a fraction of it.\n")

def find(**kw):
    for r in rows:
        if all(r.get(k) == v for k, v in kw.items()):
            return r
    return None

for size, title in (("small", "shipped models (small config: d 128, 2 layers)"), ("paper", "paper-size config (d 256, ff 1024, 6 layers; random weights)")):
    print(f"## Generation, {title}\n")
    print("K actions of 2 s (60 frames each). Stages in ms: text = Universal Sentence Encoder Lite on the K texts "
          "(cache cleared); model = the transformer passes (forward_seq's decode); post = feature inversion, "
          "alignment, Slerp, FK; export = npz + BVH + GLB files. FLOP/s = counted model FLOPs / model time. "
          "PyTorch = the same model and weights in eager PyTorch, model only, with synthetic 8-token text "
          "features (C++ model time with the same input in the ratios); tuned = PyTorch run with the glibc "
          "allocator settings that teach applies to itself.\n")
    print("| method | K | frames | text | model | post | export | total | model GFLOP/s | % of peak | PyTorch model | C++ / PyTorch | PyTorch tuned | C++ / tuned | peak RSS (MB) C++ / PyTorch |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for method in ("teach", "joint"):
        for k in (1, 2, 4, 8, 16, 32):
            c = find(mode="gen", size=size, method=method, k=k, impl="cpp", synthetic_text=False)
            s = find(mode="gen", size=size, method=method, k=k, impl="cpp", synthetic_text=True)
            p = find(mode="gen", size=size, method=method, k=k, impl="pytorch")
            pt = find(mode="gen", size=size, method=method, k=k, impl="pytorch_tuned")
            if not c:
                continue
            total = c["text"]["median"] + c["model"]["median"] + c["post"]["median"] + c["export"]["median"]
            flops = c["flops"] / c["model"]["median"]
            ratio = s["model"]["median"] / p["model"]["median"] if s and p else float("nan")
            print(f"| {method} | {k} | {c['frames']} | {ms(c['text'])} | {ms(c['model'])} | {ms(c['post'])} | {ms(c['export'])} | "
                  f"{1e3 * total:.1f} | {flops / 1e9:.2f} | {100 * flops / peak:.1f} % | {ms(p['model']) if p else 'n/a'} | "
                  f"{ratio:.2f} | {ms(pt['model']) if pt else 'n/a'} | "
                  f"{s['model']['median'] / pt['model']['median'] if s and pt else float('nan'):.2f} | "
                  f"{c['peak_rss_mb']:.0f} / {p['peak_rss_mb']:.0f} |")
    print()

print("## Export by format (shipped TEACH model, real text)\n")
print("| K | frames | npz | BVH | GLB | all, per frame (us) |\n|---|---|---|---|---|---|")
for k in (1, 2, 4, 8, 16, 32):
    c = find(mode="gen", size="small", method="teach", k=k, impl="cpp", synthetic_text=False)
    if c and "export_npz" in c:
        print(f"| {k} | {c['frames']} | {ms(c['export_npz'])} | {ms(c['export_bvh'])} | {ms(c['export_glb'])} | "
              f"{1e6 * c['export']['median'] / c['frames']:.1f} |")
print()

print("## One training step (batch 16, ~100 frames: TEACH 50 + 50, Joint 100; AdamW)\n")
print("| config | method | parameters | C++ (s) | PyTorch (s) | C++ / PyTorch | peak RSS (MB) C++ / PyTorch |\n|---|---|---|---|---|---|---|")
for size in ("small", "paper"):
    for kind, method in (("teach", "teach"), ("temos", "joint")):
        c = find(mode="train", size=size, kind=kind, impl="cpp")
        p = find(mode="train", size=size, kind=kind, impl="pytorch")
        if c and p:
            print(f"| {size} | {method} | {c['parameters']:,} | {c['step']['median']:.3f} [{c['step']['p25']:.3f}-{c['step']['p75']:.3f}] | "
                  f"{p['step']['median']:.3f} [{p['step']['p25']:.3f}-{p['step']['p75']:.3f}] | {c['step']['median'] / p['step']['median']:.2f} | "
                  f"{c['peak_rss_mb']:.0f} / {p['peak_rss_mb']:.0f} |")

ev = {r["jobs"]: r["seconds"] for r in rows if r["mode"] == "eval"}
if ev:
    print("\n## Waste found and fixed\n")
    print("| what | before | after |\n|---|---|---|")
    print(f"| `teach eval` on 30 pairs (3 runs each): 1 worker x 2 torch threads (before) vs 2 workers x 1 thread "
          f"(the default now) | {ev[1]:.1f} s | {ev[2]:.1f} s |")

# bench/before_after.sh: an older revision and this one, alternated case by case.
ba_path = os.path.join(os.path.dirname(sys.argv[1]), "before_after.jsonl")
ba = [json.loads(l) for l in open(ba_path) if l.strip()] if os.path.exists(ba_path) else []
if ba:
    revs = {r["which"]: r["rev"] for r in ba}
    print(f"\n### Attention, allocator and export fixes: {revs['before']} (before) vs {revs['after']} (after)\n")
    print("`bench/before_after.sh` timed both Release builds one case after the other (synthetic 8-token text "
          "input, as in the PyTorch comparison).\n")
    print("| case | stage | before (ms) | after (ms) | before / after |\n|---|---|---|---|---|")
    size = lambda r: "paper" if "paper" in r["src"] else "small"
    pairs = [(ba[i], ba[i + 1]) for i in range(0, len(ba) - 1, 2) if ba[i]["which"] == "before" and ba[i + 1]["which"] == "after"]
    for b, a in pairs:
        if b["mode"] == "gen":
            case = f"{size(b)} {b['method']}, K = {b['k']} ({b['frames']} frames)"
            stages = [("model", "model"), ("export", "export (npz + BVH + GLB)")]
        else:
            case = f"{size(b)} {'teach' if b['kind'] == 'teach' else 'temos'}, training step"
            stages = [("step", "step")]
        for key, name in stages:
            print(f"| {case} | {name} | {ms(b[key])} | {ms(a[key])} | {b[key]['median'] / a[key]['median']:.2f} |")
