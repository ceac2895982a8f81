"""Scores of one episode from its per-hop rows (docs/harness.md, Metrics)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np


def _settle_hops(rows: Sequence[dict[str, Any]], band: float = 0.01, hold: int = 3) -> list[int | None]:
    """Hops after each target change until |error| < band for `hold` hops in a row."""
    out: list[int | None] = []
    targets = [r["target_height"] for r in rows]
    changes = [i for i in range(1, len(rows)) if abs(targets[i] - targets[i - 1]) > 1e-9]
    for c in changes:
        end = next((j for j in changes if j > c), len(rows))
        settled = None
        run = 0
        for j in range(c, end):
            e = rows[j]["error"]
            if isinstance(e, float) and math.isfinite(e) and abs(e) < band:
                run += 1
                if run >= hold:
                    settled = j - hold + 1 - c + 1
                    break
            else:
                run = 0
        out.append(settled)
    return out


#: Tracking score's charge for each scheduled hop lost to a fall, in cm, and the cap of
#: each flown hop's error (docs/ci.md, Tracking score): with the cap, falling never
#: scores better than flying on, on any valid scenario (a 2.5 m target included).
LOST_HOP_CAP_CM = 100.0


def compute_metrics(rows: Sequence[dict[str, Any]], skip: int, total_hops: int) -> dict[str, Any]:
    """The metrics of docs/harness.md over the hops after the first `skip`, and the tracking score:
    the mean absolute apex error in cm over all scheduled scored hops, each flown hop's
    error capped at `LOST_HOP_CAP_CM` (as the v1 reward caps it) and each hop not flown
    (the fall's and those after it) charged `LOST_HOP_CAP_CM`."""
    fell = any(r["failure"] for r in rows)
    scored = [r for r in rows[skip:] if not r["failure"]]
    err = np.array([r["error"] for r in scored], dtype=float)
    tgt = np.array([r["target_height"] for r in scored], dtype=float)
    spd = np.array([r["speed"] - r["target_speed"] for r in scored], dtype=float)
    scheduled = max(total_hops - skip, 0)
    lost = scheduled - int(err.size)
    cap = LOST_HOP_CAP_CM / 100
    m: dict[str, Any] = {
        "hops": len(rows),
        "hops_scored": int(err.size),
        "completed": (not fell) and len(rows) == total_hops,
        "falls": int(fell),
        "failure": next((r["failure"] for r in rows if r["failure"]), None),
        "hops_lost": lost,
        # Built like mean_abs_error_cm so that the two are the same bits when nothing is
        # lost and no flown error reaches the cap.
        "tracking_score_cm": float(np.mean(np.concatenate([np.minimum(np.abs(err), cap), np.full(lost, cap)])) * 100)
        if scheduled
        else None,
        # None (JSON null) when no hop is scored, with the reason under "not_scored".
        "mean_abs_error_cm": float(np.mean(np.abs(err)) * 100) if err.size else None,
        "mean_rel_error_pct": float(np.mean(np.abs(err) / tgt) * 100) if err.size else None,
        "rms_error_cm": float(np.sqrt(np.mean(err**2)) * 100) if err.size else None,
        "max_abs_error_cm": float(np.max(np.abs(err)) * 100) if err.size else None,
        "mean_abs_speed_error_mps": float(np.mean(np.abs(spd))) if spd.size else None,
        "settle_hops": _settle_hops(rows),
        # Over every hop run: actions outside the bounds, clipped by the environment.
        "clipped_actions": sum(1 for r in rows if r.get("action_clipped")),
    }
    if not err.size:
        m["not_scored"] = _why_not_scored(rows, skip)
    return m


def _why_not_scored(rows: Sequence[dict[str, Any]], skip: int) -> str:
    failure = next((r["failure"] for r in rows if r["failure"]), None)
    ended = f"the episode ended at hop {len(rows)}" + (f" ({failure})" if failure else "")
    return f"no hop scored: {ended} and the first skip_hops = {skip} hops are not scored"
