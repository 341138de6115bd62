"""Per-frame features: the contract between feature extractors and the map.

The paper (spec §3.2) gives every pixel of an instance mask one feature
vector, built from a whole-image embedding ``g`` and an embedding ``r_m`` of
the mask's crop::

    s_m = cos(g, r_m)                    # how typical the crop is of the frame
    α   = softmax_m(s_m)                 # over the masks of this frame
    f_m = normalize(α_m·g + (1−α_m)·r_m) # what each pixel of mask m receives

Pixels covered by several masks receive the normalised sum of those masks'
``f_m``; pixels outside every mask receive zero. Because one mask's pixels
all share ``f_m``, :class:`FrameFeatures` stores one row per instance and
never materialises the ``H × W × D`` tensor: the map projects per instance.
:meth:`FrameFeatures.pixel_features` and :func:`paint_masks` build the
per-pixel tensor for tests and reference only.

Every extractor (text-label default, OpenCLIP) shares :func:`combine_features`,
so the weighting is written once and tested once.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from eif_agent.envs.base import Observation
from eif_agent.errors import InvalidArgumentError

#: Vectors shorter than this are treated as zero by :func:`normalize` (no NaNs from 0/0).
EPS = 1e-12


def normalize(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """L2-normalise along ``axis`` in float32; zero vectors stay zero.

    Zero must survive: it is the paper's "no feature here" value (pixels
    outside every mask, masks too small to crop).
    """
    x = np.asarray(x, dtype=np.float32)
    norm = np.linalg.norm(x, axis=axis, keepdims=True)
    return np.where(norm > EPS, x / np.maximum(norm, EPS), 0.0).astype(np.float32)


def softmax(x: np.ndarray) -> np.ndarray:
    """Numerically stable softmax of a 1-D array (float64 inside, float32 out)."""
    z = np.asarray(x, dtype=np.float64)
    if z.size == 0:
        return z.astype(np.float32)
    e = np.exp(z - z.max())
    return (e / e.sum()).astype(np.float32)


def combine_features(
    image_feature: np.ndarray,
    crop_features: np.ndarray,
    keep: np.ndarray | None = None,
) -> np.ndarray:
    """The authors' per-mask weighting (spec §3.2, steps 3–4), for ``M`` masks.

    ``image_feature`` is ``g`` (D,), ``crop_features`` the ``r_m`` (M, D); both
    are (re)normalised here so callers may pass raw embeddings. ``keep`` (M,)
    bool marks the masks that were actually encoded (OpenCLIP skips masks whose
    bbox covers < 0.005 of the image): only they take part in the softmax, and
    the others get a zero row, exactly as those masks' pixels get nothing in
    the authors' code. Returns ``f`` (M, D) float32, each row unit-length or zero.

    Note the softmax runs on raw cosines (no temperature), as the authors'
    code does, so with many masks α is close to uniform ``1/M``.
    """
    g = normalize(np.asarray(image_feature, dtype=np.float32).reshape(-1))
    r = normalize(np.asarray(crop_features, dtype=np.float32).reshape(-1, g.shape[0]))
    m = r.shape[0]
    keep_mask = np.ones(m, dtype=bool) if keep is None else np.asarray(keep, dtype=bool).reshape(-1)
    if keep_mask.shape[0] != m:
        raise InvalidArgumentError(f"keep has {keep_mask.shape[0]} entries for {m} crop features")
    out = np.zeros_like(r)
    if not keep_mask.any():
        return out
    s = r[keep_mask] @ g  # cos(g, r_m): both unit-length
    alpha = softmax(s)[:, None]
    out[keep_mask] = normalize(alpha * g[None, :] + (1.0 - alpha) * r[keep_mask])
    return out


def paint_masks(masks: np.ndarray, features: np.ndarray) -> np.ndarray:
    """Per-pixel features from possibly overlapping boolean masks (reference only).

    ``masks`` (M, H, W) bool, ``features`` (M, D). A pixel gets the normalised
    sum of the features of the masks covering it, zero if none (spec §3.2
    step 4–5). An instance *label* image has no overlaps; this exists so the
    overlap rule is written down and tested for detectors that do produce them.
    """
    masks = np.asarray(masks, dtype=bool)
    feats = np.asarray(features, dtype=np.float32)
    if masks.ndim != 3 or feats.ndim != 2 or masks.shape[0] != feats.shape[0]:
        raise InvalidArgumentError(
            f"paint_masks needs masks (M, H, W) and features (M, D); got {masks.shape} and {feats.shape}"
        )
    summed = np.einsum("mhw,md->hwd", masks.astype(np.float32), feats)
    return normalize(summed)


@dataclass(frozen=True)
class FrameFeatures:
    """One frame's features, one row per instance id.

    ``instance_ids`` (K,) int32: the non-zero ids present in the frame, sorted.
    ``instance_features`` (K, D) float32: the vector every pixel of that mask
    receives (already combined and normalised; a zero row for a mask that was
    not encoded). ``image_feature`` (D,) float32: the frame's ``g`` (zero when
    nothing is visible), which region attention scores against its prompts.
    """

    instance_ids: np.ndarray
    instance_features: np.ndarray
    image_feature: np.ndarray

    def __post_init__(self) -> None:
        ids, feats, g = self.instance_ids, self.instance_features, self.image_feature
        if ids.ndim != 1 or feats.ndim != 2 or g.ndim != 1:
            raise InvalidArgumentError(
                f"FrameFeatures needs ids (K,), features (K, D), image (D,); got {ids.shape}, {feats.shape}, {g.shape}"
            )
        if feats.shape != (ids.shape[0], g.shape[0]):
            raise InvalidArgumentError(
                f"instance_features {feats.shape} does not match {ids.shape[0]} ids × {g.shape[0]} dims"
            )

    @property
    def dim(self) -> int:
        return int(self.image_feature.shape[0])

    def feature_of(self, instance_id: int) -> np.ndarray:
        """The feature of one instance id (zero if the id is not in this frame)."""
        i = int(np.searchsorted(self.instance_ids, instance_id))
        if i < len(self.instance_ids) and self.instance_ids[i] == instance_id:
            return self.instance_features[i]
        return np.zeros(self.dim, dtype=np.float32)

    def pixel_features(self, instance: np.ndarray) -> np.ndarray:
        """The (H, W, D) per-pixel tensor (reference and tests only).

        Pixels with id 0, or an id this frame has no row for, get zero. The
        map should never call this: at 224² × 1024 it is ~200 MB a frame.
        """
        instance = np.asarray(instance)
        top = int(max(instance.max(initial=0), self.instance_ids.max(initial=0)))
        lut = np.zeros((top + 1, self.dim), dtype=np.float32)
        lut[self.instance_ids] = self.instance_features
        return lut[np.clip(instance, 0, None)]


@runtime_checkable
class TextEmbedder(Protocol):
    """Anything that embeds text into the same space as its image features.

    Region attention needs only this half of an extractor, so its tests (and
    an attention-only ablation) can pass any text embedder.
    """

    dim: int

    def encode_text(self, texts: list[str]) -> np.ndarray:
        """(n, D) float32, rows L2-normalised."""
        ...


@runtime_checkable
class FeatureExtractor(TextEmbedder, Protocol):
    """Turns an RGB frame and its instance masks into :class:`FrameFeatures`.

    ``classes`` maps each non-zero instance id of ``instance`` to its class
    name (build it with :func:`classes_from_segments`). A segmentation model
    would give the same; the extractor never reads ground-truth metadata.
    """

    def extract(self, rgb: np.ndarray, instance: np.ndarray, classes: Mapping[int, str]) -> FrameFeatures: ...


def classes_from_segments(segments: Mapping[int, str]) -> dict[int, str]:
    """Instance id -> class name, from an observation's ``segments`` (id -> objectId)."""
    return {int(i): Observation.class_of(oid) for i, oid in segments.items()}


def extract_observation(extractor: FeatureExtractor, obs: Observation) -> FrameFeatures:
    """``extractor.extract`` on an :class:`Observation` (its rgb, instance and segments)."""
    return extractor.extract(obs.rgb, obs.instance, classes_from_segments(obs.segments))


def instance_areas(instance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ids, pixel counts) of the non-zero ids in an instance image, ids sorted (int32, int64)."""
    instance = np.asarray(instance)
    if instance.ndim != 2:
        raise InvalidArgumentError(f"instance must be (H, W); got shape {instance.shape}")
    if instance.size and instance.min() < 0:
        raise InvalidArgumentError("instance ids must be >= 0 (0 = no object)")
    flat = instance.ravel()
    top = int(flat.max(initial=0))
    if top <= 4 * flat.size:  # bincount is ~10× faster than unique for small ids
        counts = np.bincount(flat, minlength=top + 1)
        ids = np.flatnonzero(counts)
        ids = ids[ids != 0]
        return ids.astype(np.int32), counts[ids].astype(np.int64)
    ids, counts = np.unique(flat, return_counts=True)
    nz = ids != 0
    return ids[nz].astype(np.int32), counts[nz].astype(np.int64)


def check_frame(
    rgb: np.ndarray, instance: np.ndarray, classes: Mapping[int, str]
) -> tuple[np.ndarray, np.ndarray]:
    """Validate one frame's inputs; return (ids, pixel counts) as :func:`instance_areas`.

    Raises :class:`~eif_agent.errors.InvalidArgumentError` naming the fix for
    the mistakes a caller can make: mismatched shapes, a non-RGB image, an
    instance id with no class.
    """
    rgb = np.asarray(rgb)
    instance = np.asarray(instance)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise InvalidArgumentError(f"rgb must be (H, W, 3); got shape {rgb.shape}")
    if rgb.shape[:2] != instance.shape:
        raise InvalidArgumentError(f"rgb {rgb.shape[:2]} and instance {instance.shape} differ in size")
    ids, areas = instance_areas(instance)
    missing = [int(i) for i in ids if int(i) not in classes]
    if missing:
        raise InvalidArgumentError(
            f"no class for instance id(s) {missing[:5]}",
            hint="pass classes=classes_from_segments(obs.segments), which covers every id in obs.instance",
        )
    return ids, areas
