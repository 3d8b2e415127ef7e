"""Choosing the segmenter by name, as the command line does (`--detector`, `--weights`).

- sim (default): the simulated camera's segmentation (no weights, no extra packages).
- gdino-sam: GroundingDINO boxes prompting SAM masks; weights in DIR/grounding-dino
  and DIR/sam (each a `save_pretrained` directory of the transformers model).
- owlv2: OWLv2 boxes in DIR/owlv2, with SAM masks when DIR/sam exists.
- langsam: the `lang-sam` package's LangSAM (pip install lang-sam); its checkpoints
  are read from its own cache, or DIR/sam2.pt when given.

Weights load only from local paths; nothing is downloaded.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from trajgen.errors import UsageError
from trajgen.perception.models import LangSamModel, ModelSegmenter, load_grounded_sam, load_owlv2
from trajgen.perception.segment import Segmenter, SimSegmenter

__all__ = ["DETECTORS", "DetectorSetupError", "make_segmenter"]

DETECTORS = ("sim", "langsam", "owlv2", "gdino-sam")
"""The names --detector takes."""

_EXTRA = "pip install 'trajgen[segmenters]' (torch, transformers, pillow)"


class DetectorSetupError(UsageError, ValueError):
    """A detector that cannot be built here; the message says what to install or where
    the weights go."""


def _need_dir(weights: Path | None, sub: str, name: str) -> Path:
    if weights is None:
        raise DetectorSetupError(
            f"--detector {name} needs --weights DIR: a local directory holding {sub}/ "
            "(the model saved with save_pretrained); nothing is downloaded"
        )
    path = Path(weights).expanduser() / sub
    if not path.is_dir():
        raise DetectorSetupError(
            f"--detector {name}: no {sub}/ in {str(weights)!r}; put the model saved with "
            f"save_pretrained there (e.g. {Path(weights) / sub})"
        )
    return path


def _need_transformers(name: str) -> None:
    missing = [m for m in ("torch", "transformers", "PIL") if importlib.util.find_spec(m) is None]
    if missing:
        raise DetectorSetupError(f"--detector {name} needs {', '.join(missing)}: {_EXTRA}")


def make_segmenter(name: str, weights: Path | None = None) -> Segmenter:
    """The segmenter called name; DetectorSetupError naming what is missing."""
    if name not in DETECTORS:
        raise DetectorSetupError(f"unknown detector {name!r}; valid: {', '.join(DETECTORS)}")
    if name == "sim":
        return SimSegmenter()
    if name == "langsam":
        if importlib.util.find_spec("lang_sam") is None:
            raise DetectorSetupError(
                "--detector langsam needs the lang-sam package: pip install lang-sam "
                "(plus torch); its checkpoints go in its own cache, or --weights DIR/sam2.pt"
            )
        from lang_sam import LangSAM  # type: ignore[import-not-found]

        ckpt = None if weights is None else Path(weights).expanduser() / "sam2.pt"
        model = LangSAM(ckpt_path=str(ckpt)) if ckpt is not None and ckpt.is_file() else LangSAM()
        return ModelSegmenter(LangSamModel(model))
    if name == "gdino-sam":
        det, sam = _need_dir(weights, "grounding-dino", name), _need_dir(weights, "sam", name)
        _need_transformers(name)
        return ModelSegmenter(load_grounded_sam(det, sam))
    det = _need_dir(weights, "owlv2", name)
    _need_transformers(name)
    sam_dir = Path(weights).expanduser() / "sam" if weights is not None else None
    return ModelSegmenter(load_owlv2(det, sam_dir if sam_dir and sam_dir.is_dir() else None))
