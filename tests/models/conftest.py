"""Shared fixtures: one real sentence encoder per session (the models use it to parse and to score)."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")


@pytest.fixture(scope="session")
def embedder():
    """The process-wide default encoder, so models built without one share it too."""
    from eif_agent.models.embeddings import default_embedder

    return default_embedder()
