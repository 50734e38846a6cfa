"""Experiment: recognition with 20% of the image occluded, +-30% brightness and sensor noise.

Renders a stereo set of the cup and the tea bottle at random on the bar counter,
then perturbs copies of it: a grey patch over 20% of both images (placed so
that at least half of the cup stays visible), brightness scaled by 0.7 and by
1.3, and Gaussian noise of 8 grey levels. Each variant is recognised with the
bundled knowledge; a frame succeeds when the object is recognised within 2 cm.
Each variant's rate must be at least 90% of the clean one.

    python benchmarks/robustness.py [--frames 20]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).parent))

from lighting_conditions import success_rate  # noqa: E402


def perturb_set(src: Path, dst: Path, kind: str, rng: np.random.Generator) -> None:
    """A copy of a stereo set with every colour image perturbed."""
    from kbtool.sensors.images import read_color, read_mask, write_color

    shutil.copytree(src, dst)
    gt = json.loads((src / "scene_gt.json").read_text())
    for left in sorted((dst / "left").iterdir()):
        im_id = int(left.stem)
        right = dst / "right" / left.name
        imgs = [read_color(left, 10**8), read_color(right, 10**8)]
        h, w = imgs[0].shape[:2]
        if kind == "occlusion":
            cup = [k for k, g in enumerate(gt[str(im_id)]) if g.get("instance") == "cup"]
            mask = read_mask(src / "mask_visib" / f"{im_id:06d}_{cup[0]:06d}.png", 10**8) \
                if cup else np.zeros((h, w), bool)
            ph, pw = int(h * np.sqrt(0.2)), int(w * np.sqrt(0.2))
            for _ in range(200):
                y, x = rng.integers(0, h - ph), rng.integers(0, w - pw)
                covered = mask[y:y + ph, x:x + pw].sum()
                if not mask.any() or covered <= 0.5 * mask.sum():
                    break
            for im in imgs:
                im[y:y + ph, x:x + pw] = 128
        elif kind.startswith("brightness"):
            gain = float(kind.split("_")[1])
            imgs = [np.clip(im.astype(np.float32) * gain, 0, 255).astype(np.uint8) for im in imgs]
        elif kind == "noise":
            imgs = [np.clip(im + rng.normal(0, 8, im.shape), 0, 255).astype(np.uint8)
                    for im in imgs]
        write_color(left, imgs[0])
        write_color(right, imgs[1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=20)
    parser.add_argument("--seed", type=int, default=31)
    args = parser.parse_args(argv)
    from kbtool.knowledge.knowledge_base import load_knowledge
    from kbtool.knowledge.robot_loading import load_robot
    from kbtool.tasks.render_set import RenderOptions, render_image_set

    t0 = time.perf_counter()
    kb_dir = REPO / "knowledge" / "kitchen"
    kb = load_knowledge(kb_dir)
    robot = load_robot(REPO / "robots" / "kbhumanoid.yaml")
    rng = np.random.default_rng(args.seed)
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        clean = render_image_set(kb, robot, RenderOptions(
            frames=args.frames, seed=args.seed, randomize=True, look_at=["cup", "tea_bottle"],
            target_jitter=0.02), tmp / "clean").out
        cues = {"shape": True, "color": True, "edges": False}
        rows["clean"] = success_rate(kb_dir, clean, ["cup"], cues)["cup"]
        for kind in ("occlusion", "brightness_0.7", "brightness_1.3", "noise"):
            perturb_set(clean, tmp / kind, kind, rng)
            rows[kind] = success_rate(kb_dir, tmp / kind, ["cup"], cues)["cup"]
    base = rows["clean"]
    table = {k: {"success": v, "vs_clean": round(v / base, 3) if base else None}
             for k, v in rows.items()}
    result = {"experiment": "robustness", "object": "cup", "frames": args.frames,
              "table": table, "seconds": round(time.perf_counter() - t0, 1),
              "pass": all(v["vs_clean"] is not None and v["vs_clean"] >= 0.9
                          for v in table.values())}
    print(json.dumps(result, indent=2))
    return 0 if result["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
