#!/usr/bin/env python3
"""Mitsuba 3 references of the hand-written Mitsuba XML scenes (examples/mitsuba/*.xml): each file
rendered as it is by Mitsuba 3 (mi.load_file; llvm_ad_rgb) in two halves with their own seeds, to
tests/data/mitsuba_xml/<name>.exr and <name>_reference.json (mean RGB, the halves' means, its
own relMSE noise, spp, time, Mitsuba's version), which tests/test_mitsuba_xml_scenes.cpp holds vrc's renders to.

    py="$(bash scripts/bench-venv.sh)"; "$py" scripts/mitsuba_xml_references.py [--spp N] [NAME ...]
"""
import argparse
import glob
import json
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import mitsuba_scene as ms  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*")
    ap.add_argument("--spp", type=int, default=8192)
    ap.add_argument("--variant", default=ms.DEFAULT_VARIANT)
    ap.add_argument("--out", default=os.path.join(ROOT, "tests", "data", "mitsuba_xml"))
    a = ap.parse_args()
    mi = ms.setup_mitsuba(a.variant)
    os.makedirs(a.out, exist_ok=True)
    paths = sorted(glob.glob(os.path.join(ROOT, "examples", "mitsuba", "*.xml")))
    if a.names:
        paths = [p for p in paths if os.path.splitext(os.path.basename(p))[0] in a.names]
    for path in paths:
        name = os.path.splitext(os.path.basename(path))[0]
        scene = mi.load_file(path)
        w, h = scene.sensors()[0].film().crop_size()
        t0 = time.time()
        halves = []
        for k, seed in enumerate((900001, 1900004)):
            passes = ms.default_pass_count(w, h, a.spp // 2)
            img = ms.render_passes(scene, a.spp // 2, [seed + 1000 * i for i in range(passes)])
            halves.append(np.asarray(img, dtype=np.float64)[:, :, :3])
        dt = time.time() - t0
        img = 0.5 * (halves[0] + halves[1])
        ms.write_exr(os.path.join(a.out, name + ".exr"), img)
        meta = {"scene": os.path.relpath(path, ROOT), "spp": a.spp, "variant": a.variant,
                "mitsuba_version": mi.__version__, "time_s": round(dt, 1), "size": [w, h],
                "mean_rgb": [float(x) for x in img.reshape(-1, 3).mean(0)],
                "mean_rgb_half0": [float(x) for x in halves[0].reshape(-1, 3).mean(0)],
                "mean_rgb_half1": [float(x) for x in halves[1].reshape(-1, 3).mean(0)],
                # The reference's own variance in relMSE: relMSE(half0, half1) / 4 (relMSE with eps 0.01).
                "relmse_reference": float(np.mean((halves[0] - halves[1]) ** 2 / (img ** 2 + 0.01))) / 4}
        with open(os.path.join(a.out, name + "_reference.json"), "w") as f:
            json.dump(meta, f, indent=1)
        print(json.dumps({"name": name, "mean_rgb": meta["mean_rgb"], "time_s": meta["time_s"]}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
