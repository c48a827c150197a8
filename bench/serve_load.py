"""Load benchmark of teach serve on 127.0.0.1 (not a test): concurrent clients sending generate
requests of 3 actions, with throughput, latency percentiles, errors, queue rejections when the
queue is made small, and the server's RSS after 100 and after N requests. Prints a markdown
table and appends it to bench/serve_results.jsonl.

Usage (Debian's python3): bench/serve_load.py TEACH_BIN [CLIENTS=16] [REQUESTS_PER_CLIENT=50] [LONG_RUN=5000]
"""
import concurrent.futures
import http.client
import json
import os
import re
import subprocess
import sys
import threading
import time

TEACH = sys.argv[1]
CLIENTS = int(sys.argv[2]) if len(sys.argv) > 2 else 16
PER_CLIENT = int(sys.argv[3]) if len(sys.argv) > 3 else 50
LONG_RUN = int(sys.argv[4]) if len(sys.argv) > 4 else 5000
BODY = json.dumps({"actions": [{"text": "walk", "seconds": 2}, {"text": "dance", "seconds": 2},
                               {"text": "punch/strike", "seconds": 2}], "format": "npz"})


def start(*args):
    p = subprocess.Popen([TEACH, "serve", "--port", "0", *args], stderr=subprocess.PIPE, text=True)
    port = None
    while port is None:
        line = p.stderr.readline()
        if not line:
            raise SystemExit("the server did not start")
        m = re.search(r"listening on http://127\.0\.0\.1:(\d+)", line)
        port = int(m.group(1)) if m else None
    threading.Thread(target=lambda: [None for _ in p.stderr], daemon=True).start()  # drain the log
    return p, port


def rss_mb(pid):
    with open(f"/proc/{pid}/status") as f:
        return int(re.search(r"VmRSS:\s+(\d+) kB", f.read()).group(1)) / 1024


def client(port, n, out):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    for _ in range(n):
        t0 = time.perf_counter()
        try:
            c.request("POST", "/v1/generate", body=BODY, headers={"Content-Type": "application/json"})
            r = c.getresponse()
            r.read()
            out.append((r.status, time.perf_counter() - t0))
        except (OSError, http.client.HTTPException):
            out.append((0, time.perf_counter() - t0))
            c.close()
            c = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    c.close()


def run(port, clients, per_client):
    results = []
    t0 = time.perf_counter()
    with concurrent.futures.ThreadPoolExecutor(clients) as ex:
        for f in [ex.submit(client, port, per_client, results) for _ in range(clients)]:
            f.result()
    wall = time.perf_counter() - t0
    ok = sorted(s for st, s in results if st == 200)
    pct = lambda q: 1000 * ok[min(len(ok) - 1, int(q * len(ok)))] if ok else float("nan")
    return {"requests": len(results), "ok": len(ok), "rejected_503": sum(st == 503 for st, _ in results),
            "errors": sum(st not in (200, 503) for st, _ in results), "wall_s": wall,
            "throughput_rps": len(ok) / wall, "p50_ms": pct(0.50), "p95_ms": pct(0.95), "p99_ms": pct(0.99)}


rows = []
p, port = start()  # the defaults: 2 workers, queue 16
run(port, 2, 5)  # warm up
r = run(port, CLIENTS, PER_CLIENT)
rows.append(dict(r, setting=f"{CLIENTS} clients x {PER_CLIENT}, 2 workers, queue 16"))
p.terminate()
p.wait(30)

p, port = start("--workers", "1", "--queue", "2")
r = run(port, CLIENTS, PER_CLIENT // 5)
rows.append(dict(r, setting=f"{CLIENTS} clients x {PER_CLIENT // 5}, 1 worker, queue 2"))
p.terminate()
p.wait(30)

p, port = start()  # the defaults: 2 workers, queue 16
run(port, 4, 25)  # the first 100 requests
time.sleep(0.5)  # RSS of the idle server (teach serve trims its heap when it goes idle)
rss100 = rss_mb(p.pid)
done = 100
while done < LONG_RUN:
    n = min(LONG_RUN - done, 1000)
    run(port, 4, n // 4)
    done += n // 4 * 4
time.sleep(0.5)
rss_long = rss_mb(p.pid)
p.terminate()
p.wait(30)

print(f"teach serve on 127.0.0.1, requests of 3 actions (6 s of motion, npz), {os.cpu_count()} cores\n")
print("| setting | requests | ok | 503 | errors | throughput (req/s) | p50 ms | p95 ms | p99 ms |")
print("|---|---|---|---|---|---|---|---|---|")
for r in rows:
    print(f"| {r['setting']} | {r['requests']} | {r['ok']} | {r['rejected_503']} | {r['errors']} | "
          f"{r['throughput_rps']:.1f} | {r['p50_ms']:.0f} | {r['p95_ms']:.0f} | {r['p99_ms']:.0f} |")
print(f"\nRSS after 100 requests: {rss100:.1f} MB; after {done}: {rss_long:.1f} MB "
      f"({100 * (rss_long - rss100) / rss100:+.1f} %)")
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "serve_results.jsonl"), "a") as f:
    f.write(json.dumps({"rows": rows, "rss_100_mb": rss100, "rss_after": done, "rss_after_mb": rss_long}) + "\n")
