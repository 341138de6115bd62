"""Region attention (eq. 4): prompts, c_i, and w_i in every mode, by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eif_agent.errors import InvalidArgumentError
from eif_agent.perception import RegionAttention, TextEmbedder, attention_prompts

C = [0.5, 0.25, 0.75, 0.1]


class FixedPrompts:
    """A TextEmbedder giving the three prompts the axes e0, e1, e2 (and counting calls)."""

    dim = 3

    def __init__(self) -> None:
        self.calls = 0

    def encode_text(self, texts: list[str]) -> np.ndarray:
        self.calls += 1
        assert len(texts) == 3
        return np.eye(3, dtype=np.float32)


def _weights(mode: str, scores=C, **kw) -> list[float]:
    att = RegionAttention(FixedPrompts(), mode, **kw)
    return [att.weight(c) for c in scores]


def test_prompts() -> None:
    dec, neg, none = attention_prompts(["DiningTable", "Mug", "CoffeeMachine"])
    assert dec == "The image captures one of either a dining table, a mug, or a coffee machine."
    assert neg == "The image does not capture one of either a dining table, a mug, or a coffee machine."
    assert none == "The image captures nothing."
    assert attention_prompts(["Mug"])[0] == "The image captures one of either a mug."
    assert attention_prompts(["Mug", "Mug", "Cup"])[0] == "The image captures one of either a mug, or a cup."
    with pytest.raises(InvalidArgumentError):
        attention_prompts([])


def test_mean_mode_is_the_papers_formula_clipped() -> None:
    # w_i = c_i / ((1/i) Σ_{k≤i} c_k), clipped to [0, 1]
    expected = [1.0, 0.25 / (0.75 / 2), min(0.75 / (1.5 / 3), 1.0), 0.1 / (1.6 / 4)]
    assert expected[2] == 1.0  # 1.5 before clipping
    np.testing.assert_allclose(_weights("mean"), expected)


def test_sum_mode_is_the_authors_code() -> None:
    np.testing.assert_allclose(_weights("sum"), [1.0, 0.25 / 0.75, 0.75 / 1.5, 0.1 / 1.6])


def test_sum_mode_gives_the_c_weighted_mean() -> None:
    rng = np.random.default_rng(1)
    frames, c = rng.normal(size=(6, 5)), rng.uniform(0.1, 1.0, 6)
    att, s = RegionAttention(FixedPrompts(), "sum"), np.zeros(5)
    for f, ci in zip(frames, c, strict=True):
        w = att.weight(ci)
        s = (1 - w) * s + w * f
    np.testing.assert_allclose(s, (c[:, None] * frames).sum(0) / c.sum())


def test_none_mode_is_one_over_i() -> None:
    np.testing.assert_allclose(_weights("none"), [1, 1 / 2, 1 / 3, 1 / 4])


def test_random_mode_is_seeded() -> None:
    a, b, other = _weights("random", seed=7), _weights("random", seed=7), _weights("random", seed=8)
    assert a == b and a != other
    assert all(0.0 <= w <= 1.0 for w in a)
    np.testing.assert_allclose(a, np.random.default_rng(7).uniform(0.0, 1.0, 4))
    att = RegionAttention(FixedPrompts(), "random", seed=7)
    first = [att.weight(0.0) for _ in range(3)]
    att.reset(seed=7)
    assert [att.weight(0.0) for _ in range(3)] == first


def test_reset_starts_a_new_episode() -> None:
    att = RegionAttention(FixedPrompts(), "sum")
    for c in C:
        att.weight(c)
    assert att.step_index == 4
    att.reset()
    assert att.step_index == 0 and att.scores == []
    assert att.weight(0.2) == 1.0


def test_all_zero_scores_fall_back_to_the_running_mean() -> None:
    np.testing.assert_allclose(_weights("mean", [0.0, 0.0]), [1.0, 0.5])


def test_score_by_hand_and_prompt_cache() -> None:
    emb = FixedPrompts()
    g = np.array([0.6, 0.8, 0.0])
    att = RegionAttention(emb, logit_scale=1.0)
    z = math.exp(0.6) + math.exp(0.8) + math.exp(0.0)
    assert att.score(g, ["Mug"]) == pytest.approx(math.exp(0.6) / z, rel=1e-6)
    att100 = RegionAttention(emb)  # default scale 100
    z = math.exp(60 - 80) + 1 + math.exp(-80)
    assert att100.score(g, ["Mug"]) == pytest.approx(math.exp(-20) / z, rel=1e-5)
    assert att100.score(np.zeros(3), ["Mug"]) == pytest.approx(1 / 3)
    calls = emb.calls
    att100.score(g, ["Mug"])
    assert emb.calls == calls  # cached per target tuple
    att100.score(g, ["Mug", "Cup"])
    assert emb.calls == calls + 1
    with pytest.raises(InvalidArgumentError):
        att100.score(np.ones(4), ["Mug"])


def test_ablation_modes_need_no_text() -> None:
    emb = FixedPrompts()
    att = RegionAttention(emb, "none")
    assert att.step(np.ones(3), []) == (0.0, 1.0)
    assert emb.calls == 0


def test_bad_arguments() -> None:
    with pytest.raises(InvalidArgumentError):
        RegionAttention(FixedPrompts(), "softmax")  # type: ignore[arg-type]
    with pytest.raises(InvalidArgumentError):
        RegionAttention(FixedPrompts()).weight(-0.1)
    assert isinstance(FixedPrompts(), TextEmbedder)


def test_target_frames_score_higher_with_the_real_encoder(sentence_features) -> None:
    instance = np.zeros((8, 8), np.int32)
    instance[:4] = 1
    instance[4:] = 2
    rgb = np.zeros((8, 8, 3), np.uint8)
    att = RegionAttention(sentence_features)
    targets = ["Mug", "CoffeeMachine"]
    relevant = sentence_features.extract(rgb, instance, {1: "Mug", 2: "CoffeeMachine"})
    unrelated = sentence_features.extract(rgb, instance, {1: "Sofa", 2: "Bed"})
    assert att.logit_scale == sentence_features.logit_scale == 10.0
    c_rel, c_unrel = att.score(relevant.image_feature, targets), att.score(unrelated.image_feature, targets)
    assert 0.0 < c_unrel < c_rel < 1.0
    assert c_rel - c_unrel > 0.1
    # why the text extractor declares its own scale: CLIP's 100 saturates text–text cosines
    clip_scale = RegionAttention(sentence_features, logit_scale=100.0)
    assert clip_scale.score(unrelated.image_feature, targets) > 0.99
    w1 = att.weight(c_unrel)
    w2 = att.weight(c_rel)
    assert w1 == 1.0 and w2 == 1.0  # above the running mean: clipped to 1
    assert att.weight(c_unrel) < 1.0
