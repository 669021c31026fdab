#!/usr/bin/env python3
"""The GLM channel's quoted figures from a run directory (docs/validation.md, issue 21).

    python3 docs/scripts/glm_figures.py summary OUT [T1,T2,...] [LO-HI ...]
        u*, bulk Re, Re_tau, turbulent share, the budget, log slope, C0 clipped, own
        weight; the bulk velocity at the times T and its least-squares slope (%/s) over
        each window LO-HI; the Reynolds stresses in wall units at y+ = 100, 200 and
        y/e = 0.2 (the README's tables; ± 1 SE across members)
    python3 docs/scripts/glm_figures.py momentum OUT...
        each member's dU_b/dt over the run against F + f_w + f_L (mean ± SE across members)
    python3 docs/scripts/glm_figures.py lyapunov OUT...
        -<u'v'> pooled over the bins off the walls against the implied closure's r_12 k
    python3 docs/scripts/glm_figures.py frequency OUT...
        a carried frequency's run (docs/validation.md, "item 4"): per bin of the lower
        half the local log slope (dU/d ln y)/u* to the next bin (and the reference
        channel's), k/u*^2, <omega> y/u*, -<u'v'>/u*^2, <v'v'>/k, P/eps and the energy
        transport over eps, and the frequency's flux <v'omega'> against the quasi-normal
        closure <v'v'>(-d<omega>/dy)/(D <omega>) (D = C3 + S_w - G_22/<omega>,
        docs/theory.md) and against the log law's S_w C_mu u*^2/(kappa^2 y)
    python3 docs/scripts/glm_figures.py stress OUT...
        per bin of the lower half, time-averaged over the run's averaging window: the
        shear-stress terms (total, turbulent, mean operator, viscous) in u*^2 against the
        force balance 1 - y/e; the spread across members of the bin's mean w and u (m/s,
        time-averaged standard deviation); the bin's mean velocity minus the mean of its
        particles' interpolated ensemble mean, in u* (docs/validation.md, "The conserving
        drift with a mean over the ensemble")

Needs h5py and numpy (pip install h5py numpy). The channel's u* = sqrt(F e) for the
paper's case (Re = 64,000, e = 0.05 m, nu = 1e-6 m^2/s) is read from summary.json.
"""
import json
import sys

import h5py
import numpy as np

BIN_SUMS = 54  # src/run/glm/record.rs (BIN_SUMS)


def load(d):
    return json.load(open(f"{d}/summary.json")), h5py.File(f"{d}/run.h5", "r")


def bulk(f):
    t = f["profiles/time"][:]
    s = f["per_member/sums"][:]
    return t, (s[:, :, -2] / s[:, :, -1]).mean(0)


def summary(d, times=None, windows=()):
    s, f = load(d)
    us = s["u_star"]["force_balance"]
    nu, e = 1e-6, 0.05
    ls, b = s["log_law_slope"], s["shear_stress_budget_se"] or {}
    print(f"{d}: steps {s['steps']}, dt {s['dt']:.3e} s, wall {s['wall_seconds']:.0f} s, averaged {s.get('average_time_range')}")
    print(f"  u* (log law) / sqrt(F e) {100 * (s['u_star']['lower'] / us - 1):+.1f} %, bulk Re {s['re_bulk']:.0f} "
          f"({100 * (s['re_bulk'] / s['reynolds_target'] - 1):+.1f} %), Re_tau {s['re_tau']:.0f}")
    print(f"  turbulent share {s['turbulent_share_of_shear_stress']:.2f}, budget error {s['shear_stress_budget_error']:.2f}, "
          f"budget rms {b.get('rms', float('nan')):.2f} SE (closed: {b.get('rms_if_closed', float('nan')):.2f})")
    fmt = lambda x: "none" if x is None else f"{x:.2f}"
    none = "; none: fewer than two bin centres in the fit's range" if ls['glm'] is None else ""
    fr = s.get("frequency")
    derived = (f", derived for the carried frequency {fr['implied_log_law']['slope']:.2f}"
               if isinstance(fr, dict) and "implied_log_law" in fr else "")
    print(f"  log slope {fmt(ls['glm'])} ± {fmt(ls['glm_stderr'])} (implied closure {fmt(ls['glm_implied_1d'])}, "
          f"1-D mixing length {fmt(ls['reference_1d'])}{derived}{none})")
    print(f"  C0 clipped {100 * s.get('c0_clipped_fraction', 0):.1f} %, own weight {s.get('own_weight')}")
    en = f["profiles/average"].get("energy")
    if en is not None:
        # The channel's C0 check: (L + eps)/SE per bin, without the two bins at each wall
        # (the wall rows' estimates).
        z = en["langevin_plus_epsilon"][:] / en["langevin_plus_epsilon_stderr"][:]
        print(f"  C0 check: max |L + eps|/SE over bins 3 to {len(z) - 2} of {len(z)}: {np.abs(z[2:-2]).max():.2f}")
    t, u = bulk(f)
    if times:
        print("  bulk (m/s): " + ", ".join(f"{u[np.argmin(abs(t - x))]:.3f} at {x:g} s" for x in times))
    for w in windows:
        lo, hi = w
        sel = (t >= lo - 1e-9) & (t <= hi + 1e-9)
        p = np.polyfit(t[sel], u[sel], 1)
        res = u[sel] - np.polyval(p, t[sel])
        print(f"  dU_b/dt over {lo:g}-{hi:g} s: {100 * p[0] / u[sel].mean():+.3f} %/s (outputs scatter {100 * res.std() / u[sel].mean():.2f} %)")
    half = len(f["profiles/y"]) // 2
    y = f["profiles/y"][:half]
    r = f["profiles/average/reynolds_stress"][:half]
    se = f["profiles/average/reynolds_stress_stderr"][:half]
    for yp in [100, 200, 0.2 * e * us / nu]:
        z = yp * nu / us
        vals = []
        for i, j, sign in [(0, 0, 1), (1, 1, 1), (2, 2, 1), (0, 1, -1)]:
            vals.append(f"{sign * np.interp(z, y, r[:, i, j]) / us**2:.2f} ± {np.interp(z, y, se[:, i, j]) / us**2:.2f}")
        print(f"  y+ = {yp:.0f}: <u'u'>+, <v'v'>+, <w'w'>+, -<u'v'>+ = " + " | ".join(vals))


def momentum(d):
    s, f = load(d)
    force = s["u_star"]["force_balance"] ** 2 / 0.05
    t = f["profiles/time"][:]
    sums = f["per_member/sums"][:]
    nb = len(f["profiles/y"])
    m, nt, _ = sums.shape
    bins = sums[:, :, : BIN_SUMS * nb].reshape(m, nt, nb, BIN_SUMS)
    uniform = bins[..., 0].sum(-1) / nb
    fw = (bins[..., 31] / uniform[..., None]).mean(-1)
    fl = (bins[..., 32] / uniform[..., None]).mean(-1)
    u = sums[:, :, -2] / sums[:, :, -1]
    span = t[-1] - t[0]
    integ = lambda x: (0.5 * (x[:, 1:] + x[:, :-1]) * np.diff(t)).sum(-1) / span
    dub = (u[:, -1] - u[:, 0]) / span
    w, lg = integ(fw), integ(fl)
    res = dub - (force + w + lg)
    se = lambda v: v.std(ddof=1) / np.sqrt(len(v))
    print(f"{d}: dU_b/dt {dub.mean():.4f} ± {se(dub):.4f}, f_w {w.mean():+.4f}, f_L {lg.mean():+.4f}, "
          f"dU_b/dt - (F + f_w + f_L) {res.mean():+.4f} ± {se(res):.4f} m/s^2, f_L / F {lg.mean() / force:+.2f}")


def lyapunov(d):
    s, f = load(d)
    y = f["profiles/y"][:]
    uv = f["profiles/average/shear_stress/turbulent"][:]
    se = f["profiles/average/shear_stress/turbulent_stderr"][:]
    k = f["profiles/average/k_closure"][:]
    r12 = s["glm_implied_1d"]["stress_over_k"][0][1]
    half = 0.5 * (y[0] + y[-1])
    t = e = v = 0.0
    for b in range(1, len(y) - 1):
        t += (1.0 if y[b] < half else -1.0) * uv[b]
        e += -r12 * k[b]
        v += se[b] ** 2
    print(f"{d}: -<u'v'> / (r_12 k) = {t / e:.2f} ± {np.sqrt(v) / e:.2f}")


def frequency(d):
    s, f = load(d)
    a = f["profiles/average"]
    fr = s["frequency"]
    ll = fr["implied_log_law"]
    us = s["u_star"]["force_balance"]
    y = f["profiles/y"][:]
    dy = y[1] - y[0]
    u, k, R = a["u"][:], a["k"][:], a["reynolds_stress"][:]
    eps, prod, tr = a["energy/epsilon"][:], a["energy/production"][:], a["energy/transport"][:]
    w, fl, fls = a["omega/mean"][:], a["omega/flux"][:], a["omega/flux_stderr"][:]
    yr, ur = f["reference/profile_y"][:], f["reference/profile_u"][:]
    ref = np.interp(y, yr, ur)
    dwdy = np.gradient(w, dy)
    # The log law's frequency flux S_w C_mu u*^2 / (kappa^2 y) (closure::frequency::wall_flux).
    log_flux = lambda z: ll["s_omega"] * ll["c_mu"] * us**2 / (ll["kappa"] ** 2 * z)
    print(f"{d}: C3 {fr['c3']:.4f}, implied kappa {ll['kappa']:.4f} (slope {ll['slope']:.3f})")
    for b in range(len(y) // 2):
        sw = fr["c_omega2"] - fr["c_omega1"] * prod[b] / eps[b]
        qn = -R[b, 1, 1] * dwdy[b] / ((fr["c3"] + sw + ll["g22"]) * w[b])
        slope = ""
        if b + 1 < len(y) // 2:
            ln = np.log(y[b + 1] / y[b])
            slope = (f"slope to next {(u[b + 1] - u[b]) / ln / us:.2f} "
                     f"(reference {(ref[b + 1] - ref[b]) / ln / us:.2f}) ")
        print(f"  y {y[b] * 1e3:5.2f} mm: {slope}k/u*^2 {k[b] / us**2:.2f} "
              f"<omega> y/u* {w[b] * y[b] / us:.3f} -<u'v'>/u*^2 {-R[b, 0, 1] / us**2:.3f} "
              f"<v'v'>/k {R[b, 1, 1] / k[b]:.3f} P/eps {prod[b] / eps[b]:.3f} "
              f"transport/eps {tr[b] / eps[b]:.3f} flux {fl[b]:.4f} ± {fls[b]:.4f} "
              f"quasi-normal {qn:.4f} log law's {log_flux(y[b]):.4f}")


def stress(d):
    s, f = load(d)
    us, e = s["u_star"]["force_balance"], 0.05
    t, y = f["profiles/time"][:], f["profiles/y"][:]
    lo, hi = s.get("average_time_range") or (t[0], t[-1])
    w = (t >= lo) & (t <= hi)
    g = f["profiles/shear_stress"]
    raw = f["per_member/sums"][:]
    nb = len(y)
    sums = raw[:, :, :BIN_SUMS * nb].reshape(raw.shape[0], raw.shape[1], nb, BIN_SUMS)[:, w]
    n = sums[..., 0]
    spread = lambda j: (sums[..., j] / n).std(0).mean(0)
    tot = sums.sum(0)  # the ensemble's sums: [T, nb, BIN_SUMS]
    U = tot[..., 1] / tot[..., 0]
    print(f"{d}: averaged over {lo}-{hi} s, u* = {us}")
    print("     y+   total  turb  meanop  visc  1-y/e   spread w, u (m/s)   mismatch (u*)")
    for b in range(nb // 2):
        terms = [g[k][w, b].mean() / us**2 for k in ("total", "turbulent", "mean_operator", "viscous")]
        interp = 0.0
        for side, (l, h) in enumerate(((b - 1, b), (b, b + 1))):
            o = 13 + 9 * side
            if 0 <= l and h < nb:
                interp = interp + (tot[:, b, o] + tot[:, b, o + 1]) * U[:, l] + (tot[:, b, o + 1] + tot[:, b, o + 2]) * U[:, h]
        mismatch = ((tot[:, b, 1] - interp) / tot[:, b, 0]).mean() / us if 0 < b < nb - 1 else float("nan")
        print(f"  {y[b] * us / 1e-6:6.0f} " + " ".join(f"{x:6.3f}" for x in terms)
              + f" {1 - y[b] / e:6.3f}   {spread(3)[b]:.4f}, {spread(1)[b]:.4f}   {mismatch:+.3f}")


if __name__ == "__main__":
    if len(sys.argv) < 3 or sys.argv[1] not in ("summary", "momentum", "lyapunov", "frequency", "stress"):
        sys.exit(__doc__)
    cmd, args = sys.argv[1], sys.argv[2:]
    if cmd == "summary":
        times = [float(x) for x in args[1].split(",")] if len(args) > 1 else None
        windows = [tuple(map(float, w.split("-"))) for w in args[2:]]
        summary(args[0], times, windows)
    else:
        for d in args:
            {"momentum": momentum, "lyapunov": lyapunov, "frequency": frequency, "stress": stress}[cmd](d)
