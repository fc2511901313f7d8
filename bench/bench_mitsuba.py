#!/usr/bin/env python3
"""Mitsuba 3 throughput on a vrc scene: the Mitsuba half of the pt-vs-Mitsuba benchmark.

    python3 bench/bench_mitsuba.py SCENE.json [--spp N] [--variant llvm_ad_rgb] [--repeat R] [--sphere-mesh]

or from Python: measure(scene_path, spp) returns the same dict (bench/pt_vs_mitsuba.py uses it).

Converts the scene with scripts/mitsuba_scene.py (volpath, max_depth -1, rr_depth 5), renders it
once untimed (JIT compilation and kernel caching), then renders N spp `repeat` times with other
seeds and reports the fastest. Prints one JSON object:

    {"mitsuba_samples_per_second": width*height*spp/time_s, "spp": N, "time_s": ..., ...}

A sample is one camera path (one pixel sample), the unit vrc's stats use.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scripts"))
import mitsuba_scene as ms  # noqa: E402


def measure(scene, spp=256, variant=ms.DEFAULT_VARIANT, rr_depth=5, max_depth=-1, repeat=1,
            sphere_mesh=False):
    """Renders `scene` (a vrc JSON path) once untimed, then `repeat` times timed; returns the dict
    that the CLI prints (fastest timed render)."""
    mi = ms.setup_mitsuba(variant)
    import drjit as dr
    mi_scene, parsed = ms.load_mitsuba_scene(scene, spp=spp, max_depth=max_depth, rr_depth=rr_depth,
                                             sphere_mode="mesh" if sphere_mesh else "analytic")
    w, h = parsed["camera"]["width"], parsed["camera"]["height"]
    passes = ms.default_pass_count(w, h, spp)
    per = spp // passes

    def run(seed0):
        t0 = time.perf_counter()
        acc = None
        for k in range(passes):
            img = mi.render(mi_scene, seed=seed0 + k, spp=per)
            dr.eval(img)
            dr.sync_thread()
            acc = np.array(img) if acc is None else acc + np.array(img)
        return time.perf_counter() - t0, acc / passes

    t_warm, _ = run(1000003)  # warm-up: compiles the kernels
    times = []
    img = None
    for r in range(repeat):
        t, img = run(r * passes)
        times.append(t)
    t = min(times)
    return {
        "mitsuba_samples_per_second": round(w * h * spp / t, 1),
        "spp": spp,
        "time_s": round(t, 4),
        "width": w, "height": h,
        "passes": passes,
        "warmup_time_s": round(t_warm, 4),
        "times_s": [round(x, 4) for x in times],
        "variant": variant,
        "mitsuba_version": mi.__version__,
        "threads": dr.thread_count() if hasattr(dr, "thread_count") else os.cpu_count(),
        "mean_rgb": [round(float(x), 6) for x in img.reshape(-1, img.shape[-1])[:, :3].mean(0)],
        "sphere": "mesh" if sphere_mesh else "analytic",
        "scene": scene,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--variant", default=ms.DEFAULT_VARIANT)
    ap.add_argument("--rr-depth", type=int, default=5)
    ap.add_argument("--max-depth", type=int, default=-1)
    ap.add_argument("--sphere-mesh", action="store_true",
                    help="spheres as vrc's 48-segment triangle mesh (same geometry as vrc) instead of analytic")
    ap.add_argument("--repeat", type=int, default=1, help="timed renders; the fastest is reported")
    a = ap.parse_args(argv)
    print(json.dumps(measure(a.scene, a.spp, a.variant, a.rr_depth, a.max_depth, a.repeat, a.sphere_mesh)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
