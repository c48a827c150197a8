#!/usr/bin/python3
"""bench/results.jsonl (bench/run.sh) -> the markdown of bench/RESULTS.md, on stdout; the "Video
rendering" section comes from bench/render_results.jsonl (bench/render.sh) when it is there.
Usage: make_table.py RESULTS.jsonl TEACH_BIN  |  make_table.py --render RENDER_RESULTS.jsonl"""
import datetime
import json
import os
import subprocess
import sys


def render_section(path):
    """The markdown of the "Video rendering" section from bench/render.sh's rows."""
    rr = [json.loads(l) for l in open(path) if l.strip()]
    cpu_name = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    n_cores = sum(1 for l in open("/proc/cpuinfo") if l.startswith("processor"))
    out = ["## Video rendering (`teach render` of the 64 s example: 16 actions of 4 s, 1,920 frames of 640x480)\n",
           f"Measured {datetime.date.fromtimestamp(os.path.getmtime(path))} by `bench/render.sh` on {cpu_name}, "
           f"{n_cores} cores (shared with other work: compare CPU seconds more than wall). Wall and CPU (user + sys, "
           "ffmpeg included) are medians; drawing = `teach render` with ffmpeg replaced by a reader that discards "
           "the frames; encoding = Debian's ffmpeg alone on the same frames from /dev/shm. "
           "baseline = the renderer before issue 25 (one thread, every part of every frame drawn, BGRA piped, "
           "`-preset medium`).\n",
           "| binary | render wall (s) | render CPU (s) | frames/s | drawing wall (s) | drawing CPU (s) | "
           "encoding CPU (s) | MP4 (KB) | piped (MB) |",
           "|---|---|---|---|---|---|---|---|---|"]
    enc = {r["setting"]: r for r in rr if r["mode"] == "encoder"}
    for r in sorted((r for r in rr if r["mode"] == "render"), key=lambda r: r["binary"] != "baseline"):
        e = enc.get("-preset medium -crf 18 (before)" if r["binary"] == "baseline" else r.get("encoder", ""))
        e_cpu = f"{e['time']['cpu']:.1f}" if e else "-"
        out.append(f"| {r['binary']} | {r['render']['wall']:.2f} | {r['render']['cpu']:.1f} | "
                   f"{r['frames'] / r['render']['wall']:.0f} | {r['draw']['wall']:.2f} | {r['draw']['cpu']:.1f} | "
                   f"{e_cpu} | {r['mp4_bytes'] // 1024} | {r['pipe_bytes'] / 2**20:.0f} |")
    runs = {r["binary"]: r for r in rr if r["mode"] == "render"}
    if "baseline" in runs and "current" in runs:
        b, c = runs["baseline"], runs["current"]
        out += ["", f"Speed-up of the current renderer over the baseline: {b['render']['wall'] / c['render']['wall']:.2f}x "
                    f"wall, {b['render']['cpu'] / c['render']['cpu']:.2f}x CPU."]
    for p in (r for r in rr if r["mode"] == "pixels"):
        out += ["", f"Frames against the baseline's (all {p['frames']:,}, BGRA as drawn): "
                    f"{100 * (1 - p['differing'] / p['pixels']):.2f} % of pixels identical; the others differ by "
                    f"{p['mean_levels_differing']:.2f} levels on average (largest channel), {p['over_4_levels']:,} "
                    f"pixels by more than 4, at most {p['max_levels']} (frame {p['max_frame']}): the floor grid "
                    "and the root's path, now drawn without cairo (`docs/images/render_before_after.png`: before | "
                    "after | difference x20)."]
    if enc:
        out += ["", "libx264 on the drawn frames (yuv420p from the pipe; SSIM against them):\n",
                "| settings | wall (s) | CPU (s) | MP4 (KB) | SSIM |", "|---|---|---|---|---|"]
        for name, e in enc.items():
            out.append(f"| `{name}` | {e['time']['wall']:.2f} | {e['time']['cpu']:.1f} | {e['bytes'] // 1024} | "
                       f"{e['ssim']:.4f} |")
    return "\n".join(out) + "\n"


if sys.argv[1] == "--render":
    print(render_section(sys.argv[2]), end="")
    sys.exit(0)

rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
version = subprocess.run([sys.argv[2], "--version"], capture_output=True, text=True).stdout.strip().splitlines()
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
cores = sum(1 for l in open("/proc/cpuinfo") if l.startswith("processor"))
torch_version = next((r["torch"] for r in rows if "torch" in r), "?")
ms = lambda s: f"{1e3 * s['median']:.1f} [{1e3 * s['p25']:.1f}-{1e3 * s['p75']:.1f}]"


def find(**kw):
    for r in rows:
        if all(r.get(k) == v for k, v in kw.items()):
            return r
    return None


print("# Benchmarks\n")
print(f"Measured {datetime.date.today()} by `bench/run.sh` (Release build). Machine: {cpu}, {cores} cores; "
      + "; ".join(version) + f"; PyTorch {torch_version} (Debian). Every case in its own process, 2 threads; medians "
      f"[p25-p75] over {next(r for r in rows if r['mode'] == 'gen')['model']['runs']} runs after 2 warm-up runs. "
      "Timings on these shared 2-core VMs drift 10-20 % within minutes and now and then double for a few ms "
      "(the second vCPU goes missing): compare within a row, not across tables.\n")

# GEMM backends.
gemm = next(r for r in rows if r["mode"] == "gemm")["rows"]
backends = []
for g in gemm:
    if g["backend"] not in backends:
        backends.append(g["backend"])
shapes = []
for g in gemm:
    if (g["m"], g["k"], g["n"]) not in shapes:
        shapes.append((g["m"], g["k"], g["n"]))
gf = {(g["backend"], g["threads"], g["m"], g["k"], g["n"]): g["gflops"] for g in gemm}
best_peak = max(v for (b, t, m, k, n), v in gf.items() if t == 2 and (m, k, n) == (1024, 1024, 1024))
best_backend = max(backends, key=lambda b: gf.get((b, 2, 1024, 1024, 1024), 0))
for threads in (2, 1):
    print(f"## GEMM backends, float32, {threads} thread{'s' if threads > 1 else ''} (GFLOP/s; C = A W^T, M x K x N)\n")
    print("| M x K x N | " + " | ".join(backends) + " |")
    print("|---" * (len(backends) + 1) + "|")
    for s in shapes:
        vals = [gf.get((b, threads, *s)) for b in backends]
        top = max(v for v in vals if v)
        print(f"| {s[0]} x {s[1]} x {s[2]} | " + " | ".join(("**%.0f**" if v == top else "%.0f") % v if v else "n/a" for v in vals) + " |")
    print()
mm = {g["backend"]: g for g in gemm if g["threads"] == 2 and (g["m"], g["k"], g["n"]) == (60, 256, 768)}
if "onednn-matmul" in mm:
    print(f"oneDNN's matmul runs `{mm['onednn-matmul'].get('impl', '?')}`; creating its primitive took "
          f"{mm['onednn-matmul'].get('create_ms', 0):.2f} ms for this shape (once per shape and thread count; TEACH's "
          "action lengths make new shapes all the time). ")
print(f"Best 1024^3 peak on 2 threads: {best_peak:.0f} GFLOP/s ({best_backend}); the percentages below are of it.\n")

for size, title in (("small", "shipped models (small config: d 128, 2 layers)"),
                    ("paper", "paper-size config (d 256, ff 1024, 6 layers; random weights)")):
    print(f"## Generation, {title}\n")
    print("K actions of 2 s (60 frames each). Stages in ms: text = Universal Sentence Encoder Lite on the K texts "
          "(cache cleared); model = the transformer passes of forward_seq; post = inversion, alignment, Slerp, FK; "
          "export = npz + BVH + GLB. The model time of the core (torch-free, teach), teach-train's LibTorch modules and "
          "PyTorch eager is measured on the same weights and the same synthetic 8-token text features; "
          "speed-up = their time / the core's. PyTorch tuned = run with the glibc allocator settings teach uses itself.\n")
    print("| method | K | frames | text | model | post | export | total | model GFLOP/s | % of best peak | LibTorch | speed-up | "
          "PyTorch | speed-up | PyTorch tuned | speed-up | peak RSS (MB) core / LibTorch / PyTorch |")
    print("|---" * 17 + "|")
    for method in ("teach", "joint"):
        for k in (1, 2, 4, 8, 16, 32):
            c = find(mode="gen", size=size, method=method, k=k, impl="core", synthetic_text=False)
            s = find(mode="gen", size=size, method=method, k=k, impl="core", synthetic_text=True)
            lt = find(mode="gen", size=size, method=method, k=k, impl="libtorch")
            p = find(mode="gen", size=size, method=method, k=k, impl="pytorch")
            pt = find(mode="gen", size=size, method=method, k=k, impl="pytorch_tuned")
            if not c or not s:
                continue
            total = c["text"]["median"] + c["model"]["median"] + c["post"]["median"] + c["export"]["median"]
            flops = s["flops"] / s["model"]["median"]
            sp = lambda o: f"{o['model']['median'] / s['model']['median']:.2f}x" if o else "n/a"
            print(f"| {method} | {k} | {c['frames']} | {ms(c['text'])} | {ms(c['model'])} | {ms(c['post'])} | {ms(c['export'])} | "
                  f"{1e3 * total:.1f} | {flops / 1e9:.0f} | {100 * flops / (best_peak * 1e9):.0f} % | "
                  f"{ms(lt['model']) if lt else 'n/a'} | {sp(lt)} | {ms(p['model']) if p else 'n/a'} | {sp(p)} | "
                  f"{ms(pt['model']) if pt else 'n/a'} | {sp(pt)} | "
                  f"{c['peak_rss_mb']:.0f} / {lt['peak_rss_mb']:.0f} / {p['peak_rss_mb']:.0f} |")
    print()
    dec = [r for r in rows if r["mode"] == "decoder" and r.get("size") == size]
    if dec:
        print(f"Decoder alone ({size}, one action; layer 0's self-attention block is cached per length, so its "
              "FLOPs are left out of the executed count):\n")
        print("| frames | time (ms) | executed GFLOP/s | % of best GEMM peak |\n|---|---|---|---|")
        for d in dec:
            g = d["flops"] / d["time"]["median"] / 1e9
            print(f"| {d['frames']} | {ms(d['time'])} | {g:.0f} | {100 * g / best_peak:.0f} % |")
        print()

procs = [r for r in rows if r["mode"] == "process"]
if procs:
    print("## Whole processes (wall time median of 10 with a warm page cache, hyperfine; peak RSS median of 10)\n")
    print("| command | binary | wall (ms) [min-max] | peak RSS (MB) |\n|---|---|---|---|")
    names = {"version": "`teach --version`", "generate": "`teach generate walk 3 punch/strike 2 walk 3 -f npz`"}
    for r in procs:
        w = r["wall"]
        print(f"| {names[r['case']]} | {r['binary']} | {1e3 * w['median']:.1f} [{1e3 * w['min']:.1f}-{1e3 * w['max']:.1f}] | {r['peak_rss_mb']:.0f} |")
    print()

print("## Training step (batch 16, ~100 frames, AdamW): teach-train (LibTorch) and PyTorch eager\n")
print("| size | kind | parameters | LibTorch (s) | PyTorch (s) | LibTorch / PyTorch |\n|---|---|---|---|---|---|")
for size in ("small", "paper"):
    for kind in ("teach", "temos"):
        c = find(mode="train", size=size, kind=kind, impl="libtorch")
        p = find(mode="train", size=size, kind=kind, impl="pytorch")
        if c and p:
            print(f"| {size} | {kind} | {c['parameters']:,} | {c['step']['median']:.3f} | {p['step']['median']:.3f} | "
                  f"{c['step']['median'] / p['step']['median']:.2f} |")

render_rows = os.path.join(os.path.dirname(os.path.abspath(sys.argv[1])), "render_results.jsonl")
if os.path.exists(render_rows):
    print()
    print(render_section(render_rows), end="")
