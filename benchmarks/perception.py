"""Perception speed: box fitting per mask (vectorised vs a per-pixel loop of the
same algorithm, outputs checked equal) and the latency of a whole detect_object
call (render, segment, boxes, printout) at 640x480.

Usage: python benchmarks/perception.py [--json] [--repeats N] [--cap S] [--boxes-only]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from collections import deque
from collections.abc import Callable

from measure import compare, machine  # first: pins thread pools before numpy loads

# isort: split

import cv2
import numpy as np

from trajgen.angles import fold
from trajgen.perception import Box3D, BoxFitParams, Camera, detect, fit_box, side_yaw
from trajgen.perception.synthetic import Cuboid, render, top_down_camera
from trajgen.sim.types import SegmentLabel

PARAMS = BoxFitParams()


def loop_fit_box(
    mask: np.ndarray, depth: np.ndarray, camera: Camera, params: BoxFitParams = PARAMS
) -> Box3D | None:
    """fit_box written the straightforward way: one Python iteration per pixel
    (collect, flood-fill specks, deproject each point with a matrix product)."""
    h, w = mask.shape
    label = [[0] * w for _ in range(h)]
    areas = [0]
    for v in range(h):
        for u in range(w):
            if mask[v, u] and label[v][u] == 0:
                areas.append(0)
                k = len(areas) - 1
                label[v][u] = k
                queue = deque([(v, u)])
                while queue:
                    y, x = queue.popleft()
                    areas[k] += 1
                    for dy in (-1, 0, 1):
                        for dx in (-1, 0, 1):
                            yy, xx = y + dy, x + dx
                            if 0 <= yy < h and 0 <= xx < w and mask[yy, xx] and label[yy][xx] == 0:
                                label[yy][xx] = k
                                queue.append((yy, xx))
    if len(areas) == 1:
        return None
    largest = max(areas[1:])
    rot = camera.world_from_camera[:3, :3]
    t = camera.world_from_camera[:3, 3]
    points = []
    depths = []
    for v in range(h):
        for u in range(w):
            k = label[v][u]
            if k == 0 or areas[k] < params.speck_fraction * largest:
                continue
            z = float(depth[v, u])
            if not (math.isfinite(z) and z > 0):
                continue
            p_cam = np.array([(u - camera.cx) * z / camera.fx, (v - camera.cy) * z / camera.fy, z])
            points.append(rot @ p_cam + t)
            depths.append(z)
    if len(points) < params.min_pixels:
        return None
    above = [p for p in points if p[2] >= params.table_z + params.min_height]
    if len(above) >= params.min_pixels:
        points = above
    xy = np.array([[p[0], p[1]] for p in points], dtype=np.float32)
    hull = cv2.convexHull(xy)
    rect = cv2.minAreaRect(hull)
    hull_area = float(cv2.contourArea(hull))
    corners = cv2.boxPoints(rect).astype(np.float64)
    centre = corners.mean(axis=0)
    s1, s2 = corners[1] - corners[0], corners[2] - corners[1]
    l1, l2 = float(np.hypot(*s1)), float(np.hypot(*s2))
    pad = params.pixel_pad * camera.ground_sample(sum(depths) / len(depths))
    width, length, short = (l1, l2, s1) if l1 <= l2 else (l2, l1, s2)
    yaw_w = side_yaw(float(short[0]), float(short[1]))
    top = max([float(p[2]) for p in points] + [params.table_z])
    return Box3D(
        center=(float(centre[0]), float(centre[1]), (top + params.table_z) / 2),
        width=width + pad,
        length=length + pad,
        height=top - params.table_z,
        yaw_width=yaw_w,
        yaw_length=fold(yaw_w + math.pi / 2),
        n_points=len(points),
        fill=hull_area / (l1 * l2),
    )


def contour_loop_fit_box(
    mask: np.ndarray, depth: np.ndarray, camera: Camera, params: BoxFitParams = PARAMS
) -> Box3D | None:
    """The per-pixel loop of the original authors' code: the mask's outer
    contours, then for every pixel and every contour a cv2.pointPolygonTest;
    pixels inside a non-speck contour are kept. The box step is loop_fit_box's."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    areas = [cv2.contourArea(c) + 0.5 * cv2.arcLength(c, True) + 1.0 for c in contours]
    keep = [
        c for c, a in zip(contours, areas, strict=True) if a >= params.speck_fraction * max(areas)
    ]
    h, w = mask.shape
    inside = np.zeros((h, w), dtype=bool)
    for v in range(h):
        for u in range(w):
            for c in keep:
                if cv2.pointPolygonTest(c, (float(u), float(v)), False) >= 0:
                    inside[v, u] = True
                    break
    return loop_fit_box(inside & mask, depth, camera, params)


def _same(a: Box3D | None, b: Box3D | None) -> bool:
    if a is None or b is None:
        return a is b
    va = [*a.center, a.width, a.length, a.height, a.yaw_width, a.yaw_length, a.top_z, a.fill]
    vb = [*b.center, b.width, b.length, b.height, b.yaw_width, b.yaw_length, b.top_z, b.fill]
    return a.n_points == b.n_points and bool(np.allclose(va, vb, rtol=0, atol=1e-9))


def _median_ms(fn: Callable[[], object], repeats: int) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def bench_boxes(width: int, height: int, cap_s: float) -> dict[str, object]:
    """fit_box vs the per-pixel loop and the authors' contour loop, interleaved in rounds
    (measure.compare); fit_box runs in batches long enough to time (~the loop's length)."""
    info = top_down_camera(width, height, fovy_deg=45.0, eye=(0.0, 0.46, 1.0))
    cam = Camera.from_info(info)
    label = SegmentLabel(1, "sponge_1", "sponge")
    frame = render(info, [Cuboid(label, 0.05, 0.5, math.radians(30), 0.10, 0.066, 0.032)])
    assert frame.segmentation is not None and frame.depth is not None
    mask = frame.segmentation == 1
    mask[3, 3] = True  # a speck, so both versions exercise speck removal
    depth = frame.depth
    fast = fit_box(mask, depth, cam)
    slow = loop_fit_box(mask, depth, cam)
    authors = contour_loop_fit_box(mask, depth, cam)
    t0 = time.perf_counter()
    contour_loop_fit_box(mask, depth, cam)
    one = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(20):
        fit_box(mask, depth, cam)
    batch = max(20, round(one / ((time.perf_counter() - t0) / 20)))

    def vectorised() -> None:
        for _ in range(batch):
            fit_box(mask, depth, cam)

    cmp = compare(
        {
            "vectorised": vectorised,
            "loop": lambda: loop_fit_box(mask, depth, cam),
            "contour_loop": lambda: contour_loop_fit_box(mask, depth, cam),
        },
        baseline="vectorised",
        per_call={"vectorised": batch},
        time_cap_s=cap_s,
    )
    t = cmp.timings
    return {
        "mask_pixels": int(mask.sum()),
        "vectorised_ms_min": round(t["vectorised"].min_s * 1e3, 4),
        "vectorised_ms_median": round(t["vectorised"].median_s * 1e3, 4),
        "loop_ms_median": round(t["loop"].median_s * 1e3, 2),
        "contour_loop_ms_min": round(t["contour_loop"].min_s * 1e3, 2),
        "contour_loop_ms_median": round(t["contour_loop"].median_s * 1e3, 2),
        "speedup": round(1 / cmp.ratios["loop"].median, 1),
        "contour_loop_speedup": round(1 / cmp.ratios["contour_loop"].median, 1),
        "contour_loop_speedup_p25_p75": [
            round(1 / cmp.ratios["contour_loop"].p75, 1),
            round(1 / cmp.ratios["contour_loop"].p25, 1),
        ],
        "contour_loop_speedup_of_mins": round(1 / cmp.ratios["contour_loop"].of_mins, 1),
        "equal": _same(fast, slow),
        "contour_loop_equal": _same(fast, authors),
        "rounds": cmp.rounds,
        "settled": cmp.settled,
    }


def bench_detect(repeats: int) -> dict[str, float | str]:
    try:
        from trajgen.sim.types import ObjectSpec, SceneSpec
        from trajgen.sim.world import World
    except ImportError as exc:
        return {"skipped": f"simulator unavailable: {exc}"}
    objects = (
        ObjectSpec("can_1", "can", -0.2, 0.40),
        ObjectSpec("can_2", "can", 0.1, 0.60, colour="blue"),
        ObjectSpec("sponge_1", "sponge", 0.2, 0.35, yaw=0.4),
        ObjectSpec("bag_1", "chip_bag", -0.1, 0.65, yaw=1.1),
        ObjectSpec("bowl_1", "bowl", 0.3, 0.65),
    )
    world = World(SceneSpec(objects=objects))
    try:
        text = detect(world.render("top"), "cans").text

        def full() -> None:
            detect(world.render("top", width=640, height=480), "cans")

        def no_rgb() -> None:
            detect(world.render("top", width=640, height=480, rgb=False), "cans")

        frame = world.render("top", width=640, height=480)
        out = {
            "detect_object_ms": round(_median_ms(full, repeats), 2),
            "detect_object_no_rgb_ms": round(_median_ms(no_rgb, repeats), 2),
            "render_ms": round(_median_ms(lambda: world.render("top"), repeats), 2),
            "segment_boxes_printout_ms": round(
                _median_ms(lambda: detect(frame, "cans"), repeats * 5), 3
            ),
            "printout": text,
        }
    finally:
        world.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON line of results")
    ap.add_argument("--repeats", type=int, default=20, help="samples per detect timing")
    ap.add_argument("--cap", type=float, default=40.0, help="s per box comparison at most")
    ap.add_argument("--boxes-only", action="store_true", help="skip the detect_object timing")
    args = ap.parse_args()
    results: dict[str, object] = {
        "machine": machine(),
        "box_256x256": bench_boxes(256, 256, args.cap),
    }
    if args.boxes_only:
        print(json.dumps(results) if args.json else results)
        return
    results |= {
        "box_640x480": bench_boxes(640, 480, args.cap),
        "detect_640x480": bench_detect(args.repeats),
    }
    if args.json:
        print(json.dumps(results))
        return
    for name, res in results.items():
        print(name)
        for key, value in res.items():  # type: ignore[attr-defined]
            print(f"  {key}: {value}")


if __name__ == "__main__":
    main()
