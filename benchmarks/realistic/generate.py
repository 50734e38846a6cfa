"""Generate the realistic benchmark: Cycles renders of the kitchen's cup and tea bottle.

For each split (``test``: the measured sequence, ``train``: a separate sequence
for learning colour histograms) one scene is drawn (``layout.draw_scene``), and
rendered under both lights by Blender's Cycles (``blender_scene.py``, run in a
Python that has ``bpy``), then post-processed here: Kinect-like depth
(``depth_noise.kinect_depth``), 2 grey levels of camera read noise, and written
as an RGB-D set and a stereo set in BOP form (``bop_writer.write_sets``)::

    OUT/<split>/<light>/{rgbd,stereo}/

    nice -n 19 python benchmarks/realistic/generate.py --out out/realistic \\
        --frames 10 --width 320 --height 240 --samples 24

``bpy`` (``pip install 'kbtool[bench]'``) pins numpy < 2; where the main
environment has numpy 2, install bpy into its own environment and pass its
Python with ``--bpy-python`` (or ``KBTOOL_BPY_PYTHON``).  Renders run under
``nice -n 19``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import bop_writer  # noqa: E402
import depth_noise  # noqa: E402
import layout  # noqa: E402

#: Kinect dropout per rendered label: the bottle's dark glass mostly returns nothing.
LABEL_DROPOUT = {1: 0.02, 2: 0.6, 3: 0.02}
SPLITS = {"test": 0, "train": 7919}


def render(spec: dict, out: Path, python: str) -> None:
    """Run the Blender side on one spec (niced); raises on failure."""
    out.mkdir(parents=True, exist_ok=True)
    spec_path = out / "spec.json"
    spec_path.write_text(json.dumps(spec))
    cmd = ["nice", "-n", "19", python, str(HERE / "blender_scene.py"), str(spec_path), str(out)]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def post_process(
    raw: Path,
    geometry: Path,
    frames: int,
    K: np.ndarray,
    cameras: np.ndarray,
    rng: np.random.Generator,
) -> list[dict]:
    """Rendered images + exact geometry -> sensor frames (noisy depth, read noise)."""
    import cv2

    noise = depth_noise.KinectNoise(label_dropout=LABEL_DROPOUT)
    out = []
    for i in range(frames):
        g = np.load(geometry / f"{i:06d}.npz")
        images = []
        for side in ("left", "right"):
            im = cv2.imread(str(raw / f"{i:06d}_{side}.png"), cv2.IMREAD_COLOR)
            if im is None:
                raise FileNotFoundError(raw / f"{i:06d}_{side}.png")
            images.append(np.clip(im + rng.normal(0.0, 2.0, im.shape), 0, 255).astype(np.uint8))
        labels = g["labels"]
        out.append(
            {
                "left": images[0],
                "right": images[1],
                "depth": depth_noise.kinect_depth(g["depth"], labels, K, rng, noise),
                "labels": np.where(labels == 3, 2, labels),
                "T_world_cam": cameras[i],
            }
        )
    return out


def generate(
    out: Path,
    seed: int,
    frames: int,
    train_frames: int,
    width: int,
    height: int,
    samples: int,
    python: str,
) -> dict:
    """Render and write every split and light; returns a summary."""
    t0 = time.perf_counter()
    summary: dict = {
        "seed": seed,
        "frames": frames,
        "train_frames": train_frames,
        "width": width,
        "height": height,
        "samples": samples,
        "sets": {},
    }
    K = layout.intrinsics(width, height)
    for split, offset in SPLITS.items():
        n = frames if split == "test" else train_frames
        rng = np.random.default_rng(seed + offset)
        scene = layout.draw_scene(rng, n)
        (out / split).mkdir(parents=True, exist_ok=True)
        (out / split / "scene.json").write_text(
            json.dumps(
                {
                    "poses": {k: v.tolist() for k, v in scene.poses.items()},
                    "cameras": scene.cameras.tolist(),
                    "prior_offset": scene.prior_offset.tolist(),
                }
            )
        )
        for light in layout.LIGHTS:
            raw = out / split / "raw" / light
            render(layout.scene_spec(scene, light, width, height, samples), raw, python)
            sensor = post_process(
                raw,
                out / split / "raw" / "geometry",
                n,
                K,
                scene.cameras,
                np.random.default_rng(seed + offset + 1),
            )
            info = {
                "generator": "benchmarks/realistic/generate.py",
                "renderer": "blender cycles",
                "seed": seed,
                "split": split,
                "light": light,
                "samples": samples,
            }
            sets = bop_writer.write_sets(
                out / split / light,
                sensor,
                K,
                layout.BASELINE,
                scene.poses,
                layout.TARGETS,
                scene.prior_offset,
                info,
            )
            summary["sets"][f"{split}/{light}"] = {k: str(v) for k, v in sets.items()}
    summary["seconds"] = round(time.perf_counter() - t0, 1)
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("out/realistic"))
    p.add_argument("--seed", type=int, default=2027)
    p.add_argument("--frames", type=int, default=10, help="frames of the test sequence")
    p.add_argument("--train-frames", type=int, default=3, help="frames of the training sequence")
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=240)
    p.add_argument("--samples", type=int, default=24, help="Cycles samples per pixel (denoised)")
    p.add_argument(
        "--bpy-python",
        default=os.environ.get("KBTOOL_BPY_PYTHON", sys.executable),
        help="a Python that can import bpy",
    )
    a = p.parse_args(argv)
    s = generate(
        a.out, a.seed, a.frames, a.train_frames, a.width, a.height, a.samples, a.bpy_python
    )
    print(json.dumps(s, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
