"""Small analytic scenes shared by the perception tests."""

from trajgen.sim.types import SegmentLabel


def label(
    seg_id: int,
    object_name: str,
    category: str,
    *,
    part: str | None = None,
    synonyms: tuple[str, ...] = (),
    colour: str = "",
) -> SegmentLabel:
    return SegmentLabel(seg_id, object_name, category, part, synonyms, colour)


def yaw_error(a: float, b: float, period: float) -> float:
    """|a - b| modulo period (the symmetry of the measured angle)."""
    d = (a - b) % period
    return min(d, period - d)
