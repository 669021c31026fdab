#!/usr/bin/env python3
"""The eddy-viscosity channel's quoted stress and wall-unit figures from run directories
(docs/validation.md, issue 20):

    python3 docs/scripts/channel_stress.py OUT...

For each run: the error against the 1-D solution, bulk Re, u* at each wall over sqrt(F e),
the log slope, the wall reflections; then, against the force balance u*^2 (1 - y/e) over
0.2 e < y < 1.8 e (in u*^2), the largest deviation of the model's stress on the mean
profile (/profiles/average/shear_stress/mean_profile), of the particles' own estimate
(shear_stress/total), of the pair forces' flux (pair_flux), and of the pair flux plus the
particle-scale stress -<u'v'> (everywhere as well); -<u'v'> itself; and the viscous
operator's error on the exact profile per bin (lower half).

Needs h5py and numpy (pip install h5py numpy).
"""
import json
import sys

import h5py
import numpy as np


def main(dirs):
    for d in dirs:
        s = json.load(open(f"{d}/summary.json"))
        a = h5py.File(f"{d}/run.h5", "r")["/profiles/average"]
        us = s["u_star"]["force_balance"]
        u = a["u"][:]
        n = len(u)
        # The bins span the channel [0, 2e]: e from Re_tau = u* e / nu (the paper's water).
        e = s["re_tau"] * 1e-6 / us
        y = (np.arange(n) + 0.5) * 2 * e / n
        ref = us**2 * (1 - y / e)
        inside = (y > 0.2 * e) & (y < 1.8 * e)
        print(
            f"{d}: error {100 * s['error_vs_1d']:.4f} %, bulk Re {s['re_bulk']:.0f} "
            f"({100 * (s['re_bulk'] / s['reynolds_target'] - 1):+.2f} %), u*/sqrt(F e) "
            f"{s['u_star']['lower'] / us:.4f} {s['u_star']['upper'] / us:.4f}, log slope "
            f"{s['log_law_slope']['sph']:.3f} (1-D {s['log_law_slope']['reference_1d']:.3f}), "
            f"{s['wall_reflections']} reflections"
        )
        for name in ["mean_profile", "total", "pair_flux"]:
            dev = (a[f"shear_stress/{name}"][:] - ref) / us**2
            k = np.argmax(np.abs(dev[inside]))
            print(f"  {name:13s} max |dev| {np.abs(dev[inside]).max():.4f} at y/e = {y[inside][k] / e:.3f}")
        uv = a["particle_scale/minus_uv"][:]
        dev = (a["shear_stress/pair_flux"][:] + uv - ref) / us**2
        print(f"  pair + -<u'v'> max |dev| {np.abs(dev[inside]).max():.4f} (everywhere {np.abs(dev).max():.4f})")
        print(f"  -<u'v'>/u*^2 max {np.abs(uv[inside]).max() / us**2:.4f} inside, first bins {np.round(uv[:3] / us**2, 4)}")
        print(f"  viscous operator error / F, lower half: {np.round(a['viscous_operator_error'][: n // 2], 2)}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
