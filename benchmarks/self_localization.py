"""Experiment: self-localisation against the kitchen counter from straight edges alone.

Renders a stereo set looking at the kitchen counter from the robot's home spot
(1.3 m from the counter's front, the paper's Fig. 6 view of the sink), then,
frame by frame, gives the recogniser a camera pose that is wrong by a random
offset (up to ``--max-offset`` in x and y and ``--max-yaw`` in yaw) and lets it
localise the camera against the counter with the edge cue only.  Reports the
camera's position and rotation errors against the rendered truth, and the
prior's, so the correction is visible, and how many frames were confident
(with ``--spot kitchen_counter/sink_front`` the camera sees little more than
the counter's front edge: a slide along it must be flagged).  The issue's target: median at most
2 cm and 2 deg.

``--layout rgbd --cues all --prior-6dof 0.05 3`` rehearses the harder case: an
RGB-D frame, the counter's own cues (depth too), and a camera prior 5 cm off in
a random 3-D direction and turned 3 deg about a random axis (height, roll and
pitch wrong too, which the counter's ``xy_yaw`` search cannot move; the depth
image's planes must fix them).

    python benchmarks/self_localization.py [--frames 8] [--seed 7]
        [--layout stereo|rgbd] [--cues edges|all] [--prior-6dof METRES DEGREES]
        [--stereo-depth sparse|dense]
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=8)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--spot", default="home", help="where the robot looks from")
    parser.add_argument("--max-offset", type=float, default=0.06, help="[m] per axis")
    parser.add_argument("--max-yaw", type=float, default=3.0, help="[deg]")
    parser.add_argument("--layout", default="stereo", choices=["stereo", "rgbd"])
    parser.add_argument(
        "--cues",
        default="edges",
        choices=["edges", "all"],
        help="edges only, or the counter's own cues",
    )
    parser.add_argument(
        "--prior-6dof",
        type=float,
        nargs=2,
        default=None,
        metavar=("METRES", "DEGREES"),
        help="a 6-DoF prior error of these sizes in random directions "
        "(instead of --max-offset / --max-yaw)",
    )
    parser.add_argument("--stereo-depth", default="sparse", choices=["sparse", "dense"])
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
    rng = np.random.default_rng(args.seed)
    pos, rot, prior_pos, confident, reasons = [], [], [], [], []
    overrides = (
        CueOverrides(enabled={"shape": False, "color": False, "edges": True})
        if args.cues == "edges"
        else CueOverrides()
    )
    with tempfile.TemporaryDirectory() as tmp:
        set_dir = render_image_set(
            kb,
            robot,
            RenderOptions(
                layout=args.layout,
                frames=args.frames,
                seed=args.seed,
                spot=args.spot,
                look_at=["kitchen_counter"],
            ),
            Path(tmp) / "selfloc",
        ).out
        for f in open_image_set(set_dir):
            if not isinstance(f, Frame):
                continue
            error: tuple[float, ...]
            if args.prior_6dof is None:
                dx, dy = rng.uniform(-args.max_offset, args.max_offset, 2)
                dyaw = np.radians(rng.uniform(-args.max_yaw, args.max_yaw))
                error = (dx, dy, dyaw)
            else:
                d, a = rng.normal(size=3), rng.normal(size=3)
                error = (
                    *(d / np.linalg.norm(d) * args.prior_6dof[0]),
                    *(a / np.linalg.norm(a) * np.radians(args.prior_6dof[1])),
                )
            rec = Recognizer(
                kb,
                RecognitionOptions(
                    objects=[],
                    localize=["kitchen_counter"],
                    overrides=overrides,
                    seed=int(rng.integers(1 << 30)),
                    camera_prior_error=error,
                    features=FeatureParams(stereo_dense=args.stereo_depth == "dense"),
                ),
            )
            loc = rec.process(f).localization[0]
            pos.append(loc.error_position)
            rot.append(np.degrees(loc.error_rotation))
            prior_pos.append(float(np.linalg.norm(error[:3] if len(error) == 6 else error[:2])))
            confident.append(loc.recognized)
            reasons.append(loc.reason)
    med_p, med_r = float(np.median(pos)), float(np.median(rot))
    result = {
        "experiment": "self_localization",
        "spot": args.spot,
        "frames": len(pos),
        "layout": args.layout,
        "cues": args.cues,
        "prior_6dof": args.prior_6dof,
        "prior_error_median_m": round(float(np.median(prior_pos)), 4),
        "position_error_median_m": round(med_p, 4),
        "rotation_error_median_deg": round(med_r, 2),
        "position_error_max_m": round(float(np.max(pos)), 4),
        "rotation_error_max_deg": round(float(np.max(rot)), 2),
        "confident": int(np.sum(confident)),
        "worst_confident_error_m": (
            round(float(np.max(np.array(pos)[confident])), 4) if any(confident) else None
        ),
        "worst_confident_error_deg": (
            round(float(np.max(np.array(rot)[confident])), 2) if any(confident) else None
        ),
        "reasons": sorted({r for r in reasons if r}),
        "seconds": round(time.perf_counter() - t0, 1),
        "pass": med_p <= 0.02 and med_r <= 2.0,
    }
    print(json.dumps(result, indent=2))
    return 0 if result["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
