"""Settings of the semantic map: grid, height bands, depth range, feature storage, ablations.

One frozen dataclass, so a run's map settings are one value that can be logged,
compared and swapped for an ablation (``MapConfig(features=False)`` is the
paper's "No Feature" row) without touching the map code.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np

from eif_agent.errors import InvalidArgumentError

Attention = Literal["dynamic", "none", "random"]
UpdateMode = Literal["observed", "whole_map"]
Pooling = Literal["max", "mean"]


@dataclass(frozen=True)
class MapConfig:
    """How the semantic map is built. Heights are metres above the floor (y = 0)."""

    resolution: float = 0.05
    """Cell side in metres; 5 cm as the authors' map (paper-code-spec §3.1)."""

    extent_m: float = 32.0
    """Side of the first, square grid centred on the start: a 16 m house from any start inside it, with
    margin. A frame that reaches past it grows the grid (``SemanticMap.grow_to``), so it bounds nothing."""

    obstacle_min_m: float = 0.1
    """Points at or above this height (and below ``obstacle_max_m``) mark obstacles; below it they are floor.

    10 cm, not the authors' 0.12 m: low enough for a bed frame or a rug edge
    to register, high enough that depth noise on the floor does not.
    """

    obstacle_max_m: float = 1.8
    """Points at or above this height do not block (the agent passes under them)."""

    max_height_m: float = 2.3
    """Points at or above this height are dropped: the ceiling would otherwise mark every cell under it
    "explored" even where furniture hides the floor (the authors also drop y >= 2.3 m)."""

    max_depth_m: float = 5.0
    """Pixels farther than this are ignored: far depth is sparse on the grid (one pixel per several
    cells) and, on a real sensor, noisy; the agent walks closer before it needs the detail."""

    object_max_depth_m: float = 8.0
    """Pixels of a segmented object up to this depth still register that object (only the object record:
    occupancy, explored and category stay within ``max_depth_m``). At or below ``max_depth_m`` it is off.

    Why: a small thing across a big room shows a few pixels at 5-8 m, and dropping them hid a bowl on a
    counter for a whole episode (short_dev 77). Its position from far depth is rough; the walk to it
    refines it from nearer frames.
    """

    min_depth_m: float = 0.02
    """Pixels nearer than this are invalid (the renderer's near plane)."""

    stride: int | None = None
    """Use every ``stride``-th pixel in both axes; None picks ``max(1, width // 300)`` per frame.

    Auto gives 1 at 224² and 2 at 600²: about 300 samples across a 90° view
    still put a sample every 3.3 cm at the 5 m depth limit, finer than a
    5 cm cell, and keeps a 600² update near 6 ms instead of ~25 ms.
    """

    min_hits: int = 1
    """Obstacle-band points a cell needs in one frame to count as a hit (raise for noisy depth)."""

    hit_weight: int = 2
    """Added to a cell's occupancy score on a hit frame."""

    miss_weight: int = 1
    """Subtracted on a miss frame (floor seen in the cell, no object or obstacle point there)."""

    score_limit: int = 4
    """The score is clamped to ``[-score_limit, score_limit]``, so old evidence can be overturned."""

    features: bool = True
    """Keep the feature map S. False is the paper's "No Feature" ablation: category map only."""

    pooling: Pooling = "max"
    """How a frame's points are pooled per cell into F_i: ``max`` as the authors (MAX_POOL), or ``mean``."""

    attention: Attention = "dynamic"
    """Which region-attention weight the caller computes (recorded here; the map only receives w_i)."""

    update: UpdateMode = "observed"
    """``observed``: S <- (1-w)S + wF on cells seen this frame; ``whole_map``: the authors' variant that
    also decays every stored row by (1-w)."""

    feature_dtype: str = "float16"
    """Storage dtype of S. float16 halves memory against float32: a house's 100k object cells at
    D = 1024 are 200 MB instead of 400 MB, and pooled unit-norm CLIP-like features lose nothing a
    cosine similarity can see (3 significant digits). Arithmetic runs in float32."""

    initial_feature_rows: int = 4096
    """Starting capacity of the sparse feature buffer; it doubles when full."""

    seed: int = 0
    """Seed for the caller's random attention and any sampling downstream of the map."""

    def __post_init__(self) -> None:
        if self.resolution <= 0 or self.extent_m <= 0:
            raise InvalidArgumentError(f"resolution and extent_m must be positive, got {self}")
        if not 0 <= self.obstacle_min_m < self.obstacle_max_m <= self.max_height_m:
            raise InvalidArgumentError(
                "heights must satisfy 0 <= obstacle_min_m < obstacle_max_m <= max_height_m",
                hint=f"got {self.obstacle_min_m}, {self.obstacle_max_m}, {self.max_height_m}",
            )
        if not 0 < self.min_depth_m < self.max_depth_m:
            raise InvalidArgumentError(f"need 0 < min_depth_m < max_depth_m, got {self.min_depth_m}, {self.max_depth_m}")
        if (self.stride is not None and self.stride < 1) or self.min_hits < 1 or self.initial_feature_rows < 1:
            raise InvalidArgumentError("stride (when given), min_hits and initial_feature_rows must be >= 1")
        if self.hit_weight < 1 or self.miss_weight < 0 or self.score_limit < 1:
            raise InvalidArgumentError("need hit_weight >= 1, miss_weight >= 0, score_limit >= 1")
        if self.pooling not in ("max", "mean"):
            raise InvalidArgumentError(f"pooling must be 'max' or 'mean', got {self.pooling!r}")
        if self.attention not in ("dynamic", "none", "random"):
            raise InvalidArgumentError(f"attention must be dynamic, none or random, got {self.attention!r}")
        if self.update not in ("observed", "whole_map"):
            raise InvalidArgumentError(f"update must be 'observed' or 'whole_map', got {self.update!r}")
        if np.dtype(self.feature_dtype).kind != "f":
            raise InvalidArgumentError(f"feature_dtype must be a float dtype, got {self.feature_dtype!r}")

    def stride_for(self, width: int) -> int:
        """The pixel stride used for frames ``width`` pixels wide."""
        return self.stride if self.stride is not None else max(1, int(width) // 300)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> MapConfig:
        return cls(**data)
