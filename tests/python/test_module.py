"""The Python module `teach` (python/teach, src/python/teach_module.cpp), run by Debian's system
python3 under pytest (ctest: python.module). TEACH_CLI names the teach executable of the same
build; the module comes from build/python (PYTHONPATH)."""

import math
import os
import struct
import subprocess
import threading
import json

import numpy as np
import pytest

import teach

CLI = os.environ["TEACH_CLI"]
ACTIONS = [("walk", 2), ("wave hello", 1.5)]


@pytest.fixture(scope="module")
def model():
    return teach.load()


@pytest.fixture(scope="module")
def v5():
    # The explain hand cases are pinned to TEACH v5's vocabulary, not to the default model.
    return teach.load(os.path.join(os.path.dirname(__file__), "../../models/teach_v5/model.safetensors"))


@pytest.fixture(scope="module")
def motion(model):
    return model.generate(ACTIONS, seed=3)


def test_loads_without_libtorch(model, motion):
    maps = open("/proc/self/maps").read()
    assert "libtorch" not in maps and "libc10" not in maps


def test_model_attributes(model):
    assert model.method == "teach"
    assert model.fps == 30
    assert model.past_frames > 0 and model.default_slerp_window == 8
    assert "walk" in model.vocabulary and len(model.vocabulary) > 10
    assert model.path.endswith("teach/model.safetensors")
    assert teach.load(teach.shipped_model_path("joint")).method == "joint"


def test_shapes_and_dtypes(motion):
    T = 60 + 45
    assert motion.frames == T
    assert motion.joints.shape == (T, 22, 3) and motion.joints.dtype == np.float64
    assert motion.rotations.shape == (T, 22, 3, 3) and motion.rotations.dtype == np.float64
    assert motion.translation.shape == (T, 3)
    assert motion.texts == ["walk", "wave hello"] and motion.lengths == [60, 45]
    assert motion.fps == 30 and motion.joint_names == teach.JOINT_NAMES and len(teach.JOINT_NAMES) == 22
    # Rotations are rotations; the pelvis is translation + its rest offset (SMPL's convention).
    r = motion.rotations.reshape(-1, 3, 3)
    assert np.allclose(r @ r.transpose(0, 2, 1), np.eye(3), atol=1e-9)
    assert np.allclose(np.linalg.det(r), 1, atol=1e-9)
    pelvis = motion.translation + teach.REST_OFFSETS[0]
    assert np.allclose(pelvis, motion.joints[:, 0], atol=1e-9)
    # Forward kinematics in numpy from the exported skeleton gives the joints.
    G, p = [None] * 22, [None] * 22
    for j, parent in enumerate(teach.PARENTS):
        if parent < 0:
            G[j], p[j] = motion.rotations[:, 0], pelvis
        else:
            G[j] = G[parent] @ motion.rotations[:, j]
            p[j] = p[parent] + np.einsum("tij,j->ti", G[parent], teach.REST_OFFSETS[j])
    assert np.abs(np.stack(p, 1) - motion.joints).max() < 1e-9


def test_frames_and_dicts(model):
    a = model.generate([{"text": "walk", "frames": 50}, {"text": "wave hello", "seconds": 1.5}], seed=3)
    assert a.lengths == [50, 45]


def test_same_motion_as_the_cli(tmp_path, motion):
    subprocess.run([CLI, "generate", "walk", "2", "wave hello", "1.5", "--seed", "3", "-f", "npz",
                    "-o", str(tmp_path), "--name", "cli"], check=True, capture_output=True)
    z = np.load(tmp_path / "cli.npz")
    assert np.abs(z["joints"] - motion.joints).max() <= 1e-6
    assert np.abs(z["rots"] - motion.rotations).max() <= 1e-6
    assert np.abs(z["transl"] - motion.translation).max() <= 1e-6
    assert list(z["lengths"]) == motion.lengths


def test_samples_follow_the_seeds(model):
    a, b = model.generate(ACTIONS, seed=5, samples=2)
    assert np.array_equal(a.joints, model.generate(ACTIONS, seed=5).joints)
    assert np.array_equal(b.joints, model.generate(ACTIONS, seed=6).joints)
    assert not np.allclose(a.joints, b.joints)
    m1, m2 = model.generate(ACTIONS, mean=True), model.generate(ACTIONS, mean=True, seed=9)
    assert np.array_equal(m1.joints, m2.joints)
    assert not np.allclose(model.generate(ACTIONS, seed=5, slerp=0).joints, a.joints)


def test_grounding_puts_the_feet_on_the_floor(model):
    grounded, raw = model.generate(ACTIONS), model.generate(ACTIONS, ground=False)
    assert grounded.joints[:, :, 2].min() >= -1e-6  # Z up: nothing under the floor
    assert not np.allclose(grounded.translation[:, 2], raw.translation[:, 2])
    # Only the root height moves: rotations and the horizontal path are the same.
    assert np.array_equal(grounded.rotations, raw.rotations)
    assert np.array_equal(grounded.translation[:, :2], raw.translation[:, :2])


def test_npz_round_trip(tmp_path, motion):
    p = motion.save(tmp_path / "m.npz")
    z = np.load(p)  # numpy reads it
    assert np.array_equal(z["joints"], motion.joints) and np.array_equal(z["rots"], motion.rotations)
    assert list(z["texts"]) == motion.texts and float(z["fps"]) == 30
    back = teach.load_motion(p)  # the project's own reader
    assert np.array_equal(back.joints, motion.joints) and back.texts == motion.texts and back.lengths == motion.lengths


def rodrigues(aa):
    angle = np.linalg.norm(aa, axis=-1, keepdims=True)
    k = np.where(angle > 1e-12, aa / np.maximum(angle, 1e-12), 0)
    K = np.zeros(aa.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -k[..., 2], k[..., 1], -k[..., 0]
    K = K - np.swapaxes(K, -1, -2)
    s, c = np.sin(angle)[..., None], np.cos(angle)[..., None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def test_amass_npz_read_by_numpy(tmp_path, motion):
    z = np.load(motion.save(tmp_path / "m_amass.npz"))
    assert z["poses"].shape == (motion.frames, 66)
    R = rodrigues(z["poses"].reshape(motion.frames, 22, 3))
    assert np.abs(R - motion.rotations).max() < 1e-6
    assert np.allclose(z["trans"], motion.translation)
    assert float(z["mocap_framerate"]) == 30


def test_other_formats(tmp_path, motion):
    glb = open(motion.save(tmp_path / "m.glb"), "rb").read()
    magic, version, length = struct.unpack("<4sII", glb[:12])
    assert magic == b"glTF" and version == 2 and length == len(glb)
    n = struct.unpack("<I", glb[12:16])[0]
    gltf = json.loads(glb[20:20 + n])
    assert len(gltf["nodes"]) >= 22 and gltf["animations"]
    bvh = open(motion.save(tmp_path / "m.bvh", bvh_scale=100)).read()
    assert bvh.startswith("HIERARCHY") and f"Frames: {motion.frames}" in bvh
    assert "<html" in open(motion.save(tmp_path / "m.html")).read().lower()
    assert motion.save(tmp_path / "m.data", format="npz") == str(tmp_path / "m.data")
    assert np.array_equal(np.load(tmp_path / "m.data")["joints"], motion.joints)


def test_text_encoder(model):
    e = teach.encode_text(["walk forward", "walk ahead", "eat a sandwich"])
    assert e.shape == (3, 512) and e.dtype == np.float32
    assert abs(teach.similarity(e[0], e[0]) - 1) < 1e-6
    assert teach.similarity(e[0], e[1]) > teach.similarity(e[0], e[2])
    s = teach.similarity(e, e)
    assert s.shape == (3, 3) and np.allclose(np.diag(s), 1, atol=1e-6)
    assert np.array_equal(model.encode_text(["walk forward"]), e[:1])
    assert teach.encode_text("walk forward").shape == (1, 512)


EXPLAIN = ["walk", "walk forward", "turn around", "sit down", "wave the right hand", "a person dances",
           "the stock market crashed"]


def test_explain_hand_cases(v5):
    model = v5
    known, near, far = model.explain(["walk", "dancing", "the stock market crashed"])
    assert known["verdict"] == "known" and known["nearest"][0]["text"] == "walk"
    assert abs(known["nearest"][0]["similarity"] - 1) < 1e-6 and known["nearest"][0]["pairs"] == 145
    assert known["note"] is None
    assert near["verdict"] == "near" and near["nearest"][0]["text"] == "dance"
    assert far["verdict"] == "far" and far["nearest"][0]["similarity"] < 0.5
    assert far["note"].startswith("note: 'the stock market crashed' is far from what this model was trained on")
    assert all(len(r["nearest"]) == 5 for r in (known, near, far))
    assert model.explain("walk")[0]["verdict"] == "known"
    with pytest.raises(teach.TeachError, match="explain: expected a list of str"):
        model.explain(42)
    with pytest.raises(teach.TeachError, match="prompt 1 is empty"):
        model.explain([""])


def test_explain_same_report_as_the_cli(model):
    cli = subprocess.run([CLI, "explain", "--json", *EXPLAIN], check=True, capture_output=True, text=True)
    assert json.loads(cli.stdout) == model.explain(EXPLAIN)


def test_generate_notes_far_prompts(tmp_path, v5):
    model = v5
    args = [CLI, "generate", "--model", model.path, "walk forward", "2", "turn around", "2", "sit down", "2", "wave the right hand", "2",
            "turn around", "1", "-f", "npz", "-o", str(tmp_path)]
    out = subprocess.run(args, check=True, capture_output=True, text=True)
    notes = [line for line in out.stderr.splitlines() if line.startswith("note: ")]
    # One line per distinct far prompt, in order, as the report words it.
    want = [r["note"] for r in model.explain(["walk forward", "turn around", "sit down", "wave the right hand"])
            if r["verdict"] == "far"]
    assert notes == want and len(want) == 3
    quiet = subprocess.run(args + ["--quiet"], check=True, capture_output=True, text=True)
    assert quiet.stderr == ""


def test_threads_share_a_model(model):
    seqs = [[("walk", 1 + k % 3), ("wave hello", 1)] for k in range(10)]
    serial = [model.generate(s, seed=k).joints for k, s in enumerate(seqs)]
    results, errors = {}, []

    def work(w):
        try:
            for k, s in enumerate(seqs):
                results[(w, k)] = model.generate(s, seed=k, threads=1).joints
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(w,)) for w in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for (w, k), j in results.items():
        assert np.array_equal(j, serial[k]), (w, k)
    assert len(results) == 40


def test_session_equals_generate(model):
    actions = [("walk", 2), ("turn around", 1.5), ("jump", 1), ("wave hello", 2)]
    whole = model.generate(actions, seed=4)
    parts = []
    with model.session(seed=4) as s:
        for a in actions:
            part = s.append(*a)
            parts.append(part)
            assert s.frames == sum(p.frames for p in parts)
        assert s.held_back == 69
    # Leaving the block finished it: motion holds the held-back frames too.
    assert s.finished
    returned = sum(p.frames for p in parts)
    assert s.frames == whole.frames and 60 <= whole.frames - returned <= 69
    joined = np.concatenate([p.joints for p in parts])
    assert np.array_equal(joined, whole.joints[:returned])
    assert np.array_equal(s.motion.joints, whole.joints)
    # Without the context manager, finish() returns the rest.
    t = model.session(seed=4)
    rest = [t.append(a) for a in actions] + [t.finish()]
    assert np.array_equal(np.concatenate([p.translation for p in rest]), whole.translation)
    assert np.array_equal(s.motion.translation, whole.translation)
    assert s.motion.texts == whole.texts and s.motion.lengths == whole.lengths
    # The parts name the actions their frames belong to.
    assert parts[0].frames == 0 and parts[2].texts == ["walk", "turn around"]


def test_sessions_on_threads_share_a_model(model):
    seqs = [[("walk", 1 + k % 3), ("wave hello", 1), ("jump", 1)] for k in range(4)]
    want = [model.generate(q, seed=k, threads=1).joints for k, q in enumerate(seqs)]
    got, errors = {}, []

    def work(k):
        try:
            s = model.session(seed=k, threads=1)
            for a in seqs[k]:
                s.append(a)
            s.finish()
            got[k] = s.motion.joints
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for k in range(4):
        assert np.array_equal(got[k], want[k]), k


def test_text_rule(model):
    with pytest.raises(teach.TeachError, match=r"action 1 has the control character U\+0000"):
        model.generate([("\x00\x01", 2.0)])
    with pytest.raises(teach.TeachError, match=r"action 2 has the control character U\+001B"):
        model.generate([("walk", 2.0), ("walk\x1b[31m", 2.0)])
    with pytest.raises(teach.TeachError, match=r"U\+202E"):
        model.explain(["walk \u202e"])
    with pytest.raises(teach.TeachError, match=r"text 1 has the control character U\+0007"):
        model.encode_text(["\x07"])
    assert model.generate([("walk\tforward", 2.0)]).texts == ["walk forward"]


def test_bad_session_arguments(model):
    joint = teach.load(teach.shipped_model_path("joint"))
    with pytest.raises(teach.TeachError, match="cannot grow one action at a time"):
        joint.session()
    with pytest.raises(teach.TeachError, match="max_actions"):
        model.session(max_actions=0)
    s = model.session(max_actions=1)
    with pytest.raises(teach.TeachError, match=r'action 1 \("walk"\): seconds must be a number'):
        s.append("walk", "x")
    s.append("walk", 1)
    with pytest.raises(teach.TeachError, match="at most 1 action in one session"):
        s.append("walk", 1)
    s.finish()
    with pytest.raises(teach.TeachError, match="it is finished"):
        s.append(("walk", 1))
    s.reset()
    assert s.frames == 0 and not s.finished


BAD_GENERATE = [
    ([], {}, "no actions"),
    ("walk", {}, "list of"),
    (None, {}, "list of"),
    ({"text": "walk", "seconds": 2}, {}, "list of"),
    ([("walk",)], {}, "pair"),
    ([("walk", 2, 3)], {}, "pair"),
    ([(2, "walk")], {}, "text must be a str"),
    ([("walk", "2")], {}, "must be a number"),
    ([("walk", float("nan"))], {}, "finite"),
    ([("walk", float("inf"))], {}, "finite"),
    ([("walk", -1)], {}, "action 1"),
    ([("walk", 0)], {}, "action 1"),
    ([("walk", 1e300)], {}, "action 1"),
    ([("walk", 10**400)], {}, "finite"),
    ([("walk", True)], {}, "must be a number"),
    ([("", 2)], {}, "action 1"),
    ([("walk", 2), ("   ", 2)], {}, "action 2"),
    ([{"text": "walk"}], {}, "one of"),
    ([{"text": "walk", "seconds": 1, "frames": 30}], {}, "one of"),
    ([{"text": "walk", "frames": 2.5}], {}, "frames"),
    ([{"text": "walk", "secs": 2}], {}, "unknown key"),
    ([("walk", 2)], {"seed": -1}, "seed"),
    ([("walk", 2)], {"seed": 2**64}, "seed"),
    ([("walk", 2)], {"seed": "1"}, "seed"),
    ([("walk", 2)], {"samples": 0}, "samples"),
    ([("walk", 2)], {"samples": 10**6}, "samples"),
    ([("walk", 2)], {"slerp": -2}, "slerp"),
    ([("walk", 2)], {"slerp": 10**30}, "Slerp"),
    ([("walk", 2)], {"slerp": 1.5}, "slerp"),
    ([("walk", 2)], {"align": "sideways"}, "alignment"),
    ([("walk", 2)], {"align": None}, "alignment"),
    ([("walk", 2)], {"mean": "yes"}, "mean"),
    ([("walk", 2)], {"ground": 1}, "ground"),
    ([("walk", 2)], {"threads": 0}, "threads"),
    ([("walk", 2)], {"threads": 10**9}, "threads"),
    ([("walk", 2)], {"threads": 1.0}, "threads"),
    ([("walk", 100000)], {}, "action 1"),
]


@pytest.mark.parametrize("actions,kwargs,message", BAD_GENERATE)
def test_bad_generate_arguments(model, actions, kwargs, message):
    with pytest.raises(teach.TeachError) as e:
        model.generate(actions, **kwargs)
    assert message in str(e.value) and "\n" not in str(e.value)
    assert isinstance(e.value, ValueError)


def test_bad_other_arguments(tmp_path, motion):
    cases = [
        lambda: teach.load("/nonexistent/model.safetensors"),
        lambda: teach.load(tmp_path),
        lambda: teach.load(42),
        lambda: teach.load(""),
        lambda: teach.load(text_encoder="/nonexistent"),
        lambda: teach.shipped_model_path("temos2"),
        lambda: teach.load_motion(tmp_path / "missing.npz"),
        lambda: teach.load_motion(open(tmp_path / "junk.npz", "w").write("junk") and tmp_path / "junk.npz"),
        lambda: motion.save(tmp_path / "m.xyz"),
        lambda: motion.save(tmp_path / "m.npz", format="jpeg"),
        lambda: motion.save(tmp_path / "nodir" / "m.npz"),
        lambda: motion.save(tmp_path / "m.bvh", bvh_scale=-1),
        lambda: motion.save(None),
        lambda: teach.Motion(motion.joints[:5], motion.rotations, motion.translation).save(tmp_path / "x.npz"),
        lambda: teach.Motion(motion.joints * np.nan, motion.rotations, motion.translation).save(tmp_path / "x.npz"),
        lambda: teach.Motion(motion.joints, motion.rotations, motion.translation, fps=0).save(tmp_path / "x.npz"),
        lambda: teach.Motion(motion.joints, motion.rotations, motion.translation, texts=["a"], lengths=[3]).save(tmp_path / "x.npz"),
        lambda: teach.encode_text([1, 2]),
        lambda: teach.encode_text(None),
        lambda: teach.similarity([1, 2], [1, 2, 3]),
        lambda: teach.similarity("a", "b"),
        lambda: teach.similarity(np.zeros((2, 2, 2)), np.zeros(2)),
    ]
    for i, case in enumerate(cases):
        with pytest.raises(teach.TeachError) as e:
            case()
        assert str(e.value) and "\n" not in str(e.value), i
    assert not any(p.name.startswith("x.npz") or p.name.startswith("m.xyz") for p in tmp_path.iterdir())


def rss_kb():
    for line in open("/proc/self/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1])


def test_no_leak(model):
    acts = [("walk", 1)]
    for _ in range(100):
        model.generate(acts)
    after_100 = rss_kb()
    for k in range(1900):
        model.generate(acts, seed=k)
    after_2000 = rss_kb()
    assert after_2000 <= after_100 * 1.10, (after_100, after_2000)


def test_help_is_useful():
    doc = teach.Model.generate.__doc__
    assert "actions" in doc and "seed" in doc and "Returns" in doc
    assert teach.Motion.__doc__ and teach.load.__doc__ and teach.encode_text.__doc__
    assert teach.__version__ == subprocess.run([CLI, "--version"], capture_output=True, text=True).stdout.split()[1]
