"""Shared fixtures: one real sentence encoder per test session (loading it takes a few seconds)."""

from __future__ import annotations

import os

import numpy as np
import pytest

from eif_agent.envs.base import Observation
from eif_agent.envs.house.env import HouseEnv

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")


@pytest.fixture(scope="session")
def sentence_features():
    """The default extractor, loaded once; tests that count encoder calls wrap its encoder."""
    from eif_agent.perception.text_features import SentenceEncoderFeatures

    return SentenceEncoderFeatures()


@pytest.fixture(scope="session")
def house_frame() -> Observation:
    """A real 64×64 frame of procedural house 3 with several instances in view."""
    obs = HouseEnv(64, 64).reset(3)
    assert len(np.unique(obs.instance)) > 2
    return obs


class CountingEncoder:
    """Wraps a TextEncoder and counts its encode() calls and texts."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.dim = inner.dim
        self.calls = 0
        self.texts: list[str] = []

    def encode(self, texts: list[str]) -> np.ndarray:
        self.calls += 1
        self.texts.extend(texts)
        return self.inner.encode(texts)
