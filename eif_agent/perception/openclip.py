"""OpenCLIP pixel features, as the paper computes them (spec §3.2), from local weights only.

Install with the ``[clip]`` extra, in an environment whose torch and
torchvision match (``bash scripts/test-clip.sh`` builds ``.venv-clip`` with
torch 2.14.1 + torchvision 0.29.1; PyPI's torchvision does not import beside
the CPU torch 2.13.0 of the default ``.venv``). ``open_clip`` and ``torch``
are imported inside the class, so the default install never needs them.

Per frame: ``g`` is the CLIP embedding of the whole frame; each instance
mask whose bounding box covers at least 0.005 of the image is cropped to its
bbox and embedded as ``r_m``; smaller masks are skipped and get a zero
feature. Then :func:`~eif_agent.perception.base.combine_features`.
One fix to the authors' code: their crop used the *row* maximum as the
column bound; here columns run to the column maximum (bounds inclusive).

Weights never download. Pass ``checkpoint=`` a local file (the CLI's
``--clip-checkpoint``, or ``$EIF_CLIP_CHECKPOINT``), or a ``pretrained_tag``
plus a ``cache_dir`` where that tag's file already lies (a Hugging Face hub
cache or open_clip's URL cache); only the local cache is looked at.
:meth:`OpenCLIPFeatures.from_config` builds a small randomly initialised
model for tests.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from eif_agent.errors import InvalidArgumentError, MissingDataError, MissingDependencyError
from eif_agent.perception.base import FrameFeatures, check_frame, combine_features, normalize

#: Environment variable and CLI flag naming a local OpenCLIP checkpoint file.
CHECKPOINT_ENV = "EIF_CLIP_CHECKPOINT"
CHECKPOINT_FLAG = "--clip-checkpoint"

#: The paper's encoder (spec §3.2): ViT-H-14, laion2b_s32b_b79k, 1024-d.
PAPER_MODEL = "ViT-H-14"
PAPER_TAG = "laion2b_s32b_b79k"

#: Masks whose bbox covers less than this fraction of the image are not encoded (spec §3.2).
MIN_BOX_FRACTION = 0.005

#: A tiny CLIP for tests: 32-d embeddings, a 2-layer ViT of width 64 on 32 px
#: images, a 2-layer text tower with the real BPE tokenizer. Runs in well
#: under a second on a CPU; its features mean nothing.
TINY_CLIP_NAME = "eif-tiny-clip"
TINY_CLIP_CONFIG: dict[str, Any] = {
    "embed_dim": 32,
    "vision_cfg": {"image_size": 32, "layers": 2, "width": 64, "head_width": 32, "patch_size": 8},
    "text_cfg": {"context_length": 77, "vocab_size": 49408, "width": 64, "heads": 2, "layers": 2},
}

_INSTALL_HINT = (
    "OpenCLIP needs the [clip] extra with a matching torch/torchvision pair: run `bash scripts/test-clip.sh` "
    "(it builds .venv-clip), or `pip install torch==2.14.1 torchvision==0.29.1 && pip install -e '.[clip]'`"
)


def _import_open_clip() -> tuple[Any, Any]:
    try:
        import open_clip
        import torch
    except (ImportError, RuntimeError) as err:  # torchvision's "operator torchvision::nms does not exist"
        raise MissingDependencyError(f"cannot import open_clip ({err})", hint=_INSTALL_HINT) from err
    return open_clip, torch


def resolve_checkpoint(checkpoint: str | Path | None = None) -> Path:
    """The local checkpoint file: ``checkpoint`` if given, else ``$EIF_CLIP_CHECKPOINT``.

    Raises :class:`~eif_agent.errors.MissingDataError` naming both ways to
    give one; there is deliberately no download fallback.
    """
    value = checkpoint if checkpoint not in (None, "") else os.environ.get(CHECKPOINT_ENV, "")
    how = (
        f"pass {CHECKPOINT_FLAG} /path/to/open_clip_model.safetensors (or set {CHECKPOINT_ENV}); "
        f"the paper used {PAPER_MODEL} {PAPER_TAG}. Nothing is downloaded."
    )
    if not value:
        raise MissingDataError("no OpenCLIP checkpoint given", hint=how)
    path = Path(value).expanduser()
    if not path.is_file():
        raise MissingDataError(f"OpenCLIP checkpoint {path} does not exist", hint=how)
    return path


def _cached_tag_file(open_clip: Any, model_name: str, tag: str, cache_dir: str | Path) -> tuple[Path, dict[str, Any]]:
    """Find a pretrained tag's weights in a local cache without touching the network.

    Returns the file and the tag's preprocessing / QuickGELU settings, which a
    plain file path would not carry.
    """
    cfg = open_clip.get_pretrained_cfg(model_name, tag)
    if not cfg:
        raise InvalidArgumentError(
            f"open_clip knows no pretrained tag {tag!r} for {model_name}",
            hint=f"tags: {', '.join(open_clip.list_pretrained_tags_by_model(model_name)) or 'none'}",
        )
    cache = Path(cache_dir).expanduser()
    found: Path | None = None
    if cfg.get("hf_hub"):
        from huggingface_hub import try_to_load_from_cache

        # open_clip's convention: "org/repo/file.bin", or "org/repo/" for its default file names
        repo, filename = os.path.split(cfg["hf_hub"])
        if filename:
            stem, ext = os.path.splitext(filename)
            names = [f"{stem}.safetensors", filename] if ext in (".bin", ".pth") else [filename]
        else:
            names = ["open_clip_model.safetensors", "open_clip_pytorch_model.bin"]
        for name in names:
            hit = try_to_load_from_cache(repo, name, cache_dir=str(cache))
            if isinstance(hit, str) and Path(hit).is_file():
                found = Path(hit)
                break
    if found is None and cfg.get("url"):
        candidate = cache / os.path.basename(cfg["url"])
        found = candidate if candidate.is_file() else None
    if found is None:
        raise MissingDataError(
            f"{model_name} {tag} is not in the local cache {cache}",
            hint=f"pass {CHECKPOINT_FLAG} /path/to/file (or set {CHECKPOINT_ENV}) instead; nothing is downloaded",
        )
    extra: dict[str, Any] = {
        "image_mean": cfg.get("mean"),
        "image_std": cfg.get("std"),
        "image_interpolation": cfg.get("interpolation"),
        "image_resize_mode": cfg.get("resize_mode"),
        "force_quick_gelu": bool(cfg.get("quick_gelu", False)),
    }
    return found, {k: v for k, v in extra.items() if v is not None}


def instance_boxes(instance: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """(K, 4) int64 inclusive bboxes ``(row_min, row_max, col_min, col_max)`` of each id.

    Columns run to the column maximum (the authors' code used the row
    maximum there, a bug).
    """
    from scipy import ndimage

    instance = np.asarray(instance)
    out = np.zeros((len(ids), 4), dtype=np.int64)
    if len(ids) == 0:
        return out
    slices = ndimage.find_objects(instance, max_label=int(ids.max()))
    for k, i in enumerate(ids):
        rows, cols = slices[int(i) - 1]
        out[k] = (rows.start, rows.stop - 1, cols.start, cols.stop - 1)
    return out


class OpenCLIPFeatures:
    """Real OpenCLIP image features of the frame and of each instance crop.

    ``checkpoint`` (or ``$EIF_CLIP_CHECKPOINT``) is a local weights file for
    ``model_name``; alternatively ``pretrained_tag`` + ``cache_dir`` find a
    tag's file in a local cache. ``precision="fp16"`` matches the paper on a
    GPU; on a CPU keep fp32.
    """

    def __init__(
        self,
        model_name: str = PAPER_MODEL,
        checkpoint: str | Path | None = None,
        *,
        pretrained_tag: str | None = None,
        cache_dir: str | Path | None = None,
        device: str = "cpu",
        precision: str = "fp32",
        min_box_fraction: float = MIN_BOX_FRACTION,
        batch_size: int = 16,
    ) -> None:
        use_cache = pretrained_tag is not None and checkpoint is None and not os.environ.get(CHECKPOINT_ENV)
        if use_cache and cache_dir is None:
            raise MissingDataError(
                f"pretrained_tag={pretrained_tag!r} needs cache_dir= a local cache that holds it",
                hint=f"or pass {CHECKPOINT_FLAG} /path/to/file (or set {CHECKPOINT_ENV}); nothing is downloaded",
            )
        # A missing checkpoint is reported before the import, so the message is
        # the same with or without the [clip] extra installed.
        path = None if use_cache else resolve_checkpoint(checkpoint)
        open_clip, _ = _import_open_clip()
        extra: dict[str, Any] = {}
        if path is None:
            path, extra = _cached_tag_file(open_clip, model_name, str(pretrained_tag), str(cache_dir))
        try:
            model, _, preprocess = open_clip.create_model_and_transforms(
                model_name,
                pretrained=str(path),
                precision=precision,
                device=device,
                pretrained_text=False,  # never fetch HF text-tower weights
                **extra,
            )
        except RuntimeError as err:
            raise MissingDataError(
                f"could not build {model_name} from {path}: {err}",
                hint=f"check that {path} holds {model_name} weights (open_clip.list_models() names the configs)",
            ) from err
        self._setup(model_name, model, preprocess, open_clip.get_tokenizer(model_name), device, min_box_fraction, batch_size)

    @classmethod
    def from_config(
        cls,
        model_name: str = TINY_CLIP_NAME,
        config: Mapping[str, Any] | None = None,
        *,
        seed: int = 0,
        device: str = "cpu",
        min_box_fraction: float = MIN_BOX_FRACTION,
        batch_size: int = 16,
    ) -> OpenCLIPFeatures:
        """A randomly initialised model from a config, for tests: no weights at all.

        ``config`` (an open_clip model config dict) is registered under
        ``model_name``; with no config, ``model_name`` must be
        :data:`TINY_CLIP_NAME` or a built-in open_clip name. ``seed`` makes
        the random weights reproducible.
        """
        open_clip, torch = _import_open_clip()
        if config is None and model_name == TINY_CLIP_NAME:
            config = TINY_CLIP_CONFIG
        if config is not None:
            with tempfile.TemporaryDirectory() as tmp:
                (Path(tmp) / f"{model_name}.json").write_text(json.dumps(dict(config)))
                open_clip.add_model_config(tmp)  # read now; the registry keeps the parsed dict
        if model_name not in open_clip.list_models():
            raise InvalidArgumentError(
                f"no open_clip config named {model_name!r}",
                hint=f"pass config= a model config dict, or use {TINY_CLIP_NAME!r}",
            )
        torch.manual_seed(seed)
        model, _, preprocess = open_clip.create_model_and_transforms(
            model_name, pretrained=None, device=device, pretrained_text=False
        )
        features = cls.__new__(cls)  # skip __init__'s checkpoint loading
        features._setup(model_name, model, preprocess, open_clip.get_tokenizer(model_name), device, min_box_fraction, batch_size)
        return features

    def _setup(
        self,
        model_name: str,
        model: Any,
        preprocess: Any,
        tokenizer: Any,
        device: str,
        min_box_fraction: float,
        batch_size: int,
    ) -> None:
        _, torch = _import_open_clip()
        self._torch = torch
        self.model_name = model_name
        self.model = model.eval()
        self.preprocess = preprocess
        self.tokenizer = tokenizer
        self.device = device
        self.min_box_fraction = float(min_box_fraction)
        self.batch_size = int(batch_size)
        self._text_cache: dict[str, np.ndarray] = {}
        self.dim = int(self._encode_texts(["a photo"]).shape[1])
        # region attention's temperature: the model's own learned scale (100 for trained CLIPs)
        scale = getattr(self.model, "logit_scale", None)
        self.logit_scale = float(scale.exp().item()) if scale is not None else 100.0

    # ----------------------------------------------------------------- text
    def _encode_texts(self, texts: list[str]) -> np.ndarray:
        torch = self._torch
        with torch.inference_mode():
            tokens = self.tokenizer(texts).to(self.device)
            out = self.model.encode_text(tokens).float().cpu().numpy()
        return normalize(out)

    def encode_text(self, texts: list[str]) -> np.ndarray:
        """(n, D) float32, L2-normalised CLIP text embeddings, cached per string."""
        texts = [str(t) for t in texts]
        missing = list(dict.fromkeys(t for t in texts if t not in self._text_cache))
        if missing:
            self._text_cache.update(zip(missing, self._encode_texts(missing), strict=True))
        if not texts:
            return np.zeros((0, self.dim), dtype=np.float32)
        return np.stack([self._text_cache[t] for t in texts])

    # --------------------------------------------------------------- images
    def encode_images(self, images: list[np.ndarray]) -> np.ndarray:
        """(n, D) L2-normalised CLIP embeddings of uint8 (h, w, 3) images (open_clip's eval preprocessing)."""
        from PIL import Image

        torch = self._torch
        if not images:
            return np.zeros((0, self.dim), dtype=np.float32)
        chunks = []
        with torch.inference_mode():
            for start in range(0, len(images), self.batch_size):
                batch = torch.stack(
                    [self.preprocess(Image.fromarray(np.ascontiguousarray(im))) for im in images[start : start + self.batch_size]]
                ).to(self.device)
                dtype = next(self.model.parameters()).dtype
                chunks.append(self.model.encode_image(batch.to(dtype)).float().cpu().numpy())
        return normalize(np.concatenate(chunks))

    def extract(self, rgb: np.ndarray, instance: np.ndarray, classes: Mapping[int, str]) -> FrameFeatures:
        """The paper's per-instance features (spec §3.2) for one frame.

        ``classes`` is only validated: CLIP looks at pixels, not labels. One
        batch holds the frame and every kept crop.
        """
        ids, _ = check_frame(rgb, instance, classes)
        rgb, instance = np.asarray(rgb, dtype=np.uint8), np.asarray(instance)
        h, w = instance.shape
        boxes = instance_boxes(instance, ids)
        box_area = (boxes[:, 1] - boxes[:, 0] + 1) * (boxes[:, 3] - boxes[:, 2] + 1)
        keep = box_area >= self.min_box_fraction * h * w
        crops = [rgb[r0 : r1 + 1, c0 : c1 + 1] for (r0, r1, c0, c1), k in zip(boxes, keep, strict=True) if k]
        emb = self.encode_images([rgb, *crops])
        g = emb[0]
        r = np.zeros((len(ids), self.dim), dtype=np.float32)
        r[keep] = emb[1:]
        return FrameFeatures(ids, combine_features(g, r, keep), g)
