"""The dominant eigenvalue of the apex-to-apex return map against the supply pressure
P_0, plant and model told the same P_0 (see docs/baselines.md, Stability)::

    python -m hopper_env.bench.stability_figure --out results/paper/stability.png

The analytic criterion is marked: the literal 1-D loop is stable when the spring force
at touch-down, A_p P_0 L_max / L_td, exceeds about 3.7 m_s g (L_td at the fixed point).
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hopper_env import _core
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.extras import missing
from hopper_env.bench.output import atomic_write
from hopper_env.stability import ReturnMap, return_map

#: Supply pressures of the sweep, Pa (Table III's P_0 is 400 kPa).
P0_GRID = tuple(float(p) for p in np.arange(300e3, 700e3 + 1.0, 25e3))
#: The controllers drawn: the literal 1-D loop and its fixed-point reading.
POLICIES = ("paper_1d", "paper_1d_fixed_point")
#: Touch-down spring force over body weight above which the literal loop is stable.
CRITERION = 3.7


@dataclasses.dataclass(frozen=True)
class Sweep:
    policy: str
    p_0: tuple[float, ...]
    maps: tuple[ReturnMap, ...]

    def dominant(self) -> NDArray[np.float64]:
        """The dominant eigenvalue's real part (its modulus with the sign of the real
        part when complex)."""
        out = []
        for m in self.maps:
            d = m.dominant
            out.append(d.real if d.imag == 0 else float(np.sign(d.real) or 1.0) * abs(d))
        return np.array(out)


def sweep(policy: str, target: float = 0.50, p_0: Sequence[float] = P0_GRID) -> Sweep:
    """Return maps of `policy` at `target` m, vertical hopping, for each P_0 (Pa)."""
    maps = []
    for p in p_0:
        over = {"p_0": float(p)}
        sc = {"name": "stability", "profile": [{"hops": 1, "y_d": target}], "overrides": {"plant": over}}
        maps.append(return_map(policy, target, scenario=sc, params=over))
    return Sweep(policy, tuple(float(p) for p in p_0), tuple(maps))


def touchdown_force_ratio(s: Sweep) -> NDArray[np.float64]:
    """A_p P_0 L_max / (L_td* m_s g) at each fixed point (nominal geometry and masses)."""
    plant = _nominal_plant()
    # dtype given, so that numpy's stubs type the quotient as float64 rather than Any.
    l_td = np.array([m.fixed_point[1] for m in s.maps], dtype=np.float64)
    p_0 = np.array(s.p_0, dtype=np.float64)
    return plant["a_p"] * p_0 * plant["l_max"] / (l_td * plant["m_s"] * plant["g"])


def _nominal_plant() -> dict[str, float]:
    import json

    cfg = json.loads(_core.Env(_core.builtin_scenario("vertical_short")).config_json())
    return {k: float(cfg["plant"][k]) for k in ("a_p", "l_max", "m_s", "g")}


def crossing(x: NDArray[np.float64], y: NDArray[np.float64], level: float) -> float | None:
    """The first x where y crosses `level`, by linear interpolation (None if never)."""
    for i in range(len(x) - 1):
        a, b = y[i] - level, y[i + 1] - level
        if a == 0:
            return float(x[i])
        if a * b < 0:
            return float(x[i] + (x[i + 1] - x[i]) * a / (a - b))
    return None


def figure(sweeps: Sequence[Sweep], target: float = 0.50) -> bytes:
    """The PNG: dominant eigenvalue against P_0 for each sweep, the stability bounds
    +-1, Table III's P_0 and the analytic criterion (from the first sweep's L_td*)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.8))
    for s, (color, marker) in zip(sweeps, [("tab:blue", "o"), ("tab:green", "^"), ("tab:red", "s")]):
        ax.plot(np.array(s.p_0) / 1e3, s.dominant(), color=color, marker=marker, label=f"{s.policy}")
    ax.axhline(-1.0, color="k", ls="--", lw=1, label="stability bound |lambda| = 1")
    ax.axhline(1.0, color="k", ls="--", lw=1)
    ax.axvline(400, color="tab:gray", ls=":", lw=1.2, label="Table III P_0 = 400 kPa")
    if sweeps:
        p_star = crossing(np.array(sweeps[0].p_0), touchdown_force_ratio(sweeps[0]), CRITERION)
        if p_star is not None:
            ax.axvline(
                p_star / 1e3,
                color="tab:orange",
                lw=1.5,
                label=f"A_p P_0 L_max / L_td = {CRITERION} m_s g  ({p_star / 1e3:.0f} kPa)",
            )
    ax.set_xlabel("supply pressure P_0 (kPa), plant and model")
    ax.set_ylabel("dominant eigenvalue of the return map")
    ax.set_title(f"Vertical hopping at {target:.2f} m: apex-to-apex return map (y_max, l_td)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def summary_lines(sweeps: Sequence[Sweep]) -> list[str]:
    """One line per sweep: the dominant eigenvalue at 400 kPa and where it crosses -1,
    and the P_0 of the analytic criterion."""
    lines = []
    for s in sweeps:
        p = np.array(s.p_0)
        d = s.dominant()
        at = {round(pp): m for pp, m in zip(s.p_0, s.maps)}.get(400000)
        ev = "" if at is None else f"eigenvalues at 400 kPa {', '.join(f'{e.real:.3f}' for e in at.eigenvalues)}; "
        cross = crossing(p, d, -1.0)
        lines.append(
            f"{s.policy}: {ev}dominant crosses -1 at "
            + ("none in the range" if cross is None else f"{cross / 1e3:.0f} kPa")
        )
    if sweeps:
        p_star = crossing(np.array(sweeps[0].p_0), touchdown_force_ratio(sweeps[0]), CRITERION)
        lines.append(
            f"criterion A_p P_0 L_max / L_td = {CRITERION} m_s g at "
            + ("none in the range" if p_star is None else f"{p_star / 1e3:.0f} kPa")
        )
    return lines


def stability_maps(sweeps: Sequence[Sweep]) -> dict[str, Any]:
    """Each sweep's return map at Table III's P_0 (400 kPa) and the two crossings, for
    the "Why our Table IV differs" section."""
    out: dict[str, Any] = {s.policy: dict(zip((round(p) for p in s.p_0), s.maps))[400000] for s in sweeps}
    lit = next(s for s in sweeps if s.policy == "paper_1d")
    p = np.array(lit.p_0)
    cross = crossing(p, lit.dominant(), -1.0)
    crit = crossing(p, touchdown_force_ratio(lit), CRITERION)
    out["crossing_kpa"] = None if cross is None else cross / 1e3
    out["criterion_kpa"] = None if crit is None else crit / 1e3
    return out


def stability_md(lines: list[str]) -> str:
    """``stability.md``: what the figure shows, then `lines` (``summary_lines``)."""
    return (
        "# Stability of the apex-to-apex return map\n\n"
        "Generated by `hopper-bench reproduce`: vertical hopping at 0.50 m, plant and model told\n"
        "the same supply pressure P_0 (docs/baselines.md, Stability); `stability.png` draws\n"
        "the dominant eigenvalue against P_0.\n\n" + "".join(f"- {ln}\n" for ln in lines)
    )


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m hopper_env.bench.stability_figure", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--out", default="results/paper/stability.png", help="PNG to write")
    ap.add_argument("--target", type=float, default=0.50, help="apex height, m (default 0.50)")
    args = ap.parse_args(argv)
    try:
        sweeps = [sweep(p, args.target) for p in POLICIES]
        png = figure(sweeps, args.target)
        atomic_write(Path(args.out), png)
    except ImportError:
        print(f"error: {missing('the figure needs matplotlib', 'plot')}", file=sys.stderr)
        return 2
    except (HarnessError, ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for line in summary_lines(sweeps):
        print(line)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
