"""PNG plots of apex height per hop against the target (the paper's Figs. 3 and 4)."""

from __future__ import annotations

import io
import math
from collections.abc import Sequence

from hopper_env.bench.episode import RunResult
from hopper_env.bench.reports import fmt

_STYLE = {
    "paper_1d": ("tab:blue", "o"),
    "paper_2d_theta_behind": ("tab:red", "s"),
    "fixed": ("tab:gray", "x"),
    "exact_td_1d": ("tab:green", "^"),
    "exact_td_2d": ("tab:olive", "v"),
    "oracle": ("black", "."),
}


def apex_plot(runs: Sequence[RunResult], title: str) -> bytes:
    """Apex height per hop for each run (one policy each) with the target dashed;
    a second panel shows forward speed against its target when the runs move."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lateral = any(abs(r["target_speed"]) > 0 for run in runs for r in run.rows)
    nrows = 2 if lateral else 1
    fig, axes = plt.subplots(nrows, 1, figsize=(13, 6.5 if lateral else 4.8), sharex=True, squeeze=False)
    ax = axes[0][0]
    if runs:
        ref = max(runs, key=lambda r: len(r.rows))
        hops = [r["hop"] for r in ref.rows]
        ax.step(hops, [r["target_height"] for r in ref.rows], where="mid", color="k", ls="--", lw=1.2, label="target")
    for run in runs:
        color, marker = _STYLE.get(run.policy, (None, "+"))
        pts = [
            (r["hop"], r["apex_height"])
            for r in run.rows
            if isinstance(r["apex_height"], float) and math.isfinite(r["apex_height"])
        ]
        m = run.metrics
        label = f"{run.policy}: {fmt(m['mean_abs_error_cm'], 2)} cm mean abs"
        if m["falls"]:
            label += f", fell at hop {m['hops']} ({m['failure']})"
        ax.plot(
            [p[0] for p in pts],
            [p[1] for p in pts],
            marker=marker,
            ms=3.5,
            lw=0.6,
            color=color,
            label=label,
            mfc="none",
        )
    ax.set_ylabel("apex height y_max (m)")
    ax.set_title(title, fontsize=11)
    ax.grid(alpha=0.3)
    # Outside the axes, so that no controller's points are hidden.
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    if lateral:
        ax2 = axes[1][0]
        if runs:
            ax2.plot(hops, [r["target_speed"] for r in ref.rows], "k--", lw=1.2, label="target speed")
        for run in runs:
            color, _ = _STYLE.get(run.policy, (None, "+"))
            ax2.plot(
                [r["hop"] for r in run.rows], [r["speed"] for r in run.rows], lw=0.9, color=color, label=run.policy
            )
        ax2.set_ylabel("forward speed at apex (m/s)")
        ax2.grid(alpha=0.3)
        ax2.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    axes[-1][0].set_xlabel("hop")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()
