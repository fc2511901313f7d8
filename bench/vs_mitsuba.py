#!/usr/bin/env python3
"""Head to head with Mitsuba 3 on a user's Mitsuba XML scene: the same file rendered by Mitsuba 3
(volpath as the file says, llvm_ad_rgb) and by vrc's pt and rc, with the time each needs to reach
the same error and its FLIP there.

    bench/vs-mitsuba SCENE.xml [--reference-spp N | --reference EXR] [--cap-s S] [--out DIR]

The reference is Mitsuba's own render of the file at --reference-spp (in two halves with other
seeds, whose difference gives its noise), or a render of it given by --reference (the examples'
are in tests/data/mitsuba_xml/). Each renderer then renders 1, 2, 4, ... spp (rc: its spp,
default settings otherwise) until its relMSE is below --stop-relmse or one render takes --cap-s.
relMSE = mean((img - ref)^2 / (ref^2 + 0.01)) minus the reference's own noise; time = Mitsuba's
wall clock minus its JIT compile time, vrc's integrator time (--stats, planner included). The
target error is the worst of the three best errors, so every renderer reaches it; times to it are
interpolated in log-log between the renders around it. The means are each renderer's most
converged render against the reference's.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(ROOT, "scripts"))
from accuracy_vs_time import (RELMSE_EPS, curve, flip_hdr, mitsuba_render_timed, read_exr, relmse,  # noqa: E402
                              time_at, write_exr)


def mitsuba_setup(variant):
    import mitsuba_scene as ms
    mi = ms.setup_mitsuba(variant)
    import drjit as dr
    if variant.startswith("llvm"):
        dr.set_flag(dr.JitFlag.KernelHistory, True)
    return mi, dr


def mitsuba_render(mi, dr, scene, spp, seed, llvm):
    """(image, seconds without JIT compilation) of spp samples (passes of at most 4 M paths)."""
    w, h = scene.sensors()[0].film().crop_size()
    import mitsuba_scene as ms
    img, t, jit = mitsuba_render_timed(mi, dr, scene, spp, seed, ms.default_pass_count(w, h, spp), llvm)
    return img, max(t - jit, 1e-6)


def vrc_render(exe, scene, integrator, spp, seed, out):
    stats_path = out[:-4] + ".stats.json"
    cmd = [exe, scene, "--integrator", integrator, "--spp", str(spp), "--seed", str(seed), "-o", out,
           "--stats", stats_path, "--quiet"]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        raise SystemExit(f"vs-mitsuba: vrc-render {integrator} failed: {(run.stderr.strip().splitlines() or ['?'])[-1]}")
    with open(stats_path) as f:
        stats = json.load(f)
    plan = stats.get("plan") if isinstance(stats.get("plan"), dict) else {}
    return read_exr(out), float(stats["time_s"]) + float(plan.get("time_s", 0.0)), run.stderr.strip()


def sweep(render_one, stop, cap_s, max_spp, ref, noise, name, log):
    pts, spp = [], 1
    while spp <= max_spp:
        img, t = render_one(spp)
        e = relmse(img, ref) - noise
        pts.append({"method": name, "spp": spp, "time_s": t, "relmse": e, "img": img})
        log(f"{name} {spp} spp: {t:.3f} s, relMSE {e:.3g}")
        if e < stop or t > cap_s:
            break
        spp *= 2
    return pts


def print_tables(rows, points, target):
    """The equal-error table at `target` (rows: time, FLIP, mean of each renderer) and the times to
    rc's own error, along relMSE ~ 1/time beyond the unbiased renderers' last render."""
    t_mts = rows[0]["time_s"]
    print(f"| renderer | time to relMSE {target:.3g} | speed-up vs Mitsuba | FLIP there (spp) | mean / Mitsuba's (spp) |")
    print("|---|---|---|---|---|")
    for r in rows:
        # rc's first render (its caches) may already beat the target: its time is then an upper bound.
        bound = r["how"] == "first point already below"
        t = "–" if r["time_s"] is None else ("≤ " if bound else "") + f"{r['time_s']:.3g} s" + (
            f" ({r['how']})" if r["how"] and not bound else "")
        speed = "–" if r["time_s"] is None or t_mts is None else ("≥ " if bound else "") + f"{t_mts / r['time_s']:.2f}x"
        print(f"| {r['renderer']} | {t} | {speed} | {r['flip']:.4f} ({r['flip_spp']}) | "
              f"{r['mean_ratio']:.4f} ({r['mean_spp']}) |")
    rc_pts = sorted(points["vrc rc"], key=lambda p: p["relmse"])
    if not rc_pts or rc_pts[0]["relmse"] >= target:
        return
    rc_e, rc_t = rc_pts[0]["relmse"], rc_pts[0]["time_s"]
    print(f"\nAt rc's best error, relMSE {rc_e:.3g} (rc: {rc_t:.3g} s at {rc_pts[0]['spp']} spp):\n")
    print("| renderer | time to it | rc's speed-up |")
    print("|---|---|---|")
    for m in ("Mitsuba 3", "vrc pt"):
        t, how = time_at(curve(points[m], m), rc_e, True)
        print(f"| {m} | {t:.3g} s{' (' + how + ')' if how else ''} | {t / rc_t:.2f}x |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", help="Mitsuba 3 XML scene")
    ap.add_argument("--reference-spp", type=int, default=4096)
    ap.add_argument("--reference", default=None,
                    help="a Mitsuba render of the scene to use instead of rendering one (EXR; its noise is read "
                         "from NAME_reference.json beside it, relmse_reference, when there)")
    ap.add_argument("--stop-relmse", type=float, default=1e-3)
    ap.add_argument("--cap-s", type=float, default=20.0, help="stop a sweep after a render this long")
    ap.add_argument("--max-spp", type=int, default=2048)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--vrc-render", default=os.path.join(ROOT, "build", "vrc-render"))
    ap.add_argument("--out", default=None, help="folder for the images (default build/vs-mitsuba/NAME)")
    ap.add_argument("--json", default=None, help="also write the results as JSON here")
    ap.add_argument("--tables", action="store_true", help="SCENE is a --json file: print its tables again")
    a = ap.parse_args(argv)
    if a.tables:
        d = json.load(open(a.scene))
        print_tables(d["rows"], d["points"], d["target_relmse"])
        return 0
    scene = os.path.abspath(a.scene)
    name = os.path.splitext(os.path.basename(scene))[0]
    out = a.out or os.path.join(ROOT, "build", "vs-mitsuba", name)
    os.makedirs(out, exist_ok=True)
    log = lambda m: print(f"vs-mitsuba {name}: {m}", file=sys.stderr, flush=True)

    # vrc first reads the file: a scene it refuses stops here, before Mitsuba spends minutes on it.
    _, _, warnings = vrc_render(a.vrc_render, scene, "pt", 1, 1, os.path.join(out, "probe.exr"))
    if warnings:
        log("vrc's loader warned:\n" + warnings)

    mi, dr = mitsuba_setup(a.variant)
    llvm = a.variant.startswith("llvm")
    mts = mi.load_file(scene)
    mitsuba_render(mi, dr, mts, 1, 77777, llvm)  # JIT warm-up
    if a.reference:
        ref = read_exr(a.reference)
        meta_path = a.reference[:-4] + "_reference.json"
        meta = json.load(open(meta_path)) if os.path.exists(meta_path) else {}
        noise = float(meta.get("relmse_reference", 0.0))
        a.reference_spp = int(meta.get("spp", 0))
        log(f"reference {a.reference} ({a.reference_spp or '?'} spp, noise relMSE {noise:.2g})")
    else:
        halves = []
        for k in range(2):
            img, t = mitsuba_render(mi, dr, mts, a.reference_spp // 2, 900001 + 1000003 * k, llvm)
            halves.append(img)
            log(f"reference half {k + 1}/2: {a.reference_spp // 2} spp, {t:.1f} s")
        ref = 0.5 * (halves[0] + halves[1])
        noise = float(np.mean((halves[0] - halves[1]) ** 2 / (ref ** 2 + RELMSE_EPS))) / 4
        write_exr(os.path.join(out, "mitsuba_reference.exr"), ref)

    seed = [1]

    def mitsuba_one(spp):
        seed[0] += spp
        return mitsuba_render(mi, dr, mts, spp, seed[0], llvm)

    def vrc_one(integrator):
        def one(spp):
            img, t, _ = vrc_render(a.vrc_render, scene, integrator, spp, 7, os.path.join(out, f"{integrator}-spp{spp}.exr"))
            return img, t
        return one

    for integrator in ("pt", "rc"):  # kernels compiled and cached before anything is timed
        vrc_render(a.vrc_render, scene, integrator, 1, 1, os.path.join(out, "probe.exr"))
    points = {"Mitsuba 3": sweep(mitsuba_one, a.stop_relmse, a.cap_s, a.max_spp, ref, noise, "Mitsuba 3", log),
              "vrc pt": sweep(vrc_one("pt"), a.stop_relmse, a.cap_s, a.max_spp, ref, noise, "vrc pt", log),
              "vrc rc": sweep(vrc_one("rc"), a.stop_relmse, a.cap_s, a.max_spp, ref, noise, "vrc rc", log)}
    best = {m: min(p["relmse"] for p in pts) for m, pts in points.items()}
    target = max(max(best.values()), 1e-6)
    ref_mean = ref.mean()
    rows = []
    for m, pts in points.items():
        env = curve(pts, m)
        t, how = time_at(env, target, m != "vrc rc")
        near = min(pts, key=lambda p: abs(math.log(max(p["relmse"], 1e-12)) - math.log(target)))
        last = pts[-1]
        rows.append({"renderer": m, "time_s": t, "how": how, "flip": flip_hdr(near["img"], ref), "flip_spp": near["spp"],
                     "mean_ratio": float(last["img"].mean() / ref_mean), "mean_spp": last["spp"],
                     "best_relmse": best[m]})
    print(f"\n{name}: Mitsuba 3 {mi.__version__} ({a.variant}) reference {a.reference_spp} spp, mean "
          f"{ref_mean:.5g} (noise relMSE {noise:.2g})\n")
    print_tables(rows, points, target)
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"scene": scene, "target_relmse": target, "reference_spp": a.reference_spp, "noise": noise,
                       "reference_mean": float(ref_mean), "rows": rows,
                       "points": {m: [{k: v for k, v in p.items() if k != "img"} for p in pts]
                                  for m, pts in points.items()}}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
