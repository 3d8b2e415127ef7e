"""Perception: camera model, 3-D boxes from masks and depth, segmenters,
the detect_object printout (written and parsed back into Detection / Box3D),
and object tracks for success detection; camera frame sources and trackers for a
real set-up."""

from trajgen.perception.box import (
    Box3D,
    BoxFitParams,
    fit_box,
    points_to_box,
    side_yaw,
)
from trajgen.perception.camera import Camera, look_at
from trajgen.perception.detect import detect
from trajgen.perception.labels import Query, parse_query
from trajgen.perception.models import MaskModel, ModelSegmenter
from trajgen.perception.printout import (
    GENERIC_QUERY,
    PRINTOUT_FORMAT,
    DetectionResult,
    format_box,
    format_detections,
    parse_printout,
)
from trajgen.perception.segment import (
    Detection,
    SegmentationError,
    Segmenter,
    SimSegmenter,
)
from trajgen.perception.sources import (
    Calibration,
    EndOfStreamError,
    FrameSource,
    RealSenseSource,
    RecordedSource,
    RecordingError,
    load_calibration,
    write_recording,
)
from trajgen.perception.track_table import (
    TableTrack,
    format_paper_tracks,
    format_tracks,
    parse_track_table,
)
from trajgen.perception.trackers import (
    ObjectTracks,
    Observation,
    ResegmentTracker,
    Sam2VideoTracker,
    Tracker,
    TrackerSetupError,
)
from trajgen.perception.tracking import (
    GRIPPER,
    BoxMemo,
    Track,
    Tracks,
    gripper_track,
    track,
    track_from_trace,
)

__all__ = [
    "GENERIC_QUERY",
    "GRIPPER",
    "PRINTOUT_FORMAT",
    "Box3D",
    "BoxFitParams",
    "BoxMemo",
    "Calibration",
    "Camera",
    "Detection",
    "DetectionResult",
    "EndOfStreamError",
    "FrameSource",
    "MaskModel",
    "ModelSegmenter",
    "ObjectTracks",
    "Observation",
    "Query",
    "RealSenseSource",
    "RecordedSource",
    "RecordingError",
    "ResegmentTracker",
    "Sam2VideoTracker",
    "SegmentationError",
    "Segmenter",
    "SimSegmenter",
    "TableTrack",
    "Track",
    "Tracker",
    "TrackerSetupError",
    "Tracks",
    "detect",
    "fit_box",
    "format_box",
    "format_detections",
    "format_paper_tracks",
    "format_tracks",
    "gripper_track",
    "load_calibration",
    "look_at",
    "parse_printout",
    "parse_query",
    "parse_track_table",
    "points_to_box",
    "side_yaw",
    "track",
    "track_from_trace",
    "write_recording",
]
