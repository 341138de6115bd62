"""Perception: pixel features (spec §3.2) and dynamic region attention (spec §3.4).

- :class:`SentenceEncoderFeatures`: the offline default, instance labels
  embedded by all-MiniLM-L6-v2 (D = 384).
- :class:`OpenCLIPFeatures`: the paper's CLIP features, from local weights
  (``[clip]`` extra; imported lazily, so this package never needs torchvision).
- :class:`HashingTextFeatures`: a torch-free test double for other layers.
- :class:`RegionAttention`: the frame scores ``c_i`` and fusion weights ``w_i``.

This layer imports only :mod:`eif_agent.envs` and :mod:`eif_agent.errors`.
"""

from eif_agent.perception.attention import (
    DEFAULT_LOGIT_SCALE,
    MODES,
    AttentionMode,
    RegionAttention,
    attention_prompts,
)
from eif_agent.perception.base import (
    FeatureExtractor,
    FrameFeatures,
    TextEmbedder,
    classes_from_segments,
    combine_features,
    extract_observation,
    normalize,
    paint_masks,
)
from eif_agent.perception.openclip import (
    CHECKPOINT_ENV,
    CHECKPOINT_FLAG,
    TINY_CLIP_CONFIG,
    TINY_CLIP_NAME,
    OpenCLIPFeatures,
)
from eif_agent.perception.text_features import (
    HashingTextEncoder,
    HashingTextFeatures,
    SentenceEncoderFeatures,
    TextEncoder,
    TextLabelFeatures,
    class_words,
    describe,
)

__all__ = (
    "CHECKPOINT_ENV",
    "CHECKPOINT_FLAG",
    "DEFAULT_LOGIT_SCALE",
    "MODES",
    "TINY_CLIP_CONFIG",
    "TINY_CLIP_NAME",
    "AttentionMode",
    "FeatureExtractor",
    "FrameFeatures",
    "HashingTextEncoder",
    "HashingTextFeatures",
    "OpenCLIPFeatures",
    "RegionAttention",
    "SentenceEncoderFeatures",
    "TextEmbedder",
    "TextEncoder",
    "TextLabelFeatures",
    "attention_prompts",
    "class_words",
    "classes_from_segments",
    "combine_features",
    "describe",
    "extract_observation",
    "normalize",
    "paint_masks",
)
