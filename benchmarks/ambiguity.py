"""Experiment: the paper's cup-versus-bottle ambiguity (Okada et al. 2007, Fig. 5).

Renders a stereo set of the cup next to the tea bottle (similar shape, another
colour), both placed at random on the bar counter, and recognises the cup
with the 3D-point cue alone, with points and colour, and with all three cues.
Reports how often the cup's estimate lands on the bottle (confusion) and how
often it is within 2 cm of the cup (success); objects less than 75% visible
are not counted.

The stereo points are kbtool's default (sparse corners) unless
``--stereo-depth dense`` is given.

    python benchmarks/ambiguity.py [--frames 30] [--stereo-depth sparse|dense]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).parent))

from lighting_conditions import visible_enough  # noqa: E402

CUE_SETS = {"points": ("shape",), "points+colour": ("shape", "color"),
            "points+colour+edges": ("shape", "color", "edges")}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--seed", type=int, default=2007)
    parser.add_argument("--stereo-depth", choices=("sparse", "dense"), default="sparse",
                        help="stereo points: corners matched by correlation (kbtool's default) "
                        "or dense SGBM depth (--stereo-depth dense)")
    parser.add_argument("--cue-sets", default=",".join(CUE_SETS), help="which rows to run")
    args = parser.parse_args(argv)
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.robot_loading import load_robot
    from kbtool.sensors.image_sets import Frame, open_image_set
    from kbtool.tasks.render_set import RenderOptions, render_image_set
    from kbtool.vision.cue_models import CueOverrides
    from kbtool.vision.features import FeatureParams
    from kbtool.vision.recognition import RecognitionOptions, Recognizer

    t0 = time.perf_counter()
    kb = load_knowledge(REPO / "knowledge" / "kitchen")
    robot = load_robot(REPO / "robots" / "kbhumanoid.yaml")
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        set_dir = render_image_set(kb, robot, RenderOptions(
            frames=args.frames, seed=args.seed, randomize=True, look_at=["cup", "tea_bottle"],
            target_jitter=0.02), Path(tmp) / "ambiguity").out
        seen = visible_enough(set_dir)
        frames = [f for f in open_image_set(set_dir) if isinstance(f, Frame)]
        for name, cues in CUE_SETS.items():
            if name not in args.cue_sets.split(","):
                continue
            on = {c: c in cues for c in ("shape", "color", "edges")}
            rec = Recognizer(kb, RecognitionOptions(
                objects=["cup"], seed=1, overrides=CueOverrides(enabled=on),
                features=FeatureParams(stereo_dense=args.stereo_depth == "dense")))
            n = confused = found = 0
            for f in frames:
                if not {"cup", "tea_bottle"} <= seen[f.im_id]:
                    continue
                rec.particles.clear()
                gt = {g.instance: f.T_world_cam @ g.T_m2c for g in f.gt}
                est = rec.process(f).objects[0].T_world_object[:2, 3]
                n += 1
                found += int(np.linalg.norm(est - gt["cup"][:2, 3]) < 0.02)
                confused += int(np.linalg.norm(est - gt["tea_bottle"][:2, 3]) < 0.04)
            out[name] = {"frames": n, "cup_within_2cm": round(found / n, 3),
                         "bottle_taken_for_cup": round(confused / n, 3)}
    result = {"experiment": "ambiguity", "stereo_depth": args.stereo_depth, "results": out,
              "seconds": round(time.perf_counter() - t0, 1)}
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
