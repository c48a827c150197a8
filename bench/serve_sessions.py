"""Load benchmark of teach serve's live sessions on 127.0.0.1 (not a test): S sessions open at
once, C clients each appending a 2 s action to its share of them in turn for R rounds; append
latency percentiles, errors, and the server's RSS before the sessions, with them open, and per
session. Prints a markdown table.

Usage (Debian's python3): bench/serve_sessions.py TEACH_BIN [SESSIONS=64] [CLIENTS=8] [ROUNDS=8]
"""
import concurrent.futures
import http.client
import json
import re
import subprocess
import sys
import threading
import time

TEACH = sys.argv[1]
SESSIONS = int(sys.argv[2]) if len(sys.argv) > 2 else 64
CLIENTS = int(sys.argv[3]) if len(sys.argv) > 3 else 8
ROUNDS = int(sys.argv[4]) if len(sys.argv) > 4 else 8
TEXTS = ["walk", "turn around", "jump", "wave hello", "stand still", "run", "squat", "kick"]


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
        return int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1)) / 1024


def post(conn, path, body):
    conn.request("POST", path, body=json.dumps(body), headers={"Content-Type": "application/json"})
    r = conn.getresponse()
    data = r.read()
    return r.status, data


def main():
    p, port = start("--max-sessions", str(SESSIONS), "--workers", "2", "--queue", "64")
    try:
        time.sleep(0.5)
        rss0 = rss_mb(p.pid)
        c = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        ids = []
        for k in range(SESSIONS):
            s, b = post(c, "/v1/sessions", {"seed": k})
            assert s == 201, b
            ids.append(json.loads(b)["id"])
        lat, errors = [], []
        lock = threading.Lock()

        def client(w):
            conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
            mine = ids[w::CLIENTS]
            for r in range(ROUNDS):
                for i, sid in enumerate(mine):
                    t0 = time.perf_counter()
                    s, b = post(conn, f"/v1/sessions/{sid}/actions",
                                {"actions": [{"text": TEXTS[(r + i) % len(TEXTS)], "seconds": 2}]})
                    dt = time.perf_counter() - t0
                    with lock:
                        lat.append(dt)
                        if s != 200:
                            errors.append((s, b[:200]))

        t0 = time.perf_counter()
        with concurrent.futures.ThreadPoolExecutor(CLIENTS) as ex:
            list(ex.map(client, range(CLIENTS)))
        wall = time.perf_counter() - t0
        rss1 = rss_mb(p.pid)
        lat.sort()
        q = lambda x: lat[min(len(lat) - 1, int(x * (len(lat) - 1) + 0.5))] * 1e3
        print(f"| sessions | clients | appends | errors | append p50 (ms) | p90 | p99 | max | appends/s | RSS before (MB) | RSS with the sessions (MB) | per session (MB, {ROUNDS} actions = {2 * ROUNDS} s each) |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        print(f"| {SESSIONS} | {CLIENTS} | {len(lat)} | {len(errors)} | {q(0.5):.1f} | {q(0.9):.1f} | {q(0.99):.1f} | "
              f"{lat[-1] * 1e3:.1f} | {len(lat) / wall:.0f} | {rss0:.0f} | {rss1:.0f} | {(rss1 - rss0) / SESSIONS:.2f} |")
        if errors:
            print("errors:", errors[:3])
    finally:
        p.kill()


main()
