"""Pictures of egocentric frames: depth and segmentation made visible, frame strips, GIFs."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image

from eif_agent.envs.base import Observation


def colorize_depth(depth: np.ndarray, max_depth: float = 6.0) -> np.ndarray:
    """Near is bright, far is dark (a viridis-like ramp without matplotlib's cost)."""
    t = np.clip(depth / max_depth, 0.0, 1.0)
    r = (255 * (1.0 - t) ** 1.5).astype(np.uint8)
    g = (255 * (1.0 - t) * 0.85 + 30 * t).astype(np.uint8)
    b = (110 + 100 * t).astype(np.uint8)
    return np.stack([r, g, b], axis=-1)


def colorize_instance(instance: np.ndarray) -> np.ndarray:
    """A stable pseudo-random colour per instance id; structure (id 0) is dark grey."""
    ids = instance.astype(np.uint32)
    h = (ids * np.uint32(2654435761)) & np.uint32(0xFFFFFF)
    rgb = np.stack([(h >> 16) & 255, (h >> 8) & 255, h & 255], axis=-1).astype(np.uint8)
    rgb = (rgb // 2 + 100).astype(np.uint8)
    rgb[instance == 0] = (45, 45, 50)
    return rgb


def frame_strip(observations: Sequence[Observation], max_frames: int = 8) -> np.ndarray:
    """Rows RGB / depth / segmentation, one column per observation (evenly subsampled)."""
    if not observations:
        raise ValueError("no observations to draw")
    idx = np.linspace(0, len(observations) - 1, min(max_frames, len(observations))).round().astype(int)
    cols = []
    for i in idx:
        o = observations[i]
        cols.append(np.concatenate([o.rgb, colorize_depth(o.depth), colorize_instance(o.instance)], axis=0))
    gap = np.full((cols[0].shape[0], 4, 3), 255, np.uint8)
    parts: list[np.ndarray] = []
    for c in cols:
        parts += [c, gap]
    return np.concatenate(parts[:-1], axis=1)


def save_png(image: np.ndarray, out: str | Path) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(out)
    return out


def save_gif(frames: Sequence[np.ndarray], out: str | Path, ms_per_frame: int = 120) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    images = [Image.fromarray(f) for f in frames]
    images[0].save(out, save_all=True, append_images=images[1:], duration=ms_per_frame, loop=0)
    return out
