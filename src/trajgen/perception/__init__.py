"""Perception: camera model, 3-D boxes from masks and depth, segmenters,
the detect_object printout, and object tracks for success detection."""

from trajgen.perception.box import (
    Box3D,
    BoxFitParams,
    fit_box,
    fold_yaw,
    points_to_box,
    side_yaw,
)
from trajgen.perception.camera import Camera, look_at
from trajgen.perception.detect import (
    GENERIC_QUERY,
    PRINTOUT_FORMAT,
    DetectionResult,
    detect,
    format_box,
    format_detections,
)
from trajgen.perception.labels import Query, parse_query
from trajgen.perception.models import MaskModel, ModelSegmenter
from trajgen.perception.segment import (
    Detection,
    SegmentationError,
    Segmenter,
    SimSegmenter,
)
from trajgen.perception.tracking import Track, Tracks, format_tracks, track, track_from_trace

__all__ = [
    "GENERIC_QUERY",
    "PRINTOUT_FORMAT",
    "Box3D",
    "BoxFitParams",
    "Camera",
    "Detection",
    "DetectionResult",
    "MaskModel",
    "ModelSegmenter",
    "Query",
    "SegmentationError",
    "Segmenter",
    "SimSegmenter",
    "Track",
    "Tracks",
    "detect",
    "fit_box",
    "fold_yaw",
    "format_box",
    "format_detections",
    "format_tracks",
    "look_at",
    "parse_query",
    "points_to_box",
    "side_yaw",
    "track",
    "track_from_trace",
]
