"""The learned-segmenter adapters, driven by a fake model (no weights offline)."""

import numpy as np
import pytest

from trajgen.perception import detect
from trajgen.perception.models import (
    BoxMasks,
    DetectorThenSam,
    ModelSegmenter,
    load_grounded_sam,
    load_owlv2,
)
from trajgen.perception.synthetic import Cylinder, render, top_down_camera
from trajgen.sim.types import Frame

from .scenes import label

CANS = [label(i + 1, f"can_{i + 1}", "can") for i in range(3)]
INFO = top_down_camera(320, 240, eye=(0.0, 0.5, 1.0))
XS = (0.15, -0.2, 0.0)
_BASE = render(INFO, [Cylinder(c, x, 0.5, 0.033, 0.12) for c, x in zip(CANS, XS, strict=True)])
FRAME = Frame(
    INFO, np.zeros((240, 320, 3), np.uint8), _BASE.depth, None, {}, 0.0
)  # what a real camera gives: rgb and depth, no ids


class FakeModel:
    """Answers 'can' with the true can masks, a duplicate and a weak false hit."""

    def __init__(self) -> None:
        self.prompts: list[str] = []

    def predict(self, rgb: np.ndarray, text: str) -> list[tuple[np.ndarray, float]]:
        self.prompts.append(text)
        if text != "can":
            return []
        assert _BASE.segmentation is not None
        masks = [(_BASE.segmentation == i + 1, 0.9 - 0.1 * i) for i in range(3)]
        dup = (_BASE.segmentation == 1).copy()
        rows, cols = np.nonzero(dup)
        dup[rows.min() - 1, cols[0]] = True  # the first can again, one pixel larger
        weak = np.zeros((240, 320), bool)
        weak[:30, :30] = True
        return [*masks, (dup, 0.5), (weak, 0.1)]


def test_model_segmenter_thresholds_dedupes_and_orders_left_to_right() -> None:
    model = FakeModel()
    dets = ModelSegmenter(model).segment(FRAME, "the cans")
    assert model.prompts == ["can"]
    assert [d.name for d in dets] == ["can 1", "can 2", "can 3"]
    assert [round(d.score, 2) for d in dets] == [0.8, 0.7, 0.9]  # x = -0.2, 0.0, 0.15
    res = detect(FRAME, "cans", ModelSegmenter(model))
    xs = [b.center[0] for b in res.boxes if b is not None]
    np.testing.assert_allclose(xs, sorted(XS), atol=0.003)


def test_nothing_found_by_a_model_says_so_without_listing() -> None:
    res = detect(FRAME, "banana", ModelSegmenter(FakeModel()))
    assert res.text == (
        'detect_object("banana"): nothing matches. detect_object("objects") finds every '
        "object on the table."
    )


def test_detector_boxes_become_masks() -> None:
    class Boxes:
        def boxes(self, rgb: np.ndarray, text: str) -> list:
            return [((10.2, 20.0, 19.8, 29.5), 0.8)]

    class Sam:
        def masks(self, rgb: np.ndarray, boxes: list) -> list:
            out = np.zeros(rgb.shape[:2], bool)
            out[22:25, 12:15] = True
            return [out for _ in boxes]

    rgb = np.zeros((40, 50, 3), np.uint8)
    [(m, s)] = BoxMasks(Boxes()).predict(rgb, "x")
    rows, cols = np.nonzero(m)
    assert (rows.min(), rows.max(), cols.min(), cols.max(), s) == (20, 29, 11, 19, 0.8)
    [(m2, _)] = DetectorThenSam(Boxes(), Sam()).predict(rgb, "x")
    assert int(m2.sum()) == 9


def test_loaders_refuse_missing_local_weights(tmp_path: object) -> None:
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_grounded_sam("no/such/dir", "no/such/sam")
    with pytest.raises(FileNotFoundError, match="OWLv2"):
        load_owlv2("no/such/owl")
