"""What the simulation did, written as a plan folder that ``kbtool view --plan`` animates.

:func:`write_replay` writes ``plan.json`` and ``trajectory.csv`` in the layout
``kbtool plan`` writes, with the simulated robot configuration at each sample
instead of the planned one, and at each key posture the manipulated object
where the simulation had it.  ``plan.json`` says ``"simulated": true``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from kbtool.io.atomic_write import write_text_atomic
from kbtool.io.json_file import dumps_json
from kbtool.simulation.simulator import StepRecord

BASE = ["time", "base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw"]


def write_replay(plan: dict[str, Any], names: list[str], rec: StepRecord, out: Path) -> list[Path]:
    """Write the simulated motion of one step into ``out``; returns the two files.

    Args:
        plan: the step's plan.json data.
        names: its joint columns.
        rec: what the simulation recorded.
        out: the folder.
    """
    times = np.array([s.t for s in rec.samples])
    poses = rec.poses.get(str(plan.get("instance")))
    keys = []
    for k in plan.get("keyframes", []):
        if not times.size or k["t"] > times[-1] + 1e-9:
            continue
        key = dict(k)
        if poses is not None:
            i = int(np.clip(np.searchsorted(times, k["t"]), 0, len(poses) - 1))
            key["T_world_object"] = [[float(v) for v in row] for row in poses[i]]
        keys.append(key)
    data = {**plan, "keyframes": keys, "simulated": True}
    data.pop("trajectory", None)
    js = out / "plan.json"
    write_text_atomic(js, dumps_json(data, indent=1, path=js))
    rows = [",".join([*BASE, *names])]
    for t, q in zip(times, rec.q, strict=True):
        rows.append(",".join([f"{t:.4f}", *(f"{v:.6f}" for v in q)]))
    csv = out / "trajectory.csv"
    write_text_atomic(csv, "\n".join(rows) + "\n")
    return [js, csv]
