"""A simulated step's samples and checks as JSON-ready data (SI units, degrees named so)."""

from __future__ import annotations

from typing import Any

import numpy as np

from kbtool.simulation.measures import Sample
from kbtool.simulation.stabiliser import StabiliserStats
from kbtool.simulation.verdict import Check


def _finite(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None


def _drift(values: dict[str, tuple[float, float]]) -> dict[str, dict[str, float]]:
    return {k: {"shift_m": a, "turn_deg": float(np.degrees(b))} for k, (a, b) in values.items()}


def check_json(c: Check) -> dict[str, Any]:
    """One check: name, ok, worst value, limit, unit, reason."""
    return {
        "name": c.name,
        "ok": bool(c.ok),
        "value": _finite(c.value),
        "limit": _finite(c.limit),
        "unit": c.unit,
        "reason": c.reason,
    }


def sample_json(x: Sample) -> dict[str, Any]:
    """One sample's measures."""
    pour = None
    if x.pour is not None:
        pour = {
            "off_axis_m": x.pour[0],
            "height_m": x.pour[1],
            "tilt_deg": float(np.degrees(x.pour[2])),
        }
    return {
        "t": x.t,
        "base_tilt_deg": float(np.degrees(x.base_tilt)),
        "planned_tilt_deg": float(np.degrees(x.planned_tilt)),
        "base_error_m": x.base_error,
        "com_margin_m": _finite(x.com_margin),
        "foot_slip_m": x.foot_slip,
        "penetration_m": x.penetration,
        "penetration_bodies": list(x.penetration_bodies),
        "torque_ratio": x.torque_ratio,
        "torque_joint": x.torque_joint,
        "tracking_error": x.tracking_error,
        "held": _drift(x.held),
        "moved": _drift(x.moved),
        "joints": x.joints,
        "pour": pour,
    }


def stabiliser_json(x: StabiliserStats) -> dict[str, Any]:
    """What the stabiliser did over a step: on or off, its largest servo target offset."""
    return {
        "enabled": x.enabled,
        "peak_target_offset_rad": x.peak_target_offset,
    }
