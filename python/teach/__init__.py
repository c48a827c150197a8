"""TEACH text-to-motion generation (Athanasiou et al., 3DV 2022) on teach's torch-free core.

    >>> import teach
    >>> model = teach.load()                        # the shipped TEACH model
    >>> motion = model.generate([("walk", 2), ("wave hello", 2)])
    >>> motion.joints.shape                          # (frames, 22, 3), metres, Z up
    (120, 22, 3)
    >>> motion.save("walk_wave.glb")                 # npz, _amass.npz, bvh, glb, html, mp4, gif

Every error of the library is a ``teach.TeachError`` (a ``ValueError``) with the one-line
message the ``teach`` command prints. Generation releases the GIL, and one ``Model`` may serve
several Python threads at once.
"""

from __future__ import annotations

import json
import math
import numbers
import os
import threading
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from . import _teach

# The library finds its data (the shipped models, the Universal Sentence Encoder Lite weights,
# three.js for .html exports) relative to itself: a wheel carries them in teach/share/teach, a
# build tree in build/share/teach (docs/INSTALL.md); TEACH_DATA_DIR names another folder.


__all__ = [
    "ALIGNS", "FORMATS", "JOINT_NAMES", "METHODS", "PARENTS", "REST_OFFSETS", "Y_UP_TO_Z_UP",
    "Model", "Motion", "Session", "TeachError", "__version__", "encode_text", "load", "load_motion",
    "shipped_model_path", "similarity",
]

TeachError = _teach.TeachError
__version__: str = _teach.version()

#: The 22 SMPL joints every motion is posed on, their parents (-1 for the pelvis), their rest
#: offsets from the parent (metres, in SMPL's Y-up body frame; offset 0 is the pelvis from the
#: body origin) and the rotation that stands that frame up in teach's Z-up world.
JOINT_NAMES: list[str] = list(_teach.JOINT_NAMES)
PARENTS: list[int] = list(_teach.PARENTS)
REST_OFFSETS: np.ndarray = _teach.REST_OFFSETS
Y_UP_TO_Z_UP: np.ndarray = _teach.Y_UP_TO_Z_UP
METHODS: list[str] = _teach.names("method")
ALIGNS: list[str] = _teach.names("align")
FORMATS: list[str] = _teach.names("format")

_MAX_SEED = 2**64 - 1
_MAX_THREADS = 1024
_MAX_SAMPLES = 100


def _fail(message: str) -> None:
    raise TeachError(message)


def _is_int(x: Any) -> bool:
    return isinstance(x, numbers.Integral) and not isinstance(x, bool)


def _is_real(x: Any) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


def _path(value: Any, what: str) -> str:
    if not isinstance(value, (str, os.PathLike)):
        _fail(f"{what} must be a path (str or os.PathLike), got {type(value).__name__}")
    path = os.fspath(value)
    if not isinstance(path, str) or not path or "\0" in path:
        _fail(f"{what} must be a non-empty path")
    return path


def _text(value: Any, where: str) -> str:
    if not isinstance(value, str):
        _fail(f"{where}: the text must be a str, got {type(value).__name__}")
    return value


def _actions(actions: Any, fps: float) -> tuple[list[str], list[int]]:
    """(text, seconds) pairs or {"text", "seconds" | "frames"} dicts -> texts and frame counts."""
    if isinstance(actions, (str, bytes, Mapping)) or not isinstance(actions, Iterable):
        _fail("generate: actions must be a list of (text, seconds) pairs or {'text', 'seconds'|'frames'} dicts")
    texts, frames = [], []
    for i, action in enumerate(actions, 1):
        where = f"action {i}"
        if isinstance(action, Mapping):
            unknown = set(action) - {"text", "seconds", "frames"}
            if unknown:
                _fail(f"{where}: unknown key(s) {sorted(map(str, unknown))} (use text, seconds or frames)")
            if "text" not in action or ("seconds" in action) == ("frames" in action):
                _fail(f"{where}: a dict needs 'text' and one of 'seconds' or 'frames'")
            text = _text(action["text"], where)
            if "frames" in action:
                n = action["frames"]
                if not _is_int(n) or not 0 < n <= 1_000_000:
                    _fail(f"{where} (\"{text}\"): frames must be a positive whole number, got {n!r}")
                frames.append(int(n))
            else:
                frames.append(_seconds(action["seconds"], where, text, fps))
        elif isinstance(action, (tuple, list)) and len(action) == 2:
            text = _text(action[0], where)
            frames.append(_seconds(action[1], where, text, fps))
        else:
            _fail(f"{where}: expected a (text, seconds) pair or a dict, got {type(action).__name__}")
        texts.append(text)
    if not texts:
        _fail("generate: no actions given")
    return texts, frames


def _seconds(value: Any, where: str, text: str, fps: float) -> int:
    if not _is_real(value):
        _fail(f"{where} (\"{text}\"): seconds must be a number, got {type(value).__name__}")
    try:
        value = float(value)
    except OverflowError:  # an int beyond float's range: as infinite, which the library refuses
        value = math.inf
    return _teach.seconds_to_frames(value, f"{where} (\"{text}\")", fps)


class Motion:
    """A motion on the 22-joint SMPL body, in teach's Z-up world (metres), ``fps`` frames/s.

    Attributes:
        joints:      (T, 22, 3) float64 world positions of the joints.
        rotations:   (T, 22, 3, 3) float64 rotation matrices: the global root orientation,
                     then each joint's rotation relative to its parent (see JOINT_NAMES).
        translation: (T, 3) float64 root translation (as in SMPL, the pelvis is at
                     translation + REST_OFFSETS[0]).
        fps:         frames per second.
        texts:       the action texts, in order.
        lengths:     the frames of each action (they sum to T).
        joint_names: JOINT_NAMES.
    """

    joint_names = JOINT_NAMES

    def __init__(self, joints: np.ndarray, rotations: np.ndarray, translation: np.ndarray,
                 fps: float = 30.0, texts: Sequence[str] = (), lengths: Sequence[int] = ()):
        self.joints = np.ascontiguousarray(joints, dtype=np.float64)
        self.rotations = np.ascontiguousarray(rotations, dtype=np.float64)
        self.translation = np.ascontiguousarray(translation, dtype=np.float64)
        self.fps = float(fps)
        self.texts = list(texts)
        self.lengths = [int(n) for n in lengths]

    @classmethod
    def _from_native(cls, d: dict) -> "Motion":
        return cls(d["joints"], d["rotations"], d["translation"], d["fps"], d["texts"], d["lengths"])

    @property
    def frames(self) -> int:
        """Number of frames T."""
        return int(self.joints.shape[0])

    @property
    def seconds(self) -> float:
        return self.frames / self.fps

    def save(self, path: str | os.PathLike, format: str | None = None, bvh_scale: float = 1.0) -> str:
        """Writes the motion to ``path`` atomically and returns the path.

        The format comes from the extension (``.npz``: the result arrays; ``_amass.npz``: an
        AMASS-style clip; ``.bvh``; ``.glb``; ``.html``: a self-contained 3D viewer; ``.mp4``,
        ``.gif``: a rendered video) unless ``format`` names one of FORMATS. ``bvh_scale``:
        BVH units per metre.
        """
        path = _path(path, "save: the path")
        if format is not None and not isinstance(format, str):
            _fail(f"save: format must be one of {', '.join(FORMATS)}")
        if not _is_real(bvh_scale):
            _fail("save: bvh_scale must be a number")
        if not isinstance(self.texts, list) or not all(isinstance(t, str) for t in self.texts):
            _fail("motion: texts must be a list of str")
        try:
            _teach.save_motion(path, format or "", self.rotations, self.translation, self.joints, self.fps,
                               self.texts, self.lengths, float(bvh_scale))
        except (TypeError, OverflowError) as e:  # arrays or lengths of the wrong kind
            raise TeachError(f"motion: {e}".splitlines()[0]) from None
        return path

    def __repr__(self) -> str:
        acts = ", ".join(f"{t!r} {n}" for t, n in zip(self.texts, self.lengths))
        return f"<teach.Motion {self.frames} frames at {self.fps:g} fps: {acts}>"


class Model:
    """A loaded generation model (TEACH, Independent or Joint). Use ``teach.load()``."""

    def __init__(self, native: Any):
        self._native = native

    @property
    def method(self) -> str:
        """'teach', 'independent' or 'joint'."""
        return self._native.method

    @property
    def fps(self) -> float:
        return self._native.fps

    @property
    def path(self) -> str:
        return str(self._native.path)

    @property
    def vocabulary(self) -> list[str]:
        """The texts the model was trained on (the vocabulary its file carries), most data first."""
        return self._native.vocabulary

    @property
    def past_frames(self) -> int:
        """P, the frames of the previous action TEACH conditions on (0 for other methods)."""
        return self._native.past_frames

    @property
    def default_slerp_window(self) -> int:
        """W, the Slerp window in frames used when ``slerp=None``."""
        return self._native.default_slerp_window

    def generate(self, actions: Sequence[Any], seed: int = 0, samples: int = 1, slerp: int | None = None,
                 align: str = "full", mean: bool = False, threads: int | None = None,
                 ground: bool = True) -> Motion | list[Motion]:
        """Generates one continuous motion that performs ``actions`` in order.

        Args:
            actions: ``[(text, seconds), ...]`` or dicts ``{"text": ..., "seconds": ...}`` /
                ``{"text": ..., "frames": ...}``, e.g. ``[("walk", 3), ("sit down", 2)]``.
            seed: seed of the noise (sample k of ``samples`` uses seed + k, as ``teach generate``).
            samples: number of samples; more than 1 returns a list.
            slerp: Slerp window W in frames at each boundary (0: none; None: the model's, 8).
            align: alignment of each action to the previous one's end: 'full', 'translation'
                or 'none'.
            mean: decode the mean latent instead of a sample (deterministic).
            threads: threads for this call (None: TEACH_THREADS, else every hardware thread).
            ground: foot grounding (the feet rest on the floor where they touch it); False keeps
                the decoded root height.

        Returns:
            A Motion, or a list of ``samples`` Motions.

        Raises:
            TeachError: with the one-line message of ``teach generate``.
        """
        texts, frames = _actions(actions, self.fps)
        if not _is_int(samples) or not 1 <= samples <= _MAX_SAMPLES:
            _fail(f"generate: samples must be a whole number in [1, {_MAX_SAMPLES}], got {samples!r}")
        seed, slerp, align, mean, threads, ground = _options("generate", seed, slerp, align, mean, threads, ground)
        out = [Motion._from_native(self._native.generate(texts, frames, (seed + k) % (_MAX_SEED + 1), slerp, align,
                                                         mean, threads, ground))
               for k in range(samples)]
        return out[0] if samples == 1 else out

    def session(self, seed: int = 0, slerp: int | None = None, align: str = "full", mean: bool = False,
                threads: int | None = None, ground: bool = True, max_actions: int = 10000,
                max_frames: int | None = None) -> "Session":
        """A motion that grows one action at a time (docs/GENERATION.md, "Sessions").

        ``session.append("walk", 3)`` decodes one action and returns the frames that became
        final as a Motion; ``finish()`` returns the rest. What the appends and ``finish()``
        return, concatenated, is ``generate()`` of all the actions with the same options. With
        grounding on, at most ``held_back`` frames (grounding's look-ahead, 2-2.3 s)
        wait for the next append. TEACH and Independent models; a Joint model raises
        TeachError. As a context manager, leaving the block finishes the session::

            with model.session(seed=1) as s:
                s.append("walk", 3)
                s.append("wave hello", 2)
            s.motion.save("live.glb")

        Args are ``generate()``'s; ``max_actions`` and ``max_frames`` (None: the model's longest
        sequence) bound the session.
        """
        seed, slerp, align, mean, threads, ground = _options("session", seed, slerp, align, mean, threads, ground)
        if not _is_int(max_actions) or not 1 <= max_actions <= 1_000_000:
            _fail(f"session: max_actions must be a whole number in [1, 1000000], got {max_actions!r}")
        if max_frames is not None and (not _is_int(max_frames) or not 1 <= max_frames <= 100_000_000):
            _fail(f"session: max_frames must be a positive whole number or None, got {max_frames!r}")
        return Session(self._native.session(seed, slerp, align, mean, threads, ground, int(max_actions),
                                            int(max_frames or 0)), self.fps)

    def encode_text(self, texts: Sequence[str] | str, threads: int | None = None) -> np.ndarray:
        """Sentence embeddings of the model's text encoder: (N, D) float32."""
        return self._native.encode_text(_texts(texts), _threads(threads))

    def explain(self, prompts: Sequence[str] | str, threads: int | None = None) -> list[dict]:
        """What the model knows about each prompt, as ``teach explain --json`` reports it.

        One dict per prompt: ``prompt``; ``verdict``, 'known', 'near' or 'far' (thresholds in
        docs/EXPLAIN.md); ``nearest``, the 5 most similar training texts as dicts ``text``,
        ``similarity`` (cosine of the sentence embeddings), ``pairs`` (training pairs) and
        ``seconds`` (of training motion); ``note``, the line ``teach generate`` prints for a
        far prompt, else None.
        """
        return json.loads(self._native.explain(_texts(prompts, "explain"), _threads(threads)))

    def __repr__(self) -> str:
        return f"<teach.Model {self.method} at {self.fps:g} fps from {self.path}>"


def _options(what: str, seed: Any, slerp: Any, align: Any, mean: Any, threads: Any,
             ground: Any) -> tuple[int, int, str, bool, int, bool]:
    """generate()'s and session()'s options, checked, as the native calls take them."""
    if not _is_int(seed) or not 0 <= seed <= _MAX_SEED:
        _fail(f"{what}: seed must be a whole number in [0, 2^64), got {seed!r}")
    if slerp is None:
        slerp = -1
    elif not _is_int(slerp) or slerp < 0:
        _fail(f"{what}: slerp must be a whole number of frames >= 0 or None, got {slerp!r}")
    if not isinstance(align, str) or align not in ALIGNS:
        _fail(f"unknown alignment {align!r} (known: {', '.join(ALIGNS)})")
    if not isinstance(mean, bool):
        _fail(f"{what}: mean must be True or False, got {mean!r}")
    if not isinstance(ground, bool):
        _fail(f"{what}: ground must be True or False, got {ground!r}")
    return int(seed), min(int(slerp), 1 << 30), align, mean, _threads(threads), ground


class Session:
    """A motion growing one action at a time; made by ``Model.session()``.

    One thread at a time uses a session (a lock serializes calls); other threads may run their
    own sessions on the same Model meanwhile.
    """

    def __init__(self, native: Any, fps: float):
        self._native = native
        self._fps = fps
        self._lock = threading.Lock()

    def append(self, action: Any, seconds: float | None = None) -> Motion:
        """Adds one action, ``append("walk", 3)`` or ``append(("walk", 3))`` or a dict with
        ``text`` and ``seconds`` or ``frames``; returns the frames that became final."""
        where = f"action {self.actions + 1}"
        if seconds is not None:
            action = (action, seconds)
        try:
            texts, frames = _actions([action], self._fps)
        except TeachError as e:  # it read one action: name this one
            raise TeachError(str(e).replace("action 1", where, 1)) from None
        with self._lock:
            return Motion._from_native(self._native.append(texts[0], frames[0]))

    def finish(self) -> Motion:
        """The frames held back; then the session takes no more actions until ``reset()``."""
        with self._lock:
            return Motion._from_native(self._native.finish())

    @property
    def motion(self) -> Motion:
        """Every frame returned so far."""
        with self._lock:
            return Motion._from_native(self._native.motion())

    def reset(self) -> None:
        """Empty again, with the same options and seed."""
        with self._lock:
            self._native.reset()

    @property
    def actions(self) -> int:
        return self._native.actions

    @property
    def frames(self) -> int:
        """Frames returned so far."""
        return self._native.frames

    @property
    def held_back(self) -> int:
        """Frames an append holds back for grounding's look-ahead (0 without grounding)."""
        return self._native.held_back

    @property
    def finished(self) -> bool:
        return self._native.finished

    def __enter__(self) -> "Session":
        return self

    def __exit__(self, *exc: Any) -> None:
        if exc[0] is None and not self.finished and self.actions > 0:
            self.finish()


def _threads(threads: Any) -> int:
    if threads is None:
        return 0
    if not _is_int(threads) or not 1 <= threads <= _MAX_THREADS:
        _fail(f"threads must be a whole number in [1, {_MAX_THREADS}] or None, got {threads!r}")
    return int(threads)


def _texts(texts: Any, what: str = "encode_text") -> list[str]:
    if isinstance(texts, str):
        return [texts]
    if isinstance(texts, (bytes, Mapping)) or not isinstance(texts, Iterable):
        _fail(f"{what}: expected a list of str")
    out = list(texts)
    for i, t in enumerate(out, 1):
        _text(t, f"text {i}")
    return out


def shipped_model_path(method: str = "teach") -> str:
    """The shipped model file of 'teach', 'independent' or 'joint'."""
    if not isinstance(method, str):
        _fail(f"unknown method {method!r} (known: {', '.join(METHODS)})")
    return str(_teach.shipped_model_path(method))  # also checks the name


def load(path: str | os.PathLike | None = None, text_encoder: str | os.PathLike | None = None) -> Model:
    """Loads a model file (.safetensors from teach-train); default: the shipped TEACH model.

    ``text_encoder``: the Universal Sentence Encoder Lite folder the model was trained with
    (default: the one in the library's data folder).
    """
    path = _path(path, "load: the model path") if path is not None else shipped_model_path("teach")
    enc = _path(text_encoder, "load: the text encoder folder") if text_encoder is not None else ""
    return Model(_teach.Model.load(path, enc))


def load_motion(path: str | os.PathLike) -> Motion:
    """Reads a result .npz written by ``Motion.save`` or ``teach generate``."""
    return Motion._from_native(_teach.load_motion(_path(path, "load_motion: the path")))


_encoder = None
_encoder_lock = threading.Lock()


def encode_text(texts: Sequence[str] | str, threads: int | None = None) -> np.ndarray:
    """Universal Sentence Encoder Lite embeddings of ``texts``: (N, 512) float32."""
    global _encoder
    with _encoder_lock:
        if _encoder is None:
            _encoder = _teach.SentenceEncoder.load("")
    return _encoder.encode(_texts(texts), _threads(threads))


def similarity(a: np.ndarray, b: np.ndarray) -> float | np.ndarray:
    """Cosine similarity of two embeddings (1-D), or the (N, M) matrix of two stacks (2-D)."""
    try:
        a = np.asarray(a, dtype=np.float32)
        b = np.asarray(b, dtype=np.float32)
    except (TypeError, ValueError):
        _fail("similarity: expected arrays of numbers")
    if a.ndim == 1 and b.ndim == 1:
        return _teach.similarity(a, b)
    if a.ndim == 2 and b.ndim == 2:
        return np.array([[_teach.similarity(x, y) for y in b] for x in a], dtype=np.float64)
    _fail("similarity: expected two 1-D embeddings or two 2-D stacks of them")
