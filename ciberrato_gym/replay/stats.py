"""The noise statistics of a noisy trace's replay: reference and replay drawn from one distribution?

A noisy run cannot be compared record by record (the draws differ), so :func:`noise_statistics`
compares distributions by Kolmogorov–Smirnov tests (reference-traces/README.md, c4noise files):
the IR and compass errors while the robot is still at its start (sensor noise alone) and the
motor noise ratios ν of §3.2 from per-cycle displacements (:func:`motor_ratios`). A p-value
below :data:`STAT_ALPHA` rejects "same distribution".
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..physics.motor import clip_power

STAT_ALPHA = 0.001  # a KS p-value below this rejects "same distribution"


def _rest_prefix(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The leading records at which the robot had not moved yet (sensor noise alone)."""
    first = records[0]["pose"]
    rest = []
    for rec in records:
        if rec["pose"] != first:
            break
        rest.append(rec)
    return rest


def motor_ratios(records: list[dict[str, Any]], min_output: float = 0.03) -> np.ndarray:
    """Per-wheel ν = out / (0.5·in + 0.5·out_prev), from consecutive free (collision-free) poses."""
    ratios = []
    out_prev = (0.0, 0.0)
    inputs = (0.0, 0.0)
    for rec in records:
        x, y, d = rec["pose"]
        nx, ny, nd = rec["next_pose"]
        cmd = rec["cmd"]
        inputs = (0.0, 0.0) if cmd == "finish" else tuple(clip_power(float(c)) for c in cmd)  # type: ignore[assignment]
        rot = math.radians((nd - d + 180.0) % 360.0 - 180.0)
        heading = math.radians(d)
        lin = (nx - x) * math.cos(heading) + (ny - y) * math.sin(heading)
        moved = math.hypot(nx - x, ny - y) > 0
        out = (lin - rot / 2.0, lin + rot / 2.0)
        if moved:
            for k in range(2):
                pred = 0.5 * inputs[k] + 0.5 * out_prev[k]
                if abs(pred) >= min_output:
                    ratios.append(out[k] / pred)
            out_prev = out
        else:  # a collision hides the translation: the filter state is no longer observable
            out_prev = (math.nan, math.nan)
    arr = np.array(ratios)
    return arr[np.isfinite(arr)]


def _compass_errors(records: list[dict[str, Any]]) -> np.ndarray:
    """Compass reading minus true heading, wrapped to [−180, 180) degrees."""
    return np.array([(r["measures"]["compass"] - r["pose"][2] + 180.0) % 360.0 - 180.0 for r in records])


def noise_statistics(ref: list[dict[str, Any]], ours: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """KS tests between reference and replay: IR and compass at rest, motor noise ratios."""
    from scipy.stats import ks_2samp

    stats: dict[str, dict[str, float]] = {}
    r_rest, o_rest = _rest_prefix(ref), _rest_prefix(ours)
    n = min(len(r_rest), len(o_rest))
    for k in range(len(ref[0]["measures"]["ir"])):
        a = np.array([rec["measures"]["ir"][k] for rec in r_rest[:n]])
        b = np.array([rec["measures"]["ir"][k] for rec in o_rest[:n]])
        test = ks_2samp(a, b)
        stats[f"ir[{k}] at rest"] = {"n": n, "ref_mean": a.mean(), "ref_std": a.std(), "our_mean": b.mean(),
                                     "our_std": b.std(), "ks_p": float(test.pvalue)}  # fmt: skip
    ca, cb = _compass_errors(r_rest[:n]), _compass_errors(o_rest[:n])
    stats["compass error at rest"] = {"n": n, "ref_mean": float(ca.mean()), "ref_std": float(ca.std()),
                                      "our_mean": float(cb.mean()), "our_std": float(cb.std()),
                                      "ks_p": float(ks_2samp(ca, cb).pvalue)}  # fmt: skip
    ra, rb = motor_ratios(ref), motor_ratios(ours)
    stats["motor ratio"] = {"n": min(len(ra), len(rb)), "ref_std": float(ra.std()), "our_std": float(rb.std()),
                            "ref_mean": float(ra.mean()), "our_mean": float(rb.mean()),
                            "ks_p": float(ks_2samp(ra, rb).pvalue)}  # fmt: skip
    return stats
