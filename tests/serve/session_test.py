"""teach serve's live sessions over loopback (POST /v1/sessions, /v1/sessions/{id}/actions,
/finish, GET, DELETE): the appended parts, concatenated, equal POST /v1/generate of the same
actions and seed; parts in npz read by numpy; the limits (actions, open sessions, idle expiry)
and the errors, each a JSON 4xx; /metrics counts the sessions.

Run with Debian's python3 (numpy): session_test.py TEACH_BIN SOURCE_DIR. Every request has a timeout and
the server is killed at exit.
"""
import io
import json
import sys
import time

import numpy as np

sys.path.insert(0, __import__("os").path.dirname(__file__))
from api_test import request, servers, start  # noqa: E402


def post(port, path, body=None, headers=None):
    s, h, b = request(port, "POST", path, body if body is not None else {}, headers)
    return s, h, (json.loads(b) if h.get("content-type", "").startswith("application/json") else b)


def error(status, body, code):
    assert isinstance(body, dict) and body["error"]["code"] == code, (status, body)


def main():
    p, port, _ = start("--max-sessions", "3", "--session-idle", "3", "--session-actions", "4")
    actions = [("walk", 2.0), ("turn around", 1.5), ("jump", 1.0), ("wave hello", 1.0)]

    # ---- the parts equal generate
    s, _, g = post(port, "/v1/generate", {"actions": [{"text": t, "seconds": x} for t, x in actions], "seed": 5})
    assert s == 200, g
    whole = g["samples"][0]
    s, _, o = post(port, "/v1/sessions", {"seed": 5})
    assert s == 201 and o["held_back"] == 69 and o["method"] == "teach" and o["max_actions"] == 4, o
    sid = o["id"]
    joints, first = [], 0
    for i, (t, x) in enumerate(actions):
        s, _, part = post(port, f"/v1/sessions/{sid}/actions", {"actions": [{"text": t, "seconds": x}]})
        assert s == 200, part
        assert part["first_frame"] == first and part["actions"] == i + 1 and 60 <= part["pending_frames"] <= 69, part
        joints += part["joints"]
        first += part["frames"]
    s, _, last = post(port, f"/v1/sessions/{sid}/finish")
    assert s == 200 and last["finished"] and 60 <= last["frames"] <= 69, last
    joints += last["joints"]
    assert np.array_equal(np.array(joints), np.array(whole["joints"])), "the session's parts differ from generate"
    s, _, b = request(port, "GET", f"/v1/sessions/{sid}")
    got = json.loads(b)
    assert s == 200 and got["frames"] == g["frames"] and got["lengths"] == g["lengths"] and got["texts"] == g["texts"]
    assert np.array_equal(np.array(got["translation"]), np.array(whole["translation"]))
    # The whole motion in a served format.
    s, h, b = request(port, "GET", f"/v1/sessions/{sid}", headers={"Accept": "application/x-npz"})
    assert s == 200 and h["content-type"] == "application/x-npz", (s, h)
    with np.load(io.BytesIO(b)) as z:
        assert z["joints"].shape == (g["frames"], 22, 3)
    # A finished session takes no more actions.
    s, _, e = post(port, f"/v1/sessions/{sid}/actions", {"actions": [{"text": "walk", "seconds": 1}]})
    assert s == 422 and "finished" in e["error"]["message"], e
    s, _, e = post(port, f"/v1/sessions/{sid}/finish")
    assert s == 409, e
    s, _, b = request(port, "DELETE", f"/v1/sessions/{sid}")
    assert s == 200 and json.loads(b) == {"deleted": sid}
    s, _, b = request(port, "GET", f"/v1/sessions/{sid}")
    error(s, json.loads(b), "unknown_session")
    assert s == 404

    # ---- an append in npz, with its place in headers
    s, _, o = post(port, "/v1/sessions", {"seed": 1, "ground": False})
    sid = o["id"]
    assert o["held_back"] == 0
    s, h, b = request(port, "POST", f"/v1/sessions/{sid}/actions",
                      {"actions": [{"text": "walk", "seconds": 1}], "format": "npz"})
    assert s == 200 and h["x-teach-first_frame"] == "0", (s, h)
    with np.load(io.BytesIO(b)) as z:
        assert z["joints"].shape == (30, 22, 3)

    # ---- errors, each a JSON 4xx
    bad = [
        ("POST", "/v1/sessions", {"actions": [{"text": "walk", "seconds": 1}]}, 400, "invalid_request"),
        ("POST", "/v1/sessions", {"samples": 2}, 400, "invalid_request"),
        ("POST", "/v1/sessions", {"model": "nope"}, 404, None),
        ("POST", "/v1/sessions", {"model": "joint"}, 422, "invalid_session"),
        ("POST", f"/v1/sessions/{sid}/actions", {"actions": [{"text": "walk", "seconds": 1}] * 2}, 400, "invalid_request"),
        ("POST", f"/v1/sessions/{sid}/actions", {"actions": [{"text": "walk", "seconds": 1}], "seed": 3}, 400, "invalid_request"),
        ("POST", f"/v1/sessions/{sid}/actions", {"actions": [{"text": "walk", "seconds": 0.1}]}, 422, "invalid_action"),
        ("POST", f"/v1/sessions/{sid}/actions", "not json", 400, "invalid_json"),
        ("POST", "/v1/sessions/0123/actions", {"actions": [{"text": "walk", "seconds": 1}]}, 404, "unknown_session"),
        ("GET", f"/v1/sessions/{sid}/actions", None, 405, "method_not_allowed"),
        ("POST", f"/v1/sessions/{sid}/actions", {"actions": [{"text": "walk\u001b[31m", "seconds": 1}]}, 422, "invalid_action"),
        ("POST", "/v1/generate", {"actions": [{"text": "walk\u202e", "seconds": 1}]}, 422, "invalid_actions"),
        ("POST", f"/v1/sessions/{sid}/other", {}, 404, "not_found"),
        ("PUT", f"/v1/sessions/{sid}", {}, 405, "method_not_allowed"),
    ]
    for method, path, body, status, code in bad:
        s, h, b = request(port, method, path, body)
        assert s == status, (method, path, body, s, b)
        e = json.loads(b)
        assert "error" in e and (code is None or e["error"]["code"] == code), (path, body, e)
    # The session still works after them; its action limit (4) holds.
    for k in range(3):
        s, _, part = post(port, f"/v1/sessions/{sid}/actions", {"actions": [{"text": "walk", "seconds": 1}]})
        assert s == 200, part
    s, _, e = post(port, f"/v1/sessions/{sid}/actions", {"actions": [{"text": "walk", "seconds": 1}]})
    assert s == 422 and "at most 4 actions" in e["error"]["message"], e

    # ---- at most 3 open; idle ones expire
    opened = [post(port, "/v1/sessions")[2]["id"] for _ in range(2)]
    s, h, e = post(port, "/v1/sessions")
    assert s == 429, e
    error(s, e, "too_many_sessions")
    s, _, m = request(port, "GET", "/metrics")
    text = m.decode()
    assert "teach_sessions_open 3" in text and "teach_sessions_opened_total 4" in text, text
    time.sleep(3.5)
    s, _, o = post(port, "/v1/sessions")
    assert s == 201, o
    for old in opened + [sid]:
        s, _, b = request(port, "GET", f"/v1/sessions/{old}")
        assert s == 404, (old, b)
    s, _, m = request(port, "GET", "/metrics")
    assert "teach_sessions_expired_total 3" in m.decode() and "teach_sessions_open 1" in m.decode(), m
    s, _, spec = request(port, "GET", "/v1/openapi.json")
    paths = json.loads(spec)["paths"]
    assert {"/v1/sessions", "/v1/sessions/{id}", "/v1/sessions/{id}/actions", "/v1/sessions/{id}/finish"} <= set(paths)
    print("serve sessions: ok")


try:
    main()
finally:
    for s in servers:
        s.kill()
