#!/usr/bin/env python3
"""Do a change's images agree with the base's within noise? (scripts/image-bits.sh --keep)

    within-noise.py A B C

A and B: the base's images with two seeds; C: the change's, with A's seed. For every image of C
that is not bit-identical to A's, the change's difference from the base, rms(C - A), is set against
the base's own seed-to-seed noise, rms(B - A); likewise the mean: |mean(C) - mean(A)| against
|mean(B) - mean(A)|. A change that only rounds differently gives ratios near 0; one that draws
other random numbers (a walk that branched on a rounded value) gives ratios near 1; a bias shows
as ratios well above 1 once the images carry enough samples that the noise is below it.
Exit status 1 when some rms ratio exceeds --bound (default 1.25).
"""
import argparse
import glob
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bindings", "python"))
import vrc  # noqa: E402


def rms(x):
    return float(np.sqrt(np.mean(np.square(x, dtype=np.float64))))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("c")
    parser.add_argument("--bound", type=float, default=1.25)
    args = parser.parse_args()
    identical, compared, worst = 0, 0, 0.0
    rows = []
    for c_path in sorted(glob.glob(os.path.join(args.c, "*.exr"))):
        name = os.path.basename(c_path)
        a_path, b_path = os.path.join(args.a, name), os.path.join(args.b, name)
        if not (os.path.exists(a_path) and os.path.exists(b_path)):
            rows.append((name, "missing in the base", None, None))
            continue
        if open(a_path, "rb").read() == open(c_path, "rb").read():
            identical += 1
            continue
        a, b, c = (vrc.read_image(p).astype(np.float64) for p in (a_path, b_path, c_path))
        noise = rms(b - a)
        ratio = rms(c - a) / noise if noise > 0 else float("inf")
        mean_noise = abs(b.mean() - a.mean())
        mean_ratio = abs(c.mean() - a.mean()) / mean_noise if mean_noise > 0 else float("inf")
        rows.append((name, f"{rms(c - a):.3g} vs {noise:.3g}", ratio, mean_ratio))
        compared += 1
        worst = max(worst, ratio)
    for name, text, ratio, mean_ratio in rows:
        if ratio is None:
            print(f"{name}: {text}")
        else:
            print(f"{name}: rms(C-A) {text} = {ratio:.3g}; mean difference ratio {mean_ratio:.3g}")
    print(f"within-noise.py: {identical} identical, {compared} differ, worst rms ratio {worst:.3g} "
          f"(bound {args.bound})")
    missing = any(r[2] is None for r in rows)
    return 1 if worst > args.bound or missing else 0


if __name__ == "__main__":
    sys.exit(main())
