"""Experiment: full 6-DoF recognition of a tea bottle lying on its side.

The bottle lies on the bar counter (rolled 90 degrees), rendered from the
robot's head in a stereo set; a copy of the kitchen knowledge recognises it in
``6dof`` state from a world-state prior 3 cm and about 15 degrees off.  A frame
succeeds when ADD-S is under 10% of the bottle's diameter.

    python benchmarks/six_dof.py [--frames 20]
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=20)
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args(argv)
    from kbtool import (
        RecognitionOptions,
        RenderOptions,
        load_knowledge,
        load_robot,
        open_image_set,
        recognize_set,
        render_image_set,
    )
    from kbtool.evaluation.evaluate import evaluate  # per-frame figures, not the task's report
    from kbtool.geometry.transforms import make_transform, rpy_to_matrix
    from kbtool.knowledge.schema import Pose
    from kbtool.knowledge.schema.state import InstanceState
    from kbtool.knowledge.world_state import update_world_state

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        kb_dir = tmp / "kitchen"
        shutil.copytree(
            REPO / "knowledge" / "kitchen", kb_dir, ignore=shutil.ignore_patterns("state")
        )
        p = kb_dir / "objects" / "tea_bottle.yaml"
        # full 6-DoF from a world-state prior: the spread says how far off the prior may be
        text = re.sub(r"state: xy\b", "state: 6dof", p.read_text())
        text = re.sub(r"spread: \{[^}]*\}", "spread: {position: 0.04, rotation: 0.35}", text)
        p.write_text(text)
        kb = load_knowledge(kb_dir)
        robot = load_robot(REPO / "robots" / "kbhumanoid.yaml")
        lying = make_transform(rpy_to_matrix([np.pi / 2, 0.0, 0.4]), [0.95, 1.0, 0.9 + 0.036])
        set_dir = render_image_set(
            kb,
            robot,
            RenderOptions(
                frames=args.frames,
                seed=args.seed,
                poses={"tea_bottle": lying},
                look_at=["tea_bottle"],
            ),
            tmp / "lying",
        ).out
        prior = lying @ make_transform(rpy_to_matrix([0.15, -0.12, 0.2]), [0.02, -0.02, 0.01])
        update_world_state(
            kb.world_state_path,
            "kitchen",
            {"tea_bottle": InstanceState(pose=Pose.from_matrix(prior))},
        )
        kb = load_knowledge(kb_dir)
        report = recognize_set(
            kb, open_image_set(set_dir), RecognitionOptions(objects=["tea_bottle"], seed=args.seed)
        )
        from kbtool.vision.results import estimates

        ev = evaluate(
            estimates(report.frames), open_image_set(set_dir).gt, kb, objects=["tea_bottle"]
        )
    s = ev.overall
    result = {
        "experiment": "six_dof",
        "object": "tea_bottle lying on its side",
        "frames": args.frames,
        "add_s_success_rate": s.add_success_rate,
        "add_s_mean_fraction_of_diameter": s.add_mean,
        "te_median_m": s.te_median,
        "re_median_deg": s.re_median_deg,
        "seconds": round(time.perf_counter() - t0, 1),
        "pass": s.add_success_rate >= 0.8,
    }
    print(json.dumps(result, indent=2))
    return 0 if result["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
