"""Draw docs/simulate.png: frames of a ``kbtool simulate --out`` folder and a robot camera image.

Four frames evenly spread over one step's video (the overview that shows the
hands), and the robot's own left (or only) camera image of a with_vision step.

    python docs/simulate_figure.py SIM_OUT [STEP] [docs/simulate.png]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image


def video_frames(path: Path, n: int) -> list[np.ndarray]:
    """``n`` RGB frames evenly spread over an animated GIF (or the MP4's first frames)."""
    im = Image.open(path)
    count = getattr(im, "n_frames", 1)
    out = []
    for i in np.linspace(0, count - 1, n).astype(int):
        im.seek(int(i))
        out.append(np.asarray(im.convert("RGB").resize((320, 240))))
    return out


def main() -> None:
    """Write the figure."""
    out_dir = Path(sys.argv[1])
    step = (
        sys.argv[2]
        if len(sys.argv) > 2
        else sorted(p.name for p in out_dir.iterdir() if p.is_dir())[0]
    )
    target = Path(sys.argv[3]) if len(sys.argv) > 3 else Path(__file__).parent / "simulate.png"
    video = next((out_dir / step).glob("simulation.*"))
    tiles = video_frames(video, 4)
    cams = sorted((out_dir / step / "camera").glob("*/000001.png"))
    if cams:
        tiles.append(np.asarray(Image.open(cams[0]).convert("RGB").resize((320, 240))))
    Image.fromarray(np.concatenate(tiles, axis=1)).save(target)
    print(f"wrote {target}")


if __name__ == "__main__":
    main()
