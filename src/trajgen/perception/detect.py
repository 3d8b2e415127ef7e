"""detect_object: segment a query in a frame, fit boxes, print them for the model
(the printout is written and read back by trajgen.perception.printout)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from trajgen.perception.box import DEFAULT_PARAMS, Box3D, BoxFitParams, fit_box
from trajgen.perception.camera import Camera
from trajgen.perception.labels import check_query
from trajgen.perception.printout import DetectionResult, format_detections
from trajgen.perception.segment import Detection, Segmenter, SimSegmenter
from trajgen.sim.types import Frame

__all__ = ["detect"]


def detect(
    frame: Frame,
    query: str,
    segmenter: Segmenter | None = None,
    params: BoxFitParams = DEFAULT_PARAMS,
    measure: Callable[[Detection], Box3D | None] | None = None,
) -> DetectionResult:
    """Segment `query` in `frame` (default: SimSegmenter), fit one box per
    instance from the frame's depth, and build the printout. measure: where the
    boxes come from instead of the depth (e.g. the simulator's ground truth,
    trajgen.perception.truth.true_box); the printout is the same. A query longer than
    trajgen.perception.labels.MAX_QUERY_CHARS is refused (ValueError naming the limit)."""
    check_query(query)
    if frame.depth is None and measure is None:
        raise ValueError("detect needs a frame rendered with depth")
    seg = segmenter if segmenter is not None else SimSegmenter()
    found = tuple(seg.segment(frame, query))
    if measure is not None:
        boxes = tuple(measure(d) for d in found)
    else:
        assert frame.depth is not None
        camera = Camera.from_info(frame.camera)
        boxes = tuple(_fit(d, frame.depth, camera, params) for d in found)
    detections = tuple(replace(d, box=b) for d, b in zip(found, boxes, strict=True))
    return DetectionResult(query, detections, format_detections(query, detections, params.table_z))


def _fit(
    d: Detection, depth: NDArray[np.float32], camera: Camera, params: BoxFitParams
) -> Box3D | None:
    if d.mask is None:
        raise ValueError(f"the segmenter returned {d.name!r} without a mask")
    return fit_box(d.mask, depth, camera, params)
