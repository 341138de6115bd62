"""Text embeddings for the offline models: one shared encoder, cached vectors, nearest-name lookups.

The offline planner and controller use the same sentence encoder as the
map's features (all-MiniLM-L6-v2 through
:class:`~eif_agent.perception.text_features.SentenceEncoderFeatures`), so a
target's text embedding and a frontier's map tokens live in one space: the
cosine between them is the frontier's semantic relevance, and the cosine
between two class names is how "a Mug will do for a Cup" is decided when the
equivalence table has nothing to say.

Loading the encoder takes seconds (torch import), so :func:`default_embedder`
builds one per process and everything here accepts any object with
``encode_text(list[str]) -> (n, D)`` (perception's ``TextEmbedder``), e.g.
the hashing test double. The encoder caches every string it has embedded;
class embeddings are averaged over the same templates the map uses
(``class_embeddings``) when the embedder has them.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import numpy as np

from eif_agent.perception.base import TextEmbedder, normalize
from eif_agent.perception.text_features import class_words


@lru_cache(maxsize=1)
def default_embedder() -> TextEmbedder:
    """The process-wide sentence encoder (built on first use; a few seconds)."""
    from eif_agent.perception.text_features import SentenceEncoderFeatures

    return SentenceEncoderFeatures()


def class_vectors(embedder: Any, names: Sequence[str]) -> np.ndarray:
    """(n, D) embeddings of class names in the map's own space.

    Uses the embedder's ``class_embeddings`` (template-averaged, exactly the
    vectors the map's features are built from) when it has one, else the
    embedding of the class's words (``DiningTable`` → "dining table").
    """
    if not names:
        return np.zeros((0, int(embedder.dim)), np.float32)
    if hasattr(embedder, "class_embeddings"):
        return np.asarray(embedder.class_embeddings(list(names)), np.float32)
    return normalize(np.asarray(embedder.encode_text([class_words(n) for n in names]), np.float32))


def text_vectors(embedder: Any, texts: Sequence[str]) -> np.ndarray:
    """(n, D) normalised embeddings of free texts."""
    if not texts:
        return np.zeros((0, int(embedder.dim)), np.float32)
    return normalize(np.asarray(embedder.encode_text(list(texts)), np.float32))


def nearest(
    query: np.ndarray, keys: np.ndarray, labels: Sequence[str], top: int = 3
) -> list[tuple[str, float]]:
    """The ``top`` labels whose key rows have the highest cosine with ``query`` (rows normalised)."""
    if len(labels) == 0:
        return []
    sims = keys @ np.asarray(query, np.float32).ravel()
    order = np.argsort(-sims, kind="stable")[:top]
    return [(labels[i], float(sims[i])) for i in order]


def mean_token(tokens: np.ndarray) -> np.ndarray | None:
    """The normalised mean of a frontier's non-zero token rows, or None when all are zero.

    Zero rows are cells with no stored feature (floor, walls, the authors'
    padding); averaging them in would only shrink the vector, and a
    frontier with nothing but zeros carries no semantic evidence at all.
    """
    t = np.asarray(tokens, np.float32)
    if t.ndim != 2 or t.shape[0] == 0:
        return None
    t = t[np.linalg.norm(t, axis=1) > 1e-8]
    if t.shape[0] == 0:
        return None
    m = t.mean(axis=0)
    n = float(np.linalg.norm(m))
    return None if n < 1e-8 else m / n
