"""Experiment: recognition under dim warm light, with and without that lighting condition learned.

Renders a stereo set of the cup and the tea bottle placed at random on the bar
counter under dim warm light (seeded, not the training seeds), then recognises
both with the bundled knowledge (conditions 'normal' and 'dim_warm') and with a
copy that knows only 'normal'.  A frame succeeds when the object is recognised
within 2 cm of the truth; only objects at least 75 % visible
(BOP's ``visib_fract``) are counted.

    python benchmarks/lighting_conditions.py [--frames 30] [--cues shape,color]
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def visible_enough(set_dir: Path, min_fraction: float = 0.75) -> dict[int, set[str]]:
    """Per image, the instances seen whole enough to count (BOP's visib_fract)."""
    info = json.loads((set_dir / "scene_gt_info.json").read_text())
    gt = json.loads((set_dir / "scene_gt.json").read_text())
    return {int(k): {g["instance"] for g, i in zip(gt[k], rows, strict=True)
                     if i["visib_fract"] >= min_fraction} for k, rows in info.items()}


def success_rate(kb_dir: Path, set_dir: Path, objects: list[str], cues: dict[str, bool],
                 seed: int = 0) -> dict[str, float]:
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.sensors.image_sets import Frame, open_image_set
    from kbtool.vision.cue_models import CueOverrides
    from kbtool.vision.recognition import RecognitionOptions, Recognizer

    kb = load_knowledge(kb_dir)
    rec = Recognizer(kb, RecognitionOptions(objects=objects, seed=seed,
                                            overrides=CueOverrides(enabled=cues)))
    ok = {o: 0 for o in objects}
    n = {o: 0 for o in objects}
    seen = visible_enough(set_dir)
    for f in open_image_set(set_dir):
        if not isinstance(f, Frame):
            continue
        rec.particles.clear()  # every frame on its own: the objects move between frames
        gt = {g.instance: f.T_world_cam @ g.T_m2c for g in f.gt}
        for o in rec.process(f).objects:
            if o.instance not in gt or o.instance not in seen[f.im_id]:  # out of view
                continue
            n[o.instance] += 1
            err = np.linalg.norm(o.T_world_object[:2, 3] - gt[o.instance][:2, 3])
            ok[o.instance] += int(o.recognized and err < 0.02)
    return {o: round(ok[o] / max(n[o], 1), 3) for o in objects}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--seed", type=int, default=500)
    parser.add_argument("--cues", default="shape,color")
    parser.add_argument("--keep", type=Path, default=None, help="also copy the dim set here")
    args = parser.parse_args(argv)
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.robot_loading import load_robot
    from kbtool.scene.shading import Lighting
    from kbtool.tasks.render_set import RenderOptions, render_image_set

    cues = {c: c in args.cues.split(",") for c in ("shape", "color", "edges")}
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        kb = load_knowledge(REPO / "knowledge" / "kitchen")
        robot = load_robot(REPO / "robots" / "kbhumanoid.yaml")
        dim = Lighting(intensity=0.4, ambient=0.18, color=(1.0, 0.78, 0.5))
        set_dir = render_image_set(kb, robot, RenderOptions(
            frames=args.frames, seed=args.seed, randomize=True, lighting=dim,
            look_at=["cup", "tea_bottle"], target_jitter=0.02), tmp / "dim").out
        if args.keep is not None:
            shutil.copytree(set_dir, args.keep, dirs_exist_ok=True)
        normal_only = tmp / "kitchen_normal_only"
        shutil.copytree(REPO / "knowledge" / "kitchen", normal_only,
                        ignore=shutil.ignore_patterns("state"))
        for name in ("cup", "tea_bottle"):
            p = normal_only / "objects" / f"{name}.yaml"
            p.write_text(re.sub(r"\n\s*- \{name: dim_warm[^\n]*", "", p.read_text()))
        both = success_rate(REPO / "knowledge" / "kitchen", set_dir, ["cup", "tea_bottle"], cues)
        only = success_rate(normal_only, set_dir, ["cup", "tea_bottle"], cues)
    result = {"experiment": "lighting_conditions", "frames": args.frames, "cues": args.cues,
              "success_both_conditions": both, "success_normal_only": only,
              "seconds": round(time.perf_counter() - t0, 1)}
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
