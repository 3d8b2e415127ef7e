"""Cost of the images the vision settings send: rendering the top camera's RGB at
640x480, encoding it as PNG, drawing detected boxes, and downscaling to a provider limit;
each against the render (what an episode pays anyway for every detection).

Usage: python benchmarks/vision.py [--json] [--cap S]
"""

from __future__ import annotations

import argparse
import json

from measure import compare, machine  # first: pins thread pools before numpy loads

# isort: split

import numpy as np

from trajgen.agent.vision import draw_boxes, resized
from trajgen.environments.sim import DETECTION_SIZE
from trajgen.llm import ImageLimit, encode_png, fit_image
from trajgen.sim import World
from trajgen.tasks import episode_rng, get_task

TASK = "pick_rightmost_can"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--cap", type=float, default=30.0, help="s of timing at most")
    args = parser.parse_args()
    task = get_task(TASK)
    world = World(task.build_scene(episode_rng(task.id, 0, 0)))
    w, h = DETECTION_SIZE
    frame = world.render("top", width=w, height=h)
    assert frame.rgb is not None and frame.segmentation is not None
    rgb = frame.rgb
    masks = [("can", frame.segmentation == i) for i in np.unique(frame.segmentation)[1:4]]
    image = encode_png(rgb, "top")
    half = ImageLimit(max_side_px=w // 2, max_bytes=10**8)
    cmp = compare(
        {
            "render_top_rgb": lambda: world.render(
                "top", width=w, height=h, depth=False, segmentation=False
            ),
            "encode_png": lambda: encode_png(rgb, "top"),
            "draw_boxes_and_encode": lambda: encode_png(draw_boxes(rgb, masks), "top"),
            "resize_to_320_and_encode": lambda: encode_png(resized(rgb, 320), "top"),
            "fit_image_to_half": lambda: fit_image(image, half),
        },
        baseline="render_top_rgb",
        time_cap_s=args.cap,
    )
    world.close()
    out = {
        "machine": machine(),
        "image_px": [w, h],
        "png_bytes": len(image.png),
        **cmp.summary(),
    }
    if args.json:
        print(json.dumps(out))
        return
    print(
        f"top image {w}x{h}: PNG {len(image.png)} bytes; {cmp.rounds} rounds, settled={cmp.settled}"
    )
    for name, t in cmp.timings.items():
        print(f"  {name:26s} min {t.min_s * 1e3:7.2f} ms  median {t.median_s * 1e3:7.2f} ms")


if __name__ == "__main__":
    main()
