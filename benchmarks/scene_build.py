"""What a unit test's scene costs (not a test): compiling a small scene with and without
the arm, and building its World, interleaved (measure.compare).

python benchmarks/scene_build.py [--json]
"""

from __future__ import annotations

import argparse
import json

from measure import compare, machine  # first: pins thread pools before numpy loads

# isort: split

from trajgen.sim import ObjectSpec, SceneSpec, World, build_scene

SCENE = SceneSpec((ObjectSpec("can_1", "can", 0.0, 0.5), ObjectSpec("bowl_1", "bowl", 0.2, 0.5)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    cmp = compare(
        {
            "scene_with_arm": lambda: build_scene(SCENE),
            "scene_without_arm": lambda: build_scene(SCENE, robot=None),
            "world_with_arm": lambda: World(SCENE),
            "world_without_arm": lambda: World(SCENE, robot=None),
        },
        baseline="scene_with_arm",
        time_cap_s=60,
    )
    out = {
        "machine": machine(),
        "median_ms": {k: round(t.median_s * 1000, 2) for k, t in cmp.timings.items()},
        "rounds": cmp.rounds,
        "settled": cmp.settled,
    }
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        for k, v in out["median_ms"].items():  # type: ignore[attr-defined]
            print(f"{k:>20}: {v:8.2f} ms (median of {cmp.rounds} rounds)")
        print(f"machine: {out['machine']}")


if __name__ == "__main__":
    main()
