#!/usr/bin/env python3
"""Run through bench/radius-1d, which creates the Python environment (scripts/bench-venv.sh).

The seed's Figure 1f: valid radius along a line through two point lights, numerically optimal vs
the "first" and "second" metrics (lib/reference/radius_study.h). Writes radius_1d.csv
(x,optimal,metric1,metric2) and radius_1d.png into the current directory.

    bench/radius-1d [vrc-bench-radius-1d options: --samples N --positions N --sigma-t S --eps E --fp64]

The program is looked up as $VRC_BUILD_DIR/bench/vrc-bench-radius-1d, else <repo>/build/bench/.
"""
import csv
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def find_binary():
    build = os.environ.get("VRC_BUILD_DIR", os.path.join(REPO, "build"))
    exe = os.path.join(build, "bench", "vrc-bench-radius-1d")
    if not os.access(exe, os.X_OK):
        sys.exit(f"radius-1d: {exe} not found; build it with\n"
                 f"  cmake -S {REPO} -B {build} && cmake --build {build} --target vrc-bench-radius-1d\n"
                 "or point VRC_BUILD_DIR at a build directory that has it")
    return exe


def main():
    exe = find_binary()
    csv_path, png_path = "radius_1d.csv", "radius_1d.png"
    run = subprocess.run([exe, "--out", csv_path] + sys.argv[1:], capture_output=True, text=True)
    sys.stderr.write(run.stderr)
    if run.returncode != 0:
        sys.exit(f"radius-1d: {exe} failed ({run.returncode})")
    sys.stdout.write(run.stdout)
    lights, saddles, setup = [], [], ""
    for line in run.stdout.splitlines():
        f = line.split()
        if len(f) >= 3 and f[1] == "light":
            lights.append((float(f[2]), float(f[3])))
        elif len(f) >= 3 and f[1] == "saddle":
            saddles.append(float(f[2]))
        elif len(f) >= 2 and f[1] == "sigma_t":
            setup = " ".join(f[1:])

    with open(csv_path) as fh:
        rows = list(csv.DictReader(fh))
    assert rows and list(rows[0].keys()) == ["x", "optimal", "metric1", "metric2"], "unexpected CSV header"
    col = {k: [float(r[k]) for r in rows] for k in rows[0]}
    x = col["x"]

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, gridspec_kw={"height_ratios": [3, 1.4]})
    top.plot(x, col["optimal"], "k-", lw=2.2, label="numerically optimal")
    top.plot(x, col["metric1"], "-", color="tab:orange", lw=1.4, label='metric "first" (per-sample |grad|)')
    top.plot(x, col["metric2"], "--", color="tab:blue", lw=1.4, label='metric "second" (Hessian)')
    top.set_yscale("log")
    top.set_ylabel("valid radius R (m)")
    top.set_title("Valid radius along the line through two point lights" + (f"\n({setup})" if setup else ""))
    for ax in (top, bottom):
        for i, (lx, intensity) in enumerate(lights):
            ax.axvline(lx, color="gold", lw=1.5, zorder=0, label=("point lights" if ax is top and i == 0 else None))
        for xs in saddles:
            ax.axvline(xs, color="tab:green", ls=":", lw=1.2, zorder=0)
    for lx, intensity in lights:
        top.annotate(f"I = {intensity:g}", (lx, 1.0), xycoords=("data", "axes fraction"), xytext=(4, -14),
                     textcoords="offset points", fontsize=9)
    for i, xs in enumerate(saddles):
        j = min(range(len(x)), key=lambda k: abs(x[k] - xs))
        top.plot([xs], [col["optimal"][j]], "o", color="tab:green", ms=7,
                 label=("saddle (dL/dx = 0)" if i == 0 else None))
    top.legend(loc="lower center", fontsize=9)
    top.grid(True, which="both", alpha=0.3)

    bottom.axhspan(0.5, 2.0, color="0.92", zorder=-1, label="[0.5, 2]")
    bottom.plot(x, [m / o for m, o in zip(col["metric1"], col["optimal"])], "-", color="tab:orange", lw=1.4)
    bottom.plot(x, [m / o for m, o in zip(col["metric2"], col["optimal"])], "--", color="tab:blue", lw=1.4)
    bottom.axhline(1.0, color="k", lw=0.8)
    bottom.set_yscale("log")
    bottom.set_ylim(0.3, 3.5)
    bottom.set_yticks([0.5, 1, 2, 3])
    bottom.set_yticklabels(["0.5", "1", "2", "3"])
    bottom.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    bottom.set_ylabel("metric / optimal")
    bottom.set_xlabel("x (m)")
    bottom.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(png_path, dpi=130)
    print(f"# wrote {png_path}")


if __name__ == "__main__":
    main()
