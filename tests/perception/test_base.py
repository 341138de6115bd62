"""Spec §3.2 arithmetic on hand-made vectors: α softmax, combination, normalisation, zeros."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eif_agent.errors import InvalidArgumentError
from eif_agent.perception.base import (
    FrameFeatures,
    check_frame,
    classes_from_segments,
    combine_features,
    instance_areas,
    normalize,
    paint_masks,
)


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def test_two_masks_by_hand() -> None:
    g = np.array([1.0, 0.0, 0.0])
    r1 = np.array([0.0, 1.0, 0.0])  # cos(g, r1) = 0
    r2 = np.array([1.0, 1.0, 0.0]) / math.sqrt(2)  # cos(g, r2) = 1/√2
    s = [0.0, 1 / math.sqrt(2)]
    z = sum(math.exp(x) for x in s)
    a1, a2 = math.exp(s[0]) / z, math.exp(s[1]) / z
    expected = np.stack([_unit(a1 * g + (1 - a1) * r1), _unit(a2 * g + (1 - a2) * r2)])
    got = combine_features(g, np.stack([r1, r2]))
    assert got.dtype == np.float32
    np.testing.assert_allclose(got, expected, atol=1e-6)
    # the more typical crop (r2) leans further toward g
    assert got[1] @ g > got[0] @ g


def test_inputs_are_normalised_first() -> None:
    g = np.array([3.0, 4.0, 0.0])
    r = np.array([[0.0, 0.0, 2.0], [5.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    np.testing.assert_allclose(combine_features(7 * g, r * [[10.0], [0.1], [3.0]]), combine_features(g, r), atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(combine_features(g, r), axis=1), 1.0, atol=1e-6)


def test_one_mask_gets_the_image_feature() -> None:
    # softmax over a single mask is 1, so f = normalize(1·g + 0·r) = g
    g = _unit([1.0, 2.0, 2.0])
    np.testing.assert_allclose(combine_features(g, np.array([[0.0, 1.0, 0.0]]))[0], g, atol=1e-6)


def test_skipped_masks_get_zero_and_leave_the_softmax() -> None:
    rng = np.random.default_rng(0)
    g, r = rng.normal(size=8), rng.normal(size=(4, 8))
    keep = np.array([True, False, True, False])
    got = combine_features(g, r, keep)
    np.testing.assert_array_equal(got[~keep], 0.0)
    np.testing.assert_allclose(got[keep], combine_features(g, r[keep]), atol=1e-6)
    np.testing.assert_array_equal(combine_features(g, r, np.zeros(4, bool)), 0.0)
    with pytest.raises(InvalidArgumentError):
        combine_features(g, r, keep[:3])


def test_no_masks() -> None:
    assert combine_features(np.ones(5), np.zeros((0, 5))).shape == (0, 5)


def test_normalize_keeps_zero() -> None:
    out = normalize(np.array([[0.0, 0.0], [3.0, 4.0]]))
    np.testing.assert_array_equal(out[0], 0.0)
    np.testing.assert_allclose(out[1], [0.6, 0.8])
    assert not np.isnan(out).any()


def test_overlaps_are_summed_then_renormalised_and_outside_is_zero() -> None:
    masks = np.zeros((2, 3, 4), dtype=bool)
    masks[0, 0, :3] = True
    masks[1, 0, 2:] = True  # overlaps mask 0 at (0, 2)
    f = np.array([[1.0, 0.0], [0.0, 1.0]])
    px = paint_masks(masks, f)
    assert px.shape == (3, 4, 2)
    np.testing.assert_allclose(px[0, 0], [1.0, 0.0])
    np.testing.assert_allclose(px[0, 3], [0.0, 1.0])
    np.testing.assert_allclose(px[0, 2], [1 / math.sqrt(2), 1 / math.sqrt(2)], atol=1e-6)
    np.testing.assert_array_equal(px[1:], 0.0)
    with pytest.raises(InvalidArgumentError):
        paint_masks(masks[0], f)


def test_pixel_features_match_instance_features() -> None:
    instance = np.array([[0, 2, 2], [5, 5, 0], [0, 0, 9]], dtype=np.int32)
    ids = np.array([2, 5], dtype=np.int32)  # id 9 has no row: its pixels get zero too
    feats = normalize(np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 1.0]]))
    ff = FrameFeatures(ids, feats, normalize(np.ones(3)))
    px = ff.pixel_features(instance)
    assert px.shape == (3, 3, 3)
    for i, row in zip(ids, feats, strict=True):
        np.testing.assert_array_equal(px[instance == i], np.broadcast_to(row, ((instance == i).sum(), 3)))
        np.testing.assert_array_equal(ff.feature_of(int(i)), row)
    np.testing.assert_array_equal(px[(instance == 0) | (instance == 9)], 0.0)
    np.testing.assert_array_equal(ff.feature_of(9), 0.0)
    assert ff.dim == 3


def test_frame_features_checks_shapes() -> None:
    with pytest.raises(InvalidArgumentError):
        FrameFeatures(np.array([1, 2], np.int32), np.zeros((3, 4), np.float32), np.zeros(4, np.float32))
    with pytest.raises(InvalidArgumentError):
        FrameFeatures(np.array([1], np.int32), np.zeros((1, 4), np.float32), np.zeros(5, np.float32))


def test_instance_areas_and_frame_checks() -> None:
    instance = np.array([[0, 7, 7], [3, 7, 0]], dtype=np.int32)
    ids, areas = instance_areas(instance)
    assert ids.tolist() == [3, 7] and areas.tolist() == [1, 3] and ids.dtype == np.int32
    big = np.array([[0, 10**7]], dtype=np.int32)  # sparse ids take the np.unique path
    assert instance_areas(big)[0].tolist() == [10**7]
    with pytest.raises(InvalidArgumentError):
        instance_areas(-instance)
    rgb = np.zeros((2, 3, 3), np.uint8)
    with pytest.raises(InvalidArgumentError, match="no class for instance id"):
        check_frame(rgb, instance, {3: "Mug"})
    with pytest.raises(InvalidArgumentError):
        check_frame(rgb[:1], instance, {3: "Mug", 7: "Cup"})
    with pytest.raises(InvalidArgumentError):
        check_frame(rgb[..., 0], instance, {3: "Mug", 7: "Cup"})


def test_classes_from_segments() -> None:
    segments = {4: "Sofa|+00.59|+00.47|+02.60", 9: "Apple|+01.00|+00.90|+02.00|AppleSliced_1"}
    assert classes_from_segments(segments) == {4: "Sofa", 9: "AppleSliced"}
