"""An independent, plain ``scipy.integrate.solve_ivp`` implementation of the plant of
docs/model.md, written from the model description (not from the Rust code), used two ways:

- as a physics cross-check (``tests/env/test_scipy_reference.py``): the apex heights of the
  Rust simulator and of this implementation agree;
- as the speed reference of docs/performance.md (``python -m tests.reference.scipy_reference``):
  hops per second of both, side by side in one run.

Needs scipy (``pip install ".[test]"`` brings it).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp


@dataclass
class Model:
    """Parameters: the core's configuration JSON (``env.unwrapped.config``)."""

    cfg: dict[str, Any]
    l_set: float = 0.285
    xdot_d: float = 0.0
    t_stance_prev: float = 0.15
    xdot_err_sum: float = 0.0
    l_set_prev: float | None = None
    p: dict[str, float] = field(init=False)
    c: dict[str, Any] = field(init=False)

    def __post_init__(self) -> None:
        self.p = self.cfg["plant"]
        self.c = self.cfg["control"]

    # Geometry ---------------------------------------------------------------------------
    def kin(self, s: np.ndarray) -> tuple[float, ...]:
        x, y, phi, xf, yf, xd, yd, phid, xfd, yfd = s
        d = self.p["d_hip"]
        sp, cp = math.sin(phi), math.cos(phi)
        hx, hy = x + d * sp, y - d * cp
        rx, ry = hx - xf, hy - yf
        length = math.hypot(rx, ry)
        ux, uy = rx / length, ry / length
        rdx = xd + d * cp * phid - xfd
        rdy = yd + d * sp * phid - yfd
        ldot = ux * rdx + uy * rdy
        thetadot = (ux * rdy - uy * rdx) / length
        return sp, cp, hx, hy, length, ux, uy, rdx, rdy, ldot, thetadot

    def flight(self, s: np.ndarray, stop: bool) -> tuple[np.ndarray, float]:
        """Derivative in flight and the free axial acceleration d2L/dt2 (no stop force)."""
        p, c = self.p, self.c
        x, y, phi, xf, yf, xd, yd, phid, xfd, yfd = s
        sp, cp, hx, hy, length, ux, uy, rdx, rdy, ldot, thetadot = self.kin(s)
        nx, ny = -uy, ux
        if c["placement"] == "tuned":
            x_f = (
                c["c_n"] * xd * self.t_stance_prev / 2
                + c["k_xdot"] * (xd - self.xdot_d)
                + c["k_phi"] * phi
                + c["k_phidot"] * phid
                + c["k_i_xdot"] * self.xdot_err_sum
            )
        else:
            x_f = xd * self.t_stance_prev / 2 + c["k_xdot"] * (xd - self.xdot_d)
        lim = c["x_f_clip"] * length
        theta_d = math.pi / 2 + math.asin(min(max(x_f, -lim), lim) / length)
        theta = math.atan2(uy, ux)
        tau = -c["k_p_leg"] * (theta - theta_d) - c["k_v_leg"] * thetadot if c["hip_torque_enabled"] else 0.0
        force = -p["k_p_len"] * (length - self.l_set) - (p["k_d_len"] + p["mu_k"]) * ldot
        relx, rely = hx - x, hy - y
        inv_m = 1 / p["m_s"] + (relx * uy - rely * ux) ** 2 / p["i_s"] + 1 / p["m_u"]

        def accel(f_ax: float) -> tuple[float, float, float, float, float]:
            bx, by = f_ax * ux + tau / length * nx, f_ax * uy + tau / length * ny
            return (
                bx / p["m_s"],
                by / p["m_s"] - p["g"],
                (-tau + relx * by - rely * bx) / p["i_s"],
                -bx / p["m_u"],
                -by / p["m_u"] - p["g"],
            )

        abx, aby, phdd, afx, afy = accel(force)
        d = p["d_hip"]
        hax = abx + d * (phdd * cp - phid * phid * sp)
        hay = aby + d * (phdd * sp + phid * phid * cp)
        lddot = ux * (hax - afx) + uy * (hay - afy) + (rdx * rdx + rdy * rdy - ldot * ldot) / length
        if stop:
            abx, aby, phdd, afx, afy = accel(force - lddot / inv_m)
        return np.array([xd, yd, phid, xfd, yfd, abx, aby, phdd, afx, afy]), lddot

    def stance(self, s: np.ndarray) -> tuple[np.ndarray, float, float]:
        """Derivative in stance and the ground reaction (R_x, R_y)."""
        p, c = self.p, self.c
        x, y, phi, xf, yf, xd, yd, phid, xfd, yfd = s
        sp, cp, hx, hy, length, ux, uy, rdx, rdy, ldot, thetadot = self.kin(s)
        tau = c["k_p_att"] * phi + c["k_v_att"] * phid if c["hip_torque_enabled"] else 0.0
        # The chamber's pressure less the back pressure on the piston (docs/model.md, Air spring).
        f_air = p["a_p"] * (p["p_0"] * (p["l_max"] / length) ** p["n_poly"] - p["p_back"])
        f_ax = f_air - p["mu_k"] * ldot
        bx, by = f_ax * ux - tau / length * uy, f_ax * uy + tau / length * ux
        relx, rely = hx - x, hy - y
        ds = np.array(
            [
                xd,
                yd,
                phid,
                0.0,
                0.0,
                bx / p["m_s"],
                by / p["m_s"] - p["g"],
                (-tau + relx * by - rely * bx) / p["i_s"],
                0.0,
                0.0,
            ]
        )
        return ds, bx, by + p["m_u"] * p["g"]

    def stop_impact(self, s: np.ndarray) -> np.ndarray:
        p = self.p
        sp, cp, hx, hy, length, ux, uy, rdx, rdy, ldot, thetadot = self.kin(s)
        if ldot <= 0:
            return s
        relx, rely = hx - s[0], hy - s[1]
        cr = relx * uy - rely * ux
        j = ldot / (1 / p["m_s"] + cr * cr / p["i_s"] + 1 / p["m_u"])
        out: np.ndarray = s.copy()
        out[5] -= j * ux / p["m_s"]
        out[6] -= j * uy / p["m_s"]
        out[7] += -j * cr / p["i_s"]
        out[8] += j * ux / p["m_u"]
        out[9] += j * uy / p["m_u"]
        return out


def _event(fn: Callable[[float, np.ndarray], float]) -> Callable[[float, np.ndarray], float]:
    fn.terminal = True  # type: ignore[attr-defined]
    fn.direction = -1  # type: ignore[attr-defined]
    return fn


class ScipyHopper:
    """Hybrid loop: one solve_ivp call per mode, terminated by its events."""

    def __init__(self, cfg: dict[str, Any], y0: float, rtol: float, atol: Any, xdot0: float = 0.0) -> None:
        self.m = Model(cfg)
        p = self.m.p
        self.s = np.array([0.0, y0, 0.0, 0.0, y0 - p["d_hip"] - p["l_max"], xdot0, 0, 0, xdot0, 0], dtype=float)
        self.t = 0.0
        self.rtol, self.atol = rtol, atol
        self.stop = True

    def _settle_stop(self) -> None:
        p = self.m.p
        length, ldot = self.m.kin(self.s)[4], self.m.kin(self.s)[9]
        if length < p["l_max"] - 1e-9 or ldot < -1e-12:
            self.stop = False
        else:
            self.stop = self.m.flight(self.s, False)[1] >= 0.0

    #: The solve_ivp method; research/methods.py measures others on the same plant.
    method = "RK45"

    def _record(self, sol: Any) -> None:
        """Sees each phase's solve_ivp result (a hook for work counters)."""

    def _solve(
        self, rhs: Callable[[float, np.ndarray], np.ndarray], events: list[Any]
    ) -> tuple[int, float, np.ndarray]:
        sol = solve_ivp(
            rhs,
            (self.t, self.t + 5.0),
            self.s,
            method=self.method,
            rtol=self.rtol,
            atol=self.atol,
            events=events,
            max_step=0.02,
        )
        if sol.status != 1:
            raise RuntimeError(f"no event within 5 s: {sol.message}")
        self._record(sol)
        hits = [(te[0], i) for i, te in enumerate(sol.t_events) if len(te)]
        t_hit, i = min(hits)
        return i, float(t_hit), np.array(sol.y_events[i][0], dtype=float)

    def hop(self, l_set: float, xdot_d: float) -> float:
        """Applies `l_set` at the current apex; returns the next apex height."""
        m, p, c = self.m, self.m.p, self.m.c
        if c["placement"] == "tuned" and m.l_set_prev is not None:
            # The neutral point plans with the stance time corrected for the setting change.
            m.t_stance_prev = max(m.t_stance_prev + c["k_ts_l"] * (l_set - m.l_set_prev), 0.0)
        m.l_set, m.l_set_prev, m.xdot_d = l_set, l_set, xdot_d
        phase = "descent"
        self._settle_stop()
        t_td = self.t
        for _ in range(100):
            if phase == "stance":
                evs = [
                    _event(lambda t, s: p["l_max"] - m.kin(s)[4]),  # lift-off
                    _event(lambda t, s: m.stance(s)[2]),  # unloading
                    _event(lambda t, s: p["mu_ground"] * m.stance(s)[2] - abs(m.stance(s)[1])),
                    _event(lambda t, s: m.kin(s)[4] - p["l_bottom"]),
                ]
                i, t, s = self._solve(lambda t, s: m.stance(s)[0], evs)
                self.t = t
                if i >= 2:
                    raise RuntimeError(("slip", "bottom_out")[i - 2])
                m.t_stance_prev = t - t_td
                self.s = m.stop_impact(s) if i == 0 else s
                phase, m.l_set = "ascent", p["l_max"]
                self._settle_stop()
                continue
            stop = self.stop
            evs = [_event(lambda t, s: s[4])]  # touch-down
            if stop:
                # 1e-9 m/s^2 below zero: a stop that is exactly unloaded stays engaged.
                evs.append(_event(lambda t, s: m.flight(s, False)[1] + 1e-9))
            else:
                evs.append(_event(lambda t, s: p["l_max"] - m.kin(s)[4]))
            if phase == "ascent":
                evs.append(_event(lambda t, s: s[6]))  # apex

            def rhs(t: float, s: np.ndarray, stop: bool = stop) -> np.ndarray:
                return m.flight(s, stop)[0]

            i, t, s = self._solve(rhs, evs)
            self.t = t
            if i == 0:
                s = s.copy()
                s[4] = s[8] = s[9] = 0.0
                self.s, phase, t_td = s, "stance", t
            elif i == 1:
                self.s = s if stop else m.stop_impact(s)
                self.stop = False if stop else True
                if not stop:
                    self._settle_stop()
            else:
                self.s = s
                if c["k_i_xdot"] > 0:
                    lim = c["x_f_i_clip"] / c["k_i_xdot"]
                    m.xdot_err_sum = min(max(m.xdot_err_sum + s[5] - xdot_d, -lim), lim)
                return float(s[1])
        raise RuntimeError("too many transitions")


def run_rust(
    scenario: Any,
    setting: float,
    hops: int,
    rtol: float,
    atol: float,
    atol_fast: float | None = None,
    method: str | None = None,
) -> tuple[list[float], float]:
    import hopper_env

    tols: dict[str, Any] = {"rtol": rtol, "atol": atol, "atol_fast": atol if atol_fast is None else atol_fast}
    if method is not None:
        tols["method"] = method
    env = hopper_env.PneumaticHopperEnv(scenario=scenario, overrides={"integrator": tols})
    env.reset(seed=0)
    core = env.core
    t0 = time.perf_counter()
    ys = []
    for _ in range(hops):
        out = core.step(setting)
        ys.append(out[4]["apex_height"])
    return ys, time.perf_counter() - t0


def run_scipy(
    scenario: Any, setting: float, hops: int, rtol: float, atol: float, atol_fast: float | None = None
) -> tuple[list[float], float]:
    """`atol_fast` (default `atol`) is the absolute tolerance of the foot entries and the
    pitch rate, as the core's `integrator.atol_fast`."""
    import hopper_env

    env = hopper_env.PneumaticHopperEnv(scenario=scenario)
    cfg = json.loads(env.core.config_json())
    sc = json.loads(env.core.scenario_json())
    targets = env.targets
    atol_vec = np.full(10, atol)
    atol_vec[[3, 4, 7, 8, 9]] = atol if atol_fast is None else atol_fast
    h = ScipyHopper(cfg, sc["initial"]["y0"], rtol, atol_vec, sc["initial"]["xdot0"])
    t0 = time.perf_counter()
    ys = [h.hop(setting, float(targets[k][1])) for k in range(hops)]
    return ys, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="lateral_050")
    ap.add_argument("--hops", type=int, default=30)
    ap.add_argument("--setting", type=float, default=0.27)
    args = ap.parse_args()
    rtol, atol, atol_fast = 1e-7, 1e-8, 1e-6  # the core's defaults, for both
    ys_s, t_s = run_scipy(args.scenario, args.setting, args.hops, rtol, atol, atol_fast)
    ys_r, t_r = run_rust(args.scenario, args.setting, args.hops, rtol, atol, atol_fast)
    reps = max(1, int(1.0 / max(t_r, 1e-9)))
    t_r = min(run_rust(args.scenario, args.setting, args.hops, rtol, atol, atol_fast)[1] for _ in range(reps))
    diff = max(abs(a - b) for a, b in zip(ys_s, ys_r))
    print(
        f"{args.scenario}, {args.hops} hops, constant setting {args.setting} m, "
        f"rtol {rtol}, atol {atol} (foot and pitch rate {atol_fast})"
    )
    print(f"scipy solve_ivp (RK45): {args.hops / t_s:10.1f} hops/s")
    print(f"Rust core (one env):    {args.hops / t_r:10.1f} hops/s")
    print(f"speed-up: {t_s / t_r:.0f}x per hop; largest apex difference {diff:.2e} m")


if __name__ == "__main__":
    main()
