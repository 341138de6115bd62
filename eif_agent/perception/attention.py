"""Dynamic region attention (paper eq. 4, spec §3.4): how much a frame should count.

Each frame ``i`` gets a relevance score ``c_i`` for the objects the current
plan step is about, and a fusion weight ``w_i``; the map then updates
``S_i = (1 − w_i)·S_{i−1} + w_i·F_i`` (the map layer applies it).

**Score.** Three prompts are embedded in the extractor's text space::

    L_dec  = "The image captures one of either a <o1>, a <o2>, …, or a <on>."
    L̄_dec  = "The image does not capture one of either a <o1>, …, or a <on>."
    L_none = "The image captures nothing."

``c_i`` is the probability of ``L_dec`` under a softmax over the three
logits ``τ·cos(g_i, L)``, with ``g_i`` the frame's image feature and ``τ``
the logit scale. CLIP multiplies its image–text cosines by a learned
``exp(logit_scale)`` that ends training clamped at 100: the cosines of one
image with different captions differ by hundredths, and without the scale
the softmax would give ≈1/3 for every frame. So ``τ`` is the embedder's own
``logit_scale`` attribute when it has one (OpenCLIP: the checkpoint's learned
value), else 100. The label-embedding extractors declare 10: their
text–text cosines differ by tenths, and at 100 every frame scores c ≈ 1.

**Weight** (``mode``):

- ``"mean"`` (default, the paper's text): ``w_i = c_i / ((1/i)·Σ_{k≤i} c_k)``,
  clipped to [0, 1]. A frame more relevant than the running average would
  get ``w_i > 1``, which makes ``1 − w_i`` negative: the update would stop
  being a convex combination and push the old map through zero. Clipping
  keeps every ``S_i`` a blend of past and present.
- ``"sum"`` (the authors' code): ``w_i = c_i / Σ_{k≤i} c_k`` (so ``w_1 = 1``);
  then ``S_i`` is exactly the ``c``-weighted mean of all frames so far.
- ``"none"`` (ablation): ``w_i = 1/i``, the uniform running mean.
- ``"random"`` (ablation): ``w_i`` uniform in [0, 1] from a seeded generator.

**Targets come from the planner.** The authors build ``o1..on`` from the
episode's ground-truth expert plan, which an agent in an unknown house does
not have. Here the caller passes the classes named by the planner's current
step; this module never reads ground truth.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np

from eif_agent.errors import InvalidArgumentError
from eif_agent.perception.base import TextEmbedder, normalize, softmax
from eif_agent.perception.text_features import class_words

AttentionMode = Literal["mean", "sum", "none", "random"]
MODES: tuple[str, ...] = ("mean", "sum", "none", "random")

#: CLIP's logit scale at the end of training (exp(4.6052) = 100), for embedders that declare none.
DEFAULT_LOGIT_SCALE = 100.0


def _either(words: Sequence[str]) -> str:
    items = [f"a {w}" for w in words]
    if len(items) == 1:
        return items[0]
    return ", ".join(items[:-1]) + ", or " + items[-1]


def attention_prompts(targets: Sequence[str]) -> tuple[str, str, str]:
    """``(L_dec, L̄_dec, L_none)`` for target class names (split into lower-case words).

    ``attention_prompts(["DiningTable", "Mug"])[0]`` is
    ``"The image captures one of either a dining table, or a mug."``
    """
    words = list(dict.fromkeys(class_words(t) for t in targets if str(t).strip()))
    if not words:
        raise InvalidArgumentError(
            "region attention needs at least one target class",
            hint="pass the classes named by the planner's current step, e.g. ['Mug', 'CoffeeMachine']",
        )
    either = _either(words)
    return (
        f"The image captures one of either {either}.",
        f"The image does not capture one of either {either}.",
        "The image captures nothing.",
    )


class RegionAttention:
    """Scores frames against the current targets and turns scores into fusion weights.

    One instance per episode: call :meth:`reset` when the episode (or the
    house) changes. ``targets`` are passed in by the caller on every call
    (the planner's step); nothing here reads ground truth. Prompt
    embeddings are cached per target tuple, so a step's frames cost one dot
    product each.
    """

    def __init__(
        self,
        embedder: TextEmbedder,
        mode: AttentionMode = "mean",
        *,
        logit_scale: float | None = None,
        seed: int = 0,
    ) -> None:
        """``logit_scale=None`` takes ``embedder.logit_scale`` if it has one, else 100."""
        if mode not in MODES:
            raise InvalidArgumentError(f"unknown attention mode {mode!r}", hint=f"choose one of {', '.join(MODES)}")
        self.embedder = embedder
        self.mode: AttentionMode = mode
        if logit_scale is None:
            logit_scale = float(getattr(embedder, "logit_scale", DEFAULT_LOGIT_SCALE))
        self.logit_scale = float(logit_scale)
        self.seed = seed
        self._rng = np.random.default_rng(seed)
        self._prompt_cache: dict[tuple[str, ...], np.ndarray] = {}
        self.scores: list[float] = []
        self.weights: list[float] = []

    def reset(self, seed: int | None = None) -> None:
        """Forget the episode's scores; with ``seed``, restart the random mode's generator.

        Without ``seed`` the generator runs on, so a run of many episodes is
        reproducible from the constructor's seed alone; pass the episode's
        seed to make each episode reproducible on its own (parallel runs).
        The prompt cache is kept: embeddings do not depend on the episode.
        """
        self.scores.clear()
        self.weights.clear()
        if seed is not None:
            self.seed = seed
            self._rng = np.random.default_rng(seed)

    @property
    def step_index(self) -> int:
        """``i`` of the last weighted frame (0 before the first)."""
        return len(self.weights)

    def prompt_features(self, targets: Sequence[str]) -> np.ndarray:
        """(3, D) embeddings of ``(L_dec, L̄_dec, L_none)``, cached per target tuple."""
        key = tuple(targets)
        cached = self._prompt_cache.get(key)
        if cached is None:
            cached = normalize(self.embedder.encode_text(list(attention_prompts(key))))
            self._prompt_cache[key] = cached
        return cached

    def score(self, image_feature: np.ndarray, targets: Sequence[str]) -> float:
        """``c_i``: softmax over the 3 prompts' scaled cosine logits, L_dec's probability.

        A zero image feature (nothing visible) gives equal logits, so c = 1/3.
        """
        g = normalize(np.asarray(image_feature, dtype=np.float32).reshape(-1))
        prompts = self.prompt_features(targets)
        if prompts.shape[1] != g.shape[0]:
            raise InvalidArgumentError(
                f"image feature has {g.shape[0]} dims, the text embedder {prompts.shape[1]}",
                hint="score features from the same extractor that embeds the prompts",
            )
        return float(softmax(self.logit_scale * (prompts @ g))[0])

    def weight(self, c: float) -> float:
        """``w_i`` for this frame's score ``c`` (``i`` counts calls since :meth:`reset`).

        ``none`` and ``random`` ignore ``c`` (it is still recorded).
        """
        c = float(c)
        if not np.isfinite(c) or c < 0.0:
            raise InvalidArgumentError(f"attention score must be a finite c >= 0, got {c}")
        self.scores.append(c)
        i = len(self.scores)
        total = float(np.sum(self.scores, dtype=np.float64))
        if self.mode == "none":
            w = 1.0 / i
        elif self.mode == "random":
            w = float(self._rng.uniform(0.0, 1.0))
        elif total <= 0.0:  # every score so far is 0: no preference, fall back to the running mean
            w = 1.0 / i
        elif self.mode == "sum":
            w = c / total
        else:  # "mean"
            w = min(max(c / (total / i), 0.0), 1.0)
        self.weights.append(w)
        return w

    def step(self, image_feature: np.ndarray, targets: Sequence[str]) -> tuple[float, float]:
        """Score and weight one frame: ``(c_i, w_i)``.

        In ``none`` and ``random`` modes no prompt is embedded (``c_i`` is
        recorded as 0.0), so those ablations need no text encoder call and
        may pass no targets.
        """
        c = self.score(image_feature, targets) if self.mode in ("mean", "sum") else 0.0
        return c, self.weight(c)
