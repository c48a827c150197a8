# Type stubs of the native half of `teach` (src/python/teach_module.cpp). Use the package
# (teach/__init__.py): it checks arguments and wraps these in Model and Motion.
import os
from typing import Any

import numpy as np

JOINT_NAMES: list[str]
PARENTS: list[int]
REST_OFFSETS: np.ndarray  # (22, 3) float64
Y_UP_TO_Z_UP: np.ndarray  # (3, 3) float64

class TeachError(ValueError): ...

def version() -> str: ...
def shipped_model_path(method: str) -> os.PathLike[str]: ...
def names(what: str) -> list[str]: ...
def seconds_to_frames(seconds: float, where: str, fps: float) -> int: ...

# A motion as a dict: rotations (T,22,3,3), translation (T,3), joints (T,22,3) float64 arrays,
# fps, texts, lengths.
MotionDict = dict[str, Any]

class Model:
    @staticmethod
    def load(path: str, text_encoder_dir: str) -> Model: ...
    method: str
    fps: float
    past_frames: int
    default_slerp_window: int
    max_action_frames: int
    max_total_frames: int
    path: os.PathLike[str]
    vocabulary: list[str]
    sentence_dim: int
    def generate(self, texts: list[str], frames: list[int], seed: int, slerp: int, align: str, mean: bool,
                 threads: int, ground: bool) -> MotionDict: ...
    def session(self, seed: int, slerp: int, align: str, mean: bool, threads: int, ground: bool,
                max_actions: int, max_frames: int) -> Session: ...
    def encode_text(self, texts: list[str], threads: int) -> np.ndarray: ...
    def explain(self, prompts: list[str], threads: int) -> str: ...  # JSON, as teach explain --json

class Session:
    def append(self, text: str, frames: int) -> MotionDict: ...
    def finish(self) -> MotionDict: ...
    def motion(self) -> MotionDict: ...
    def reset(self) -> None: ...
    actions: int
    frames: int
    pending_frames: int
    held_back: int
    finished: bool

class SentenceEncoder:
    @staticmethod
    def load(dir: str) -> SentenceEncoder: ...
    dim: int
    def encode(self, texts: list[str], threads: int) -> np.ndarray: ...

def similarity(a: np.ndarray, b: np.ndarray) -> float: ...
def save_motion(path: str, format: str, rotations: np.ndarray, translation: np.ndarray, joints: np.ndarray,
                fps: float, texts: list[str], lengths: list[int], bvh_scale: float) -> None: ...
def load_motion(path: str) -> MotionDict: ...
