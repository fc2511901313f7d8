"""Plots the radiance cache's error against its tolerance: renders a scene with integrator rc at each
tolerance, measures the relative RMS error against a path-traced reference of the same scene, and
writes the curve (and the record counts) to a PNG with matplotlib (Agg: no display needed).

Usage: python3 examples/python/error_vs_tolerance.py SCENE.json OUT.png [reference spp, default 1024]

At a small size the error stops falling below some tolerance: there the noise of the other terms
(the path-traced surface term, the reference itself) dominates."""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import vrc  # noqa: E402

TOLERANCES = (0.02, 0.05, 0.1, 0.2, 0.4)


def relative_rmse(image, reference):
    return float(np.sqrt(np.mean((image - reference) ** 2)) / max(np.sqrt(np.mean(reference ** 2)), 1e-12))


def main(argv):
    if len(argv) < 3:
        print(__doc__.strip(), file=sys.stderr)
        return 1
    scene_path, out = argv[1], argv[2]
    reference_spp = int(argv[3]) if len(argv) > 3 else 1024
    device = vrc.Device()
    scene = vrc.Scene(device).load_file(scene_path).commit()
    reference = vrc.Renderer(device, "pt", scene, spp=reference_spp, seed=1).render()
    errors, records = [], []
    for tolerance in TOLERANCES:
        # direct_lights=0: single scattering from the lights comes from the cache, where the tolerance acts.
        r = vrc.Renderer(device, "rc", scene, spp=4, tolerance=tolerance, direct_lights=0)
        errors.append(relative_rmse(r.render(), reference))
        records.append(sum(r.stats().get("cache", {}).get("records", {}).values()))
        print("tolerance %.3f: relative RMSE %.4f, %d records" % (tolerance, errors[-1], records[-1]))
    fig, ax = plt.subplots(figsize=(5, 3.5), dpi=100)
    ax.loglog(TOLERANCES, errors, "o-", label="rc vs pt (%d spp)" % reference_spp)
    ax.set_xlabel("tolerance")
    ax.set_ylabel("relative RMSE")
    ax.set_title(scene_path.rsplit("/", 1)[-1])
    ax2 = ax.twinx()
    ax2.semilogx(TOLERANCES, records, "s--", color="grey", label="records")
    ax2.set_ylabel("records")
    fig.legend(loc="upper center", fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
    print("wrote %s" % out)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except vrc.VrcError as e:
        print("error_vs_tolerance.py: %s" % e, file=sys.stderr)
        sys.exit(1)
