"""Recorded episodes in the formats of the field: a LeRobot v3.0 dataset from a results
database (export_lerobot), its images re-rendered from each episode's state log."""

from trajgen.export.lerobot import EPISODE_COLUMNS, ExportSummary, export_lerobot
from trajgen.export.selection import NothingToExportError

__all__ = ["EPISODE_COLUMNS", "ExportSummary", "NothingToExportError", "export_lerobot"]
