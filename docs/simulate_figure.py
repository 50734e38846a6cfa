"""Draw docs/images/simulate_frames.jpg: one simulated step, and what the robot's cameras saw.

Simulates the paper demo's first step (the pour) on kbhumanoid with
``--with-vision`` (or reads a ``kbtool simulate --out`` folder already made),
then puts four frames of the step's video (the viewpoint that shows the hands)
beside the robot's own left and right camera images it was planned from.
Every frame is labelled with its time, its keyframe and what the simulation
measured there (the held objects' shift in the hand), so the picture shows
what happened, not what was planned.

    MUJOCO_GL=egl python docs/simulate_figure.py [SIM_OUT] [--image PATH]

Without SIM_OUT the step is simulated into a temporary folder (about a minute).
"""

from __future__ import annotations

import argparse
import io
import json
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import yaml
from PIL import Image, ImageDraw

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "knowledge" / "kitchen" / "scenarios" / "paper_demo.yaml"
ROBOT = REPO / "robots" / "kbhumanoid.yaml"
#: The keyframes shown, and what each one is in plain words.
MOMENTS = {
    "hold:close": "right hand closed on the cup",
    "grasp": "left hand closed on the bottle",
    "manipulate[2]": "pouring",
    "release": "bottle put back",
}
TILE = (320, 240)
#: Largest file size the README may carry [bytes].
MAX_BYTES = 200_000


def simulate_first_step(out: Path) -> None:
    """Simulate the paper demo's first step with vision into ``out``."""
    from kbtool.tasks.simulate import SimulateRequest, simulate

    doc = yaml.safe_load(SCENARIO.read_text())
    doc["steps"] = doc["steps"][:1]
    scenario = out / "first_step.yaml"
    out.mkdir(parents=True, exist_ok=True)
    scenario.write_text(yaml.safe_dump(doc, sort_keys=False))
    kb = REPO / "knowledge" / "kitchen"
    simulate(SimulateRequest(ROBOT, kb, scenario=scenario, with_vision=True, out=out / "sim"))


def frame_at(video: Path, t: float, fps: float = 10.0) -> Image.Image:
    """The video's frame at ``t`` [s]: an animated GIF through Pillow, an MP4 through ffmpeg."""
    if video.suffix == ".mp4":
        png = subprocess.run(
            ["ffmpeg", "-loglevel", "error", "-ss", f"{t:.3f}", "-i", str(video)]
            + ["-frames:v", "1", "-f", "image2pipe", "-vcodec", "png", "-"],
            capture_output=True,
            check=True,
        ).stdout
        return Image.open(io.BytesIO(png)).convert("RGB").resize(TILE)
    im = Image.open(video)
    im.seek(min(int(round(t * fps)), getattr(im, "n_frames", 1) - 1))
    return im.convert("RGB").resize(TILE)


def caption(tile: Image.Image, lines: list[str]) -> Image.Image:
    """``tile`` with ``lines`` of text on a dark band at its top."""
    draw = ImageDraw.Draw(tile)
    draw.rectangle([0, 0, TILE[0], 6 + 12 * len(lines)], fill=(20, 20, 20))
    for i, line in enumerate(lines):
        draw.text((5, 3 + 12 * i), line, fill=(255, 255, 255))
    return tile


def held_text(sample: dict) -> str:
    """What the held objects did in the hand at one sample."""
    held = sample.get("held") or {}
    parts = [f"{n} {v['shift_m'] * 100:.1f} cm/{v['turn_deg']:.0f} deg" for n, v in held.items()]
    return ("in hand: " + ", ".join(parts)) if parts else "nothing held"


def figure(sim_out: Path) -> Image.Image:
    """The 3 x 2 figure from a ``kbtool simulate --out`` folder (its first step)."""
    report = json.loads((sim_out / "simulation.json").read_text())
    step = report["steps"][0]
    folder = Path(step["plan"])
    keys = {k["label"]: k["t"] for k in json.loads((folder / "plan.json").read_text())["keyframes"]}
    video = next(folder.glob("simulation.*"))
    samples = step["samples"]
    tiles = []
    for label, words in MOMENTS.items():
        t = keys[label]
        sample = min(samples, key=lambda s: abs(s["t"] - t))
        lines = [f"t = {t:.1f} s: {words}", held_text(sample)]
        if sample.get("pour"):
            p = sample["pour"]
            lines.append(
                f"mouth {p['off_axis_m'] * 100:.1f} cm off axis, tilt {p['tilt_deg']:.0f} deg"
            )
        tiles.append(caption(frame_at(video, t), lines))
    found = step.get("recognised_error_m") or {}
    seen = ", ".join(f"{n} {e * 100:.1f} cm" for n, e in found.items())
    for side in ("left", "right"):
        image = Image.open(folder / "camera" / side / "000001.png").convert("RGB").resize(TILE)
        lines = [f"robot's {side} camera, before the step"]
        if side == "left" and seen:
            lines.append(f"recognised, off by: {seen}")
        tiles.append(caption(image, lines))
    rows = [np.concatenate([np.asarray(t) for t in tiles[i : i + 3]], axis=1) for i in (0, 3)]
    return Image.fromarray(np.concatenate(rows, axis=0))


def main() -> None:
    """Write the figure (simulating first when no folder is given)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sim_out", nargs="?", type=Path, help="a kbtool simulate --out folder")
    parser.add_argument("--image", type=Path, default=REPO / "docs/images/simulate_frames.jpg")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="kbtool-figure-") as tmp:
        sim_out = args.sim_out
        if sim_out is None:
            simulate_first_step(Path(tmp))
            sim_out = Path(tmp) / "sim"
        image = figure(sim_out)
    args.image.parent.mkdir(parents=True, exist_ok=True)
    for quality in (85, 75, 65, 55):
        image.save(args.image, quality=quality, optimize=True)
        if args.image.stat().st_size < MAX_BYTES:
            break
    print(f"wrote {args.image} ({args.image.stat().st_size // 1000} kB)")  # noqa: T201


if __name__ == "__main__":
    main()
