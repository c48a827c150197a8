"""teach serve over loopback: every endpoint and format, responses read back by numpy, the glTF
validator and byte comparison with `teach generate`; a table of malformed and hostile requests
(each its documented 4xx and a JSON error, the server still healthy after each); overload (503
with Retry-After), the token, CORS, and SIGTERM with a request in flight.

Run with Debian's python3 (numpy): api_test.py TEACH_BIN SOURCE_DIR. Every request has a timeout
and the servers are killed at exit, so the test cannot hang.
"""
import concurrent.futures
import http.client
import io
import json
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

TEACH, SRC = sys.argv[1], sys.argv[2]
servers = []


def start(*args):
    """Starts teach serve on a free port; returns (process, port, log lines list)."""
    p = subprocess.Popen([TEACH, "serve", "--port", "0", *args], stderr=subprocess.PIPE, text=True)
    servers.append(p)
    lines = []
    port = None
    deadline = time.time() + 60
    while time.time() < deadline:
        line = p.stderr.readline()
        if not line:
            break
        lines.append(line)
        m = re.search(r"listening on http://127\.0\.0\.1:(\d+)", line)
        if m:
            port = int(m.group(1))
            break
    assert port, "the server did not start: " + "".join(lines)
    threading.Thread(target=lambda: lines.extend(p.stderr), daemon=True).start()
    return p, port, lines


def request(port, method, path, body=None, headers=None, timeout=30):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    if isinstance(body, (dict, list)):
        body = json.dumps(body)
    h = {"Content-Type": "application/json"} if body is not None else {}
    h.update(headers or {})
    c.request(method, path, body=body, headers=h)
    r = c.getresponse()
    data = r.read()
    c.close()
    return r.status, dict((k.lower(), v) for k, v in r.getheaders()), data


def healthy(port):
    s, _, b = request(port, "GET", "/healthz", timeout=10)
    assert s == 200 and json.loads(b) == {"status": "ok"}, (s, b)


def run_generate_cli(actions, fmt, seed, out):
    args = [TEACH, "generate", "-f", fmt, "-o", out, "--name", "cli", "--seed", str(seed), "--quiet"]
    for t, s in actions:
        args += [t, str(s)]
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
    return open(os.path.join(out, "cli." + ("npz" if fmt == "npz" else fmt)), "rb").read()


def main():
    p, port, log = start("--workers", "2", "--queue", "2", "--deadline", "5", "--io-timeout", "2")
    work = tempfile.mkdtemp()

    # ---- endpoints
    healthy(port)
    s, h, b = request(port, "GET", "/v1/models")
    models = json.loads(b)
    assert s == 200 and [m["label"] for m in models["models"]] == ["teach", "independent", "joint"]
    assert models["models"][0]["vocabulary"][0]["text"] == "stand" and models["limits"]["max_actions"] == 32
    assert {"format": "glb", "content_type": "model/gltf-binary"} in models["formats"], models["formats"]
    s, h, b = request(port, "GET", "/v1/openapi.json")
    assert s == 200 and "/v1/generate" in json.loads(b)["paths"]
    s, h, b = request(port, "GET", "/")
    assert s == 200 and h["content-type"].startswith("text/html") and b"teach-app: ready" in b
    assert "access-control-allow-origin" not in h  # no CORS unless --cors
    print("ok: /healthz, /v1/models, /v1/openapi.json, / (the web app)")

    # ---- formats, and the same seed gives the same bytes as teach generate
    actions = [("walk", 2), ("sit down", 1.5)]
    body = {"actions": [{"text": t, "seconds": s} for t, s in actions], "seed": 7}
    s, h, b = request(port, "POST", "/v1/generate", body)
    assert s == 200 and h["content-type"] == "application/json", (s, b[:200])
    j = json.loads(b)
    T = j["frames"]
    assert j["lengths"] == [60, 45] and T == 105 and j["texts"] == ["walk", "sit down"]
    x = j["samples"][0]
    assert np.array(x["joints"]).shape == (T, 22, 3) and np.array(x["rotations"]).shape == (T, 22, 9)
    assert np.array(x["translation"]).shape == (T, 3)
    assert [r["verdict"] for r in j["prompts"]] == ["known", "far"], j["prompts"]  # no clip sits down
    assert j["prompts"][1]["absent"] == "sit down", j["prompts"]
    for fmt, ctype in [("npz", "application/x-npz"), ("bvh", "application/x-bvh"), ("glb", "model/gltf-binary")]:
        s, h, b = request(port, "POST", "/v1/generate", dict(body, format=fmt))
        assert s == 200 and h["content-type"] == ctype, (fmt, s, b[:200])
        cli = run_generate_cli(actions, fmt, 7, work)
        assert b == cli, f"{fmt}: the server's bytes differ from teach generate's"
        if fmt == "npz":
            d = np.load(io.BytesIO(b))
            assert d["joints"].shape == (T, 22, 3)
            assert np.abs(d["joints"] - np.array(x["joints"])).max() < 1e-5  # JSON has float32 precision
        if fmt == "glb":
            path = os.path.join(work, "server.glb")
            open(path, "wb").write(b)
            v = subprocess.run(["node", os.path.join(SRC, "tests/ref/validate_gltf.mjs"), path], capture_output=True,
                               text=True, timeout=60)
            report = json.loads(v.stdout)
            assert report["numErrors"] == 0, report
    s, h, b = request(port, "POST", "/v1/generate", body, {"Accept": "application/x-bvh"})
    assert s == 200 and b.startswith(b"HIERARCHY")
    s, h, b = request(port, "POST", "/v1/generate", dict(body, format="html"))
    assert s == 200 and b"teach-viewer" in b
    s, h, b = request(port, "POST", "/v1/generate", dict(body, samples=3))
    assert [x["seed"] for x in json.loads(b)["samples"]] == [7, 8, 9]
    print("ok: json (shapes, prompt report), npz (numpy), bvh, glb (validator: 0 errors), html, Accept; "
          "npz/bvh/glb bytes equal teach generate's for the same seed")

    # ---- explain
    s, h, b = request(port, "POST", "/v1/explain", {"prompts": ["walk", "the stock market crashed"]})
    r = json.loads(b)["prompts"]
    assert s == 200 and [x["verdict"] for x in r] == ["known", "far"] and r[1]["note"].startswith("note:")
    prompts = ["walk", "walk forward", "sit down", "a person dances", "the stock market crashed"]
    cli = json.loads(subprocess.run([TEACH, "explain", "--json", *prompts], capture_output=True, check=True,
                                    timeout=60).stdout)
    s, h, b = request(port, "POST", "/v1/explain", {"prompts": prompts})
    assert json.loads(b)["prompts"] == cli, "the server's report differs from teach explain --json"
    s, h, b = request(port, "POST", "/v1/generate", {"actions": [{"text": t, "seconds": 2} for t in prompts]})
    assert json.loads(b)["prompts"] == cli, "generate's report differs from teach explain --json"
    print("ok: /v1/explain, and the reports of /v1/explain and /v1/generate equal teach explain --json's")

    # ---- malformed and hostile requests
    ok_action = {"text": "walk", "seconds": 2}
    big = "x" * (10 * 1024 * 1024)
    cases = [
        ("broken JSON", "POST", "/v1/generate", '{"actions": [', None, 400, "invalid_json"),
        ("empty body", "POST", "/v1/generate", "", None, 400, "invalid_json"),
        ("not an object", "POST", "/v1/generate", "[1, 2]", None, 400, "invalid_request"),
        ("a string", "POST", "/v1/generate", '"walk"', None, 400, "invalid_request"),
        ("no actions", "POST", "/v1/generate", {"seed": 1}, None, 400, "invalid_request"),
        ("actions not a list", "POST", "/v1/generate", {"actions": "walk"}, None, 400, "invalid_request"),
        ("empty actions", "POST", "/v1/generate", {"actions": []}, None, 400, "invalid_request"),
        ("action not an object", "POST", "/v1/generate", {"actions": ["walk"]}, None, 400, "invalid_request"),
        ("text missing", "POST", "/v1/generate", {"actions": [{"seconds": 2}]}, None, 400, "invalid_request"),
        ("text a number", "POST", "/v1/generate", {"actions": [{"text": 3, "seconds": 2}]}, None, 400, "invalid_request"),
        ("empty text", "POST", "/v1/generate", {"actions": [{"text": "  ", "seconds": 2}]}, None, 400, "invalid_request"),
        ("seconds a string", "POST", "/v1/generate", {"actions": [{"text": "walk", "seconds": "2"}]}, None, 400,
         "invalid_request"),
        ("seconds negative", "POST", "/v1/generate", {"actions": [{"text": "walk", "seconds": -2}]}, None, 400,
         "invalid_request"),
        ("seconds zero", "POST", "/v1/generate", {"actions": [{"text": "walk", "seconds": 0}]}, None, 400,
         "invalid_request"),
        ("seconds NaN", "POST", "/v1/generate", '{"actions": [{"text": "walk", "seconds": NaN}]}', None, 400,
         "invalid_json"),
        ("seconds 1e400", "POST", "/v1/generate", '{"actions": [{"text": "walk", "seconds": 1e400}]}', None, 400,
         None),
        ("seconds huge", "POST", "/v1/generate", {"actions": [{"text": "walk", "seconds": 1e9}]}, None, 400,
         "invalid_request"),
        ("seconds too short for the model", "POST", "/v1/generate", {"actions": [{"text": "walk", "seconds": 0.1}]},
         None, 422, None),
        ("total too long", "POST", "/v1/generate", {"actions": [{"text": "walk", "seconds": 20}] * 7}, None, 400,
         "invalid_request"),
        ("1,000 actions", "POST", "/v1/generate", {"actions": [ok_action] * 1000}, None, 400, "invalid_request"),
        ("text over 500 bytes", "POST", "/v1/generate", {"actions": [{"text": "a" * 600, "seconds": 2}]}, None, 400,
         "invalid_request"),
        ("unknown field", "POST", "/v1/generate", {"actions": [ok_action], "temperature": 1}, None, 400,
         "invalid_request"),
        ("unknown action field", "POST", "/v1/generate", {"actions": [dict(ok_action, speed=2)]}, None, 400,
         "invalid_request"),
        ("seed negative", "POST", "/v1/generate", {"actions": [ok_action], "seed": -1}, None, 400, "invalid_request"),
        ("seed fractional", "POST", "/v1/generate", {"actions": [ok_action], "seed": 1.5}, None, 400,
         "invalid_request"),
        ("seed 2^64", "POST", "/v1/generate", '{"actions": [{"text": "walk", "seconds": 2}], "seed": 18446744073709551616}',
         None, 400, "invalid_request"),
        ("samples 0", "POST", "/v1/generate", {"actions": [ok_action], "samples": 0}, None, 400, "invalid_request"),
        ("samples 1000", "POST", "/v1/generate", {"actions": [ok_action], "samples": 1000}, None, 400,
         "invalid_request"),
        ("samples for bvh", "POST", "/v1/generate", {"actions": [ok_action], "samples": 2, "format": "bvh"}, None,
         400, "invalid_request"),
        ("slerp 500", "POST", "/v1/generate", {"actions": [ok_action], "slerp": 500}, None, 400, "invalid_request"),
        ("slerp a string", "POST", "/v1/generate", {"actions": [ok_action], "slerp": "8"}, None, 400,
         "invalid_request"),
        ("align unknown", "POST", "/v1/generate", {"actions": [ok_action], "align": "sideways"}, None, 400,
         "invalid_request"),
        ("format unknown", "POST", "/v1/generate", {"actions": [ok_action], "format": "fbx"}, None, 400,
         "invalid_request"),
        ("mean a string", "POST", "/v1/generate", {"actions": [ok_action], "mean": "yes"}, None, 400,
         "invalid_request"),
        ("ground a number", "POST", "/v1/generate", {"actions": [ok_action], "ground": 0}, None, 400,
         "invalid_request"),
        ("model unknown", "POST", "/v1/generate", {"actions": [ok_action], "model": "gpt"}, None, 404,
         "unknown_model"),
        ("invalid UTF-8", "POST", "/v1/generate", b'{"actions": [{"text": "w\xffalk", "seconds": 2}]}', None, 400,
         "invalid_json"),
        ("NUL in text", "POST", "/v1/generate", '{"actions": [{"text": "wa\\u0000lk", "seconds": 2}]}', None, None,
         None),
        ("deep nesting", "POST", "/v1/generate", "[" * 20000 + "]" * 20000, None, 400, None),
        ("10 MB body", "POST", "/v1/generate", big, None, 413, "body_too_large"),
        ("form content type", "POST", "/v1/generate", "actions=walk", {"Content-Type": "application/x-www-form-urlencoded"},
         415, "unsupported_media_type"),
        ("Accept image/png", "POST", "/v1/generate", {"actions": [ok_action]}, {"Accept": "image/png"}, 406,
         "not_acceptable"),
        ("GET generate", "GET", "/v1/generate", None, None, 405, "method_not_allowed"),
        ("DELETE models", "DELETE", "/v1/models", None, None, 405, "method_not_allowed"),
        ("unknown path", "GET", "/v2/generate", None, None, 404, "not_found"),
        ("path traversal", "GET", "/../../etc/passwd", None, None, 404, None),
        ("explain bad shape", "POST", "/v1/explain", {"prompt": "walk"}, None, 400, "invalid_request"),
        ("explain too many", "POST", "/v1/explain", {"prompts": ["walk"] * 100}, None, 400, "invalid_request"),
        ("explain unknown model", "POST", "/v1/explain", {"prompts": ["walk"]}, {"X-Teach-Model": "nope"}, 404,
         "unknown_model"),
    ]
    print(f"{'request':<34} status  code")
    for name, method, path, body, headers, want, code in cases:
        s, h, b = request(port, method, path, body, headers)
        if want is None:  # accepted or refused, but never a crash
            assert s in (200, 400, 422), (name, s, b[:200])
        else:
            assert s == want, (name, s, b[:300])
        if s != 200:
            e = json.loads(b)["error"]
            assert h["content-type"] == "application/json" and e["message"] and "\n" not in e["message"], (name, b)
            if code:
                assert e["code"] == code, (name, e)
        print(f"{name:<34} {s}     {json.loads(b)['error']['code'] if s != 200 else '-'}")
        healthy(port)
    print(f"ok: {len(cases)} malformed or hostile requests, each its status and a JSON error; /healthz after each")

    # A request that never finishes sending: the read timeout (2 s) drops it, others are served meanwhile.
    sock = socket.create_connection(("127.0.0.1", port), timeout=10)
    sock.sendall(b"POST /v1/generate HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{\"act")
    t0 = time.time()
    healthy(port)
    sock.settimeout(8)
    got = b""
    try:
        while True:
            chunk = sock.recv(4096)
            if not chunk:
                break
            got += chunk
    except socket.timeout:
        raise AssertionError("a stalled request was not dropped within 8 s")
    sock.close()
    print(f"ok: a request that never finishes sending is dropped after {time.time() - t0:.1f} s "
          f"({got.split(b' ')[1].decode() if got else 'connection closed'}); /healthz answered meanwhile")
    healthy(port)

    # Overload: 2 workers + 2 queue places; 12 long requests at once get some 503 with Retry-After.
    long_body = {"actions": [{"text": "walk", "seconds": 20}] * 6}
    with concurrent.futures.ThreadPoolExecutor(12) as ex:
        results = list(ex.map(lambda _: request(port, "POST", "/v1/generate", long_body, timeout=60), range(12)))
    statuses = sorted(s for s, _, _ in results)
    rejected = [(s, h) for s, h, _ in results if s == 503]
    assert rejected and all(h.get("retry-after") == "1" for _, h in rejected), statuses
    assert all(s in (200, 503, 504) for s in statuses), statuses
    print(f"ok: 12 concurrent long requests on 2 workers + queue 2: statuses {statuses}")
    healthy(port)
    s, h, b = request(port, "GET", "/metrics")
    metrics = b.decode()
    assert 'teach_requests_total{status="503"}' in metrics and "teach_queue_depth 0" in metrics
    assert re.search(r"teach_request_seconds_count \d+", metrics)
    print("ok: /metrics counts the 503s, the queue is empty again")

    # SIGTERM with a request in flight: it completes, the server exits 0.
    with concurrent.futures.ThreadPoolExecutor(1) as ex:
        fut = ex.submit(request, port, "POST", "/v1/generate", long_body, None, 60)
        time.sleep(0.3)
        p.send_signal(signal.SIGTERM)
        s, _, b = fut.result()
    assert s == 200 and json.loads(b)["frames"] > 0
    assert p.wait(timeout=30) == 0
    text = "".join(log)
    assert "SIGTERM: finishing the requests in flight" in text and "serve: stopped" in text
    n_logged = len(re.findall(r"^serve: (GET|POST|DELETE) \S+ \d{3} [0-9.]+ ms \d+ actions$", text, re.M))
    assert n_logged >= len(cases) * 2, n_logged
    print(f"ok: SIGTERM: the request in flight completed (200), exit 0; {n_logged} request log lines")

    # Token and CORS.
    p2, port2, _ = start("--token", "s3cret", "--cors", "http://app.example", "--model", "teach=" +
                         os.path.join(SRC, "models/teach/model.safetensors"))
    assert request(port2, "GET", "/v1/models")[0] == 401
    assert request(port2, "GET", "/v1/models", headers={"Authorization": "Bearer wrong!"})[0] == 401
    s, h, _ = request(port2, "GET", "/v1/models", headers={"Authorization": "Bearer s3cret"})
    assert s == 200 and h["access-control-allow-origin"] == "http://app.example"
    healthy(port2)
    s, h, _ = request(port2, "OPTIONS", "/v1/generate", headers={"Origin": "http://app.example"})
    assert s == 204 and "POST" in h["access-control-allow-methods"]
    p2.send_signal(signal.SIGINT)
    assert p2.wait(timeout=30) == 0
    r = subprocess.run([TEACH, "serve", "--host", "0.0.0.0", "--port", "0"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and "needs --token" in r.stderr, r.stderr
    print("ok: --token (401 without or with a wrong one, /healthz open), --cors, a non-loopback bind refused "
          "without a token: " + r.stderr.strip())
    print("serve api: ok")


if __name__ == "__main__":  # session_test.py imports the helpers
    try:
        main()
    finally:
        for s in servers:
            if s.poll() is None:
                s.kill()
