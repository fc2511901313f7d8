#!/usr/bin/env python3
"""Renders the validation scenes (VALIDATION_SCENES below, tests/scenes/<name>.json; --all: every
tests/scenes/*.json that has a reference) with Mitsuba 3 into tests/data/<name>.exr (float32 RGB) and
tests/data/<name>_reference.json (spp, timing, mean, and the noise of the reference itself).

    python3 scripts/make_references.py                  # the validation scenes, each at its SCENE_SPP
    python3 scripts/make_references.py --spp 4096 fog_point camera_in_fog

Each reference is the average of two independent halves of spp/2 samples per pixel. Half h
(h = 0, 1) is rendered in passes k = 0, 1, ... with Mitsuba seed 2k + h, so half 0 starts at seed 0
and half 1 at seed 1 and no seed is used twice. The JSON reports, over all pixels and channels,

    relmse_half_vs_half = mean( (A - B)^2 / (((A + B) / 2)^2 + eps) ),  eps = 0.01
    mse_half_vs_half    = mean( (A - B)^2 )

A and B are independent with the same variance, so E[(A - B)^2] = 2 Var(half) = 4 Var(ref):
relmse_reference = relmse_half_vs_half / 4 estimates the reference's own relMSE against the
truth, and relvar_per_sample = relmse_half_vs_half * spp / 4 is the relative variance of one
Mitsuba sample per pixel (an N-spp Mitsuba render has relMSE about relvar_per_sample / N).
"""
import argparse
import glob
import hashlib
import json
import os
import platform
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import mitsuba_scene as ms  # noqa: E402

DEFAULT_SPP = 32768
# The validation scenes (tests/scenes holds other engineers' scenes too; --all renders every one).
VALIDATION_SCENES = ["fog_point", "spot_sphere", "cornell_aniso", "camera_in_fog",
                     "area_outside", "spot_fog_floor", "dense_block", "many_lights_fog", "cornell_box_g07",
                     "smoke_point", "smoke_box_area", "backscatter_fog", "spot_forward_fog", "env_fog"]
# Default spp of scenes that need more samples than DEFAULT_SPP (point lights in fog); --spp overrides.
SCENE_SPP = {"many_lights_fog": 131072}
# Scenes whose correct image is known exactly, so they get no Mitsuba reference (--all skips them).
NO_REFERENCE = {"boxed_light": "an opaque closed box around the only light: the image is exactly black"}
EMITTER_MAPPING = ("area emitter with a null BSDF plus a non-emissive copy of the shape "
                   "(twosided diffuse, the vrc albedo) moved 10 * (1 + max|p|) * 8.9e-5 behind its emitting side")
RELMSE_EPS = 0.01


def relmse(a, b, eps=RELMSE_EPS):
    ref = 0.5 * (a + b)
    return float(np.mean((a - b) ** 2 / (ref * ref + eps)))


def render_reference(scene_path, spp, variant, rr_depth, pass_spp):
    mi = ms.setup_mitsuba(variant)
    mi_scene, scene = ms.load_mitsuba_scene(scene_path, spp=1, rr_depth=rr_depth)
    w, h = scene["camera"]["width"], scene["camera"]["height"]
    if spp % 2:
        raise SystemExit("spp must be even (two halves)")
    half = spp // 2
    if pass_spp is None:
        pass_spp = max(1, min(half, ms.MAX_PATHS_PER_PASS // (w * h)))
    passes = max(1, (half + pass_spp - 1) // pass_spp)
    if half % passes:
        raise SystemExit(f"spp/2 = {half} is not a multiple of the pass count {passes}")
    t0 = time.time()
    halves = [ms.render_passes(mi_scene, half, [2 * k + hh for k in range(passes)]) for hh in (0, 1)]
    dt = time.time() - t0
    a, b = halves
    ref = 0.5 * (a + b)
    rm = relmse(a, b)
    info = {
        "scene": os.path.relpath(scene_path, ROOT),
        "scene_sha256": hashlib.sha256(open(scene_path, "rb").read()).hexdigest(),
        "width": w, "height": h,
        "spp": spp,
        "variant": variant,
        "mitsuba_version": mi.__version__,
        "drjit_version": __import__("drjit").__version__,
        "integrator": {"type": "volpath", "max_depth": -1, "rr_depth": rr_depth, "hide_emitters": False},
        "sampler": "independent",
        "seeds": f"half 0: seeds 0,2,..,{2 * passes - 2}; half 1: seeds 1,3,..,{2 * passes - 1}; "
                 f"{passes} passes of {half // passes} spp per half",
        "time_s": round(dt, 2),
        "samples_per_second": round(w * h * spp / dt),
        "threads": os.cpu_count(),
        "emitters": EMITTER_MAPPING,
        "machine": platform.processor() or platform.machine(),
        "mean_rgb": [round(float(x), 6) for x in ref.reshape(-1, 3).mean(0)],
        "max": round(float(ref.max()), 6),
        "relmse_eps": RELMSE_EPS,
        "relmse_half_vs_half": float(f"{rm:.6g}"),
        "mse_half_vs_half": float(f"{float(np.mean((a - b) ** 2)):.6g}"),
        "relmse_reference": float(f"{rm / 4:.6g}"),
        "relvar_per_sample": float(f"{rm * spp / 4:.6g}"),
        "mean_rgb_half0": [round(float(x), 6) for x in a.reshape(-1, 3).mean(0)],
        "mean_rgb_half1": [round(float(x), 6) for x in b.reshape(-1, 3).mean(0)],
    }
    return ref, info


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("names", nargs="*", help=f"scene names (default: {' '.join(VALIDATION_SCENES)})")
    ap.add_argument("--all", action="store_true", help="every tests/scenes/*.json")
    ap.add_argument("--spp", type=int, default=None,
                    help=f"total spp per scene (default {DEFAULT_SPP}, or the scene's SCENE_SPP entry)")
    ap.add_argument("--variant", default=ms.DEFAULT_VARIANT)
    ap.add_argument("--rr-depth", type=int, default=5)
    ap.add_argument("--pass-spp", type=int, default=None, help="spp per mi.render call (default: 4M paths)")
    ap.add_argument("--scenes-dir", default=os.path.join(ROOT, "tests", "scenes"))
    ap.add_argument("--out-dir", default=os.path.join(ROOT, "tests", "data"))
    a = ap.parse_args(argv)
    if a.all:
        paths = sorted(glob.glob(os.path.join(a.scenes_dir, "*.json")))
        for p in list(paths):
            n = os.path.splitext(os.path.basename(p))[0]
            if n in NO_REFERENCE:
                print(f"skipping {n}: {NO_REFERENCE[n]}", file=sys.stderr)
                paths.remove(p)
    else:
        paths = [os.path.join(a.scenes_dir, n + ".json") for n in (a.names or VALIDATION_SCENES)]
        for p in paths:
            if not os.path.exists(p):
                raise SystemExit(f"no such scene: {p}")
    os.makedirs(a.out_dir, exist_ok=True)
    command = " ".join(["python3", "scripts/make_references.py"] + (argv if argv is not None else sys.argv[1:]))
    total = 0.0
    for p in paths:
        name = os.path.splitext(os.path.basename(p))[0]
        spp = a.spp if a.spp is not None else SCENE_SPP.get(name, DEFAULT_SPP)
        img, info = render_reference(p, spp, a.variant, a.rr_depth, a.pass_spp)
        info["command"] = command
        ms.write_exr(os.path.join(a.out_dir, name + ".exr"), img)
        with open(os.path.join(a.out_dir, name + "_reference.json"), "w") as f:
            json.dump(info, f, indent=2)
            f.write("\n")
        total += info["time_s"]
        print(json.dumps({"name": name, "mean_rgb": info["mean_rgb"], "time_s": info["time_s"],
                          "relmse_half_vs_half": info["relmse_half_vs_half"]}), flush=True)
    print(json.dumps({"total_time_s": round(total, 1), "scenes": len(paths)}))


if __name__ == "__main__":
    main()
