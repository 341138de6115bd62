"""OpenCLIP features. Tests marked ``clip`` run in .venv-clip (``bash scripts/test-clip.sh``).

The unmarked ones need no torch: bbox arithmetic and the missing-checkpoint
error, which is raised before open_clip is imported.
"""

from __future__ import annotations

import numpy as np
import pytest

from eif_agent.errors import MissingDataError
from eif_agent.perception import (
    CHECKPOINT_ENV,
    CHECKPOINT_FLAG,
    TINY_CLIP_NAME,
    FeatureExtractor,
    OpenCLIPFeatures,
    RegionAttention,
    extract_observation,
)
from eif_agent.perception.openclip import instance_boxes, resolve_checkpoint


def test_boxes_use_the_column_max_for_columns() -> None:
    instance = np.zeros((6, 12), np.int32)
    instance[2:4, 1:11] = 5  # wide, not tall: the authors' bug would end columns at row max 3
    instance[0, 0] = 2
    boxes = instance_boxes(instance, np.array([2, 5], np.int32))
    assert boxes.tolist() == [[0, 0, 0, 0], [2, 3, 1, 10]]


def test_missing_checkpoint_names_the_flag_and_the_env_var(tmp_path, monkeypatch) -> None:
    monkeypatch.delenv(CHECKPOINT_ENV, raising=False)
    for given in (None, tmp_path / "missing.safetensors"):
        with pytest.raises(MissingDataError) as err:
            OpenCLIPFeatures(checkpoint=given)
        assert CHECKPOINT_FLAG in str(err.value) and CHECKPOINT_ENV in str(err.value)
    weights = tmp_path / "w.pt"
    weights.write_bytes(b"x")
    monkeypatch.setenv(CHECKPOINT_ENV, str(weights))
    assert resolve_checkpoint() == weights


# ------------------------------------------------------------ needs open_clip
@pytest.fixture(scope="module")
def tiny_clip():
    pytest.importorskip("open_clip")
    return OpenCLIPFeatures.from_config(seed=0)


@pytest.mark.clip
def test_tiny_model_end_to_end(tiny_clip, house_frame) -> None:
    assert isinstance(tiny_clip, FeatureExtractor) and tiny_clip.dim == 32
    ff = extract_observation(tiny_clip, house_frame)
    ids = np.unique(house_frame.instance)
    assert ff.instance_ids.tolist() == ids[ids != 0].tolist()
    assert ff.instance_features.shape == (len(ff.instance_ids), 32)
    assert ff.instance_features.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(ff.image_feature), 1.0, atol=1e-5)
    h, w = house_frame.instance.shape
    boxes = instance_boxes(house_frame.instance, ff.instance_ids)
    kept = (boxes[:, 1] - boxes[:, 0] + 1) * (boxes[:, 3] - boxes[:, 2] + 1) >= 0.005 * h * w
    norms = np.linalg.norm(ff.instance_features, axis=1)
    np.testing.assert_allclose(norms[kept], 1.0, atol=1e-5)
    np.testing.assert_array_equal(norms[~kept], 0.0)
    text = tiny_clip.encode_text(["a mug", "a cup", "a mug"])
    assert text.shape == (3, 32)
    np.testing.assert_allclose(np.linalg.norm(text, axis=1), 1.0, atol=1e-5)
    np.testing.assert_array_equal(text[0], text[2])
    c, wgt = RegionAttention(tiny_clip).step(ff.image_feature, ["Sofa"])
    assert 0.0 < c < 1.0 and wgt == 1.0


@pytest.mark.clip
def test_small_masks_are_skipped(tiny_clip) -> None:
    instance = np.zeros((64, 64), np.int32)
    instance[:32, :32] = 1  # a quarter of the image
    instance[40:42, 40:42] = 2  # 4 px: 0.001 of the image < 0.005
    rgb = np.random.default_rng(0).integers(0, 255, (64, 64, 3), dtype=np.uint8)
    ff = tiny_clip.extract(rgb, instance, {1: "Sofa", 2: "Pen"})
    # one kept mask: α = 1, so its feature is g itself (spec §3.2)
    np.testing.assert_allclose(ff.feature_of(1), ff.image_feature, atol=1e-5)
    np.testing.assert_array_equal(ff.feature_of(2), 0.0)


@pytest.mark.clip
def test_checkpoint_round_trip(tiny_clip, tmp_path, house_frame, monkeypatch) -> None:
    import torch

    monkeypatch.delenv(CHECKPOINT_ENV, raising=False)
    path = tmp_path / "tiny.pt"
    torch.save(tiny_clip.model.state_dict(), path)
    loaded = OpenCLIPFeatures(TINY_CLIP_NAME, checkpoint=path)
    a, b = extract_observation(tiny_clip, house_frame), extract_observation(loaded, house_frame)
    np.testing.assert_allclose(a.instance_features, b.instance_features, atol=1e-5)
    np.testing.assert_allclose(loaded.encode_text(["a mug"]), tiny_clip.encode_text(["a mug"]), atol=1e-5)
    other = OpenCLIPFeatures.from_config(seed=1)
    assert not np.allclose(other.encode_text(["a mug"]), tiny_clip.encode_text(["a mug"]))


@pytest.mark.clip
def test_missing_checkpoint_with_open_clip_installed(monkeypatch) -> None:
    pytest.importorskip("open_clip")
    monkeypatch.delenv(CHECKPOINT_ENV, raising=False)
    with pytest.raises(MissingDataError) as err:
        OpenCLIPFeatures(TINY_CLIP_NAME, checkpoint="/nonexistent/clip.safetensors")
    assert CHECKPOINT_FLAG in str(err.value) and CHECKPOINT_ENV in str(err.value)
    with pytest.raises(MissingDataError, match="not in the local cache"):
        OpenCLIPFeatures("ViT-B-32", pretrained_tag="laion2b_s34b_b79k", cache_dir="/nonexistent/cache")
