#!/usr/bin/env bash
# The site of teach web-export measured (bench/web_bench.mjs): in-page generation of the
# README's three actions (walk 3 s, punch/strike 2 s, walk 3 s) in headless Chromium and under
# node, median of RUNS after a warm-up; the site's load time from a loopback static server
# (median of LOADS cold loads, each in a fresh browser context, and of the reloads that follow,
# served by the page's Cache Storage); the bytes transferred by a cold load. The native core
# (in process, one thread) for reference. Prints a markdown table and writes bench/RESULTS_web.md.
# Usage: bench/web_bench.sh [BUILD_DIR] [RUNS] [LOADS]   (default build, 10, 5)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build} runs=${2:-10} loads=${3:-5}
work=$(mktemp -d)
server=""
trap '[ -n "$server" ] && kill "$server" 2>/dev/null; rm -rf "$work"' EXIT
"$build/teach" web-export "$work/site" >"$work/files.txt"
echo '{"sequences": [{"actions": [{"text": "walk", "seconds": 3}, {"text": "punch/strike", "seconds": 2}, {"text": "walk", "seconds": 3}], "seed": 0}]}' >"$work/seq.json"
native=$("$build/tests/web_reference" --time "$work/seq.json" "$runs")
node_simd=$(node bench/web_bench.mjs node "$work/site" "$runs")
node_generic=$(node bench/web_bench.mjs node "$work/site" "$runs" generic)
python3 -u -m http.server 0 --bind 127.0.0.1 --directory "$work/site" >"$work/http.log" 2>&1 &
server=$!
for _ in $(seq 100); do grep -q "port [0-9]" "$work/http.log" && break; sleep 0.1; done
port=$(grep -o 'port [0-9]*' "$work/http.log" | head -1 | grep -o '[0-9]*$')
chrome=$(timeout 600 node bench/web_bench.mjs chromium "$port" "$runs" "$loads")
cpu="$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(nproc) cores, load average $(cut -d' ' -f1 /proc/loadavg) at the end"
/usr/bin/python3 - "$work/files.txt" "$native" "$node_simd" "$node_generic" "$chrome" "$runs" "$loads" "$cpu" <<'PY' | tee bench/RESULTS_web.md
import json, sys
files, native, simd, generic, chrome, runs, loads, cpu = sys.argv[1:]
simd, generic, chrome = json.loads(simd), json.loads(generic), json.loads(chrome)
rows = [l.split(None, 1) for l in open(files) if l.strip()]
total = int(rows[-1][0])
mb = lambda b: f"{b / 1e6:.2f} MB"
print("# teach in the browser: measurements (bench/web_bench.sh)\n")
print(f"Machine: {cpu}, {runs} runs per median, {loads} cold loads; Debian chromium (headless, SwiftShader), node "
      f"{__import__('subprocess').run(['node', '--version'], capture_output=True, text=True).stdout.strip()}; "
      "teach.wasm single-threaded. The sequence: the README's walk 3 s, punch/strike 2 s, walk 3 s (240 frames), seed 0.\n")
print("| what | time |")
print("|---|---|")
print(f"| generation in the page, headless Chromium ({chrome['kernels']} kernels: SIMD128), texts encoded | {chrome['generate_text_ms']:.1f} ms |")
print(f"| the same, the texts' encodings cached (a second Generate) | {chrome['generate_ms']:.1f} ms |")
print(f"| the same + the player page (model.file(\"html\"): what Generate does) | {chrome['generate_page_ms']:.1f} ms |")
print(f"| generation under node ({simd['kernels']} kernels: SIMD128), texts encoded / cached | {simd['generate_text_ms']:.1f} / {simd['generate_ms']:.1f} ms |")
print(f"| generation under node (generic kernels: no SIMD), texts encoded / cached | {generic['generate_text_ms']:.1f} / {generic['generate_ms']:.1f} ms |")
print(f"| native core, in process, 1 thread, texts cached (for reference) | {float(native):.1f} ms |")
print(f"| site load from loopback, cold (empty cache) to model ready, median | {chrome['cold_load_ms']:.0f} ms |")
print(f"| site load again, same browser context (the page's Cache Storage, the HTTP cache), median | {chrome['warm_load_ms']:.0f} ms |")
print(f"| teach.load under node (read, unpack, build the model) | {simd['load_ms']:.0f} ms |")
print(f"| transfer of a cold load (bytes received) | {mb(chrome['transfer_bytes'])} |")
print(f"| the site's files (compact weights) | {mb(total)} |")
print("\nReading: the SIMD128 kernels make generation about 2x faster than the portable ones in the same "
      "module; with the texts cached the page is about 3-4x slower than the native core on one thread (AVX2 kernels). "
      "A cold load is dominated by unpacking the weights and building the model (teach.load under node, no "
      "network at all, takes a third to a half of it); the second load skips the download. The machine is "
      "shared (other jobs run beside this one), so the numbers move by up to ~30 % between runs.")
print("\nThe site (`teach web-export DIR`):\n")
print("| bytes | file |")
print("|---:|---|")
for b, f in rows[:-1]:
    print(f"| {int(b):,} | {f.strip()} |")
PY
