#!/usr/bin/env python3
"""The quick validation set: runs each shipped case that finishes in seconds and writes the
figures the README and docs/validation.md quote from them to docs/quick-figures.md, stamped
with the commit (standard library only).

    python3 docs/scripts/quick_figures.py            # regenerate docs/quick-figures.md
    python3 docs/scripts/quick_figures.py --check    # CI: fail when a quoted figure moved

Every case is deterministic for its seed (same bits on any thread count), so the check
compares the figures as printed (4 significant digits); a change of the physics or of the
random streams shows as a diff naming the case and the figure. Long figures (the GLM
channel, Re = 10^6, long times) are not here: docs/validation.md gives each its commit.
"""

import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
OUT = os.path.join(ROOT, "docs", "quick-figures.md")
BIN = os.environ.get("LANGEVIN_SPH", os.path.join(ROOT, "target", "release", "langevin-sph"))


def g(x):
    """Four significant digits."""
    return f"{x:.4g}"


def pct(x):
    return f"{100 * x:.4g} %"


def fig1(s):
    return [(f"rel. L2 vs Morris series at t = {e['time']:g} s", g(e["rel_l2"]))
            for e in s["error_vs_morris_series"]]


def fig2(s):
    us = s["u_star"]
    slope = s["log_law_slope"]
    return [
        ("profile vs the 1-D solution, rel. L2 over y+ >= 100", pct(s["error_vs_1d"])),
        ("u* (lower wall) vs sqrt(F e)", pct(us["lower"] / us["force_balance"] - 1)),
        ("bulk Re", f"{s['re_bulk']:.0f} ({100 * (s['re_bulk'] / s['reynolds_target'] - 1):+.2f} %)"),
        ("log-layer slope, SPH / 1-D solution", f"{g(slope['sph'])} / {g(slope['reference_1d'])}"),
    ]


def frozen(s):
    return [
        ("largest deviation from the Lyapunov solution (SE), all outputs", g(s["max_deviation_from_reference_in_se"])),
        ("time average over the stationary outputs: deviation (SE)",
         g(s["stationary_time_average"]["max_deviation_from_lyapunov_in_se"])),
        ("relative error of R at the end", g(s["relative_error_at_end"])),
    ]


def shear(s):
    return [
        ("largest deviation from the moment equations (SE)", g(s["max_deviation_from_reference_in_se"])),
        ("effective C_mu at the end", g(s["final"]["effective_c_mu"])),
    ]


def equilibrium(s):
    f = s["final"]
    r, k = f["reynolds_stress"], f["k"]
    return [
        ("R/k: xx, yy, zz, xy", ", ".join(g(v / k) for v in (r[0][0], r[1][1], r[2][2], r[0][1]))),
        ("effective C_mu", g(f["effective_c_mu"])),
        ("largest deviation from the moment equations (SE)", g(s["max_deviation_from_reference_in_se"])),
    ]


def decay(s):
    return [("largest deviation from the moment equations (SE)", g(s["max_deviation_from_reference_in_se"]))]


CASES = [
    ("Fig. 1, laminar start-up Poiseuille", "poiseuille-laminar.toml", fig1),
    ("Fig. 2, mixing-length channel, averaged over 0.5-1 s", "channel-mixing-length.toml", fig2),
    ("frozen OU (exponential, omega dt = 5)", "frozen-ou.toml", frozen),
    ("homogeneous shear, LRR-IP, consistent C0", "homogeneous-shear.toml", shear),
    ("local equilibrium shear (P = eps)", "shear-equilibrium.toml", equilibrium),
    ("decaying isotropic turbulence", "decaying-isotropic.toml", decay),
]


def commit():
    try:
        c = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                           capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True).stdout.strip()
        return c + (" (with uncommitted changes)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def rows():
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for title, file, extract in CASES:
            d = os.path.join(tmp, file.removesuffix(".toml"))
            cmd = [BIN, "run", os.path.join(ROOT, "ensembles", file), "--out", d, "--quiet"]
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                sys.exit(f"quick_figures: `langevin-sph run ensembles/{file}` failed ({r.returncode}): {r.stderr.strip()}")
            with open(os.path.join(d, "summary.json")) as f:
                s = json.load(f)
            for name, value in extract(s):
                out.append((title, f"langevin-sph run ensembles/{file}", name, value))
    return out


def table(rs):
    lines = ["| case | command | figure | value |", "|---|---|---|---|"]
    lines += [f"| {a} | `{b}` | {c} | {d} |" for a, b, c, d in rs]
    return lines


def main():
    check = "--check" in sys.argv[1:]
    if not os.path.exists(BIN):
        sys.exit(f"quick_figures: {BIN} not found: build it with `cargo build --release` (or set LANGEVIN_SPH)")
    new = table(rows())
    if check:
        try:
            with open(OUT) as f:
                old = [l.rstrip("\n") for l in f if l.startswith("|")]
        except FileNotFoundError:
            sys.exit(f"quick_figures: {OUT} is missing: run docs/scripts/quick_figures.py")
        if old != new:
            moved = [f"  was: {a}\n  now: {b}" for a, b in zip(old, new) if a != b]
            if len(old) != len(new):
                moved.append(f"  {len(old)} rows committed, {len(new)} now")
            sys.exit("quick_figures: quoted figures moved (regenerate docs/quick-figures.md and "
                     "re-state what quotes them):\n" + "\n".join(moved))
        print(f"quick_figures: all {len(new) - 2} figures as committed in docs/quick-figures.md")
        return
    text = [
        "# Quick figures",
        "",
        f"Generated by `python3 docs/scripts/quick_figures.py` on commit {commit()}; `.ci/run`",
        "regenerates them (`--check`) and fails when one moved. Each is the named run's",
        "`summary.json` with its file's seed: the same bits on any thread count.",
        "",
    ] + new
    with open(OUT + ".tmp", "w") as f:
        f.write("\n".join(text) + "\n")
    os.replace(OUT + ".tmp", OUT)
    print(f"wrote {OUT} ({len(new) - 2} figures)")


if __name__ == "__main__":
    main()
