#!/usr/bin/env python3
"""What accuracy costs in time for rc's spherical-harmonic records: one scene rendered with
sh_order -1 (the radiance toward the camera ray, the records before SH), 1, 2, ..., 8, and the order
rc picks by default, each compared with a Mitsuba 3 reference. Prints one markdown table.

    py="$(bash scripts/bench-venv.sh)"
    "$py" bench/sh_orders.py [SCENE.json] [--width 512] [--compare 128] [--spp 2] [--ref-spp 8192]

Every image is rendered at --width pixels across and box-filtered to --compare before it is
compared (the protocol of bench/rc-vs-pt). The reference is Mitsuba 3's volpath at --compare pixels
(scripts/make_references.py: two halves, whose relMSE / 4 is its own noise; that noise is
subtracted from every relMSE); it is rendered once into --work and reused. FLIP is NVIDIA's
flip-evaluator in HDR mode against the reference. Bytes per record: the indirect cache's
(cache.bytes_per_record in the stats). Needs a build (scripts/build.sh)."""
import argparse
import json
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def load_exr(path):
    import OpenEXR
    return np.asarray(OpenEXR.File(path).channels()["RGB"].pixels, dtype=np.float64)


def box(img, size):
    f = img.shape[1] // size
    h = img.shape[0] // f
    return img[: h * f, : size * f].reshape(h, f, size, f, 3).mean(axis=(1, 3))


def relmse(a, ref):  # lib/reference/image_metrics.h
    return float(np.mean((a - ref) ** 2 / (ref * ref + 1e-2)))


def scene_at(scene, width, path):
    with open(scene) as f:
        s = json.load(f)
    cam = s["camera"]
    cam["height"] = max(1, round(cam["height"] * width / cam["width"]))
    cam["width"] = width
    with open(path, "w") as f:
        json.dump(s, f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", nargs="?", default=os.path.join(ROOT, "tests", "scenes", "cornell_box_g07.json"))
    ap.add_argument("--width", type=int, default=512)
    ap.add_argument("--compare", type=int, default=128)
    ap.add_argument("--spp", type=int, default=2, help="rc camera rays per pixel")
    ap.add_argument("--ref-spp", type=int, default=8192)
    ap.add_argument("--orders", default="-1,1,2,3,4,5,6,7,8,0")
    ap.add_argument("--work", default=os.path.join(ROOT, "build", "bench-sh-orders"))
    ap.add_argument("--render", default=os.path.join(ROOT, "build", "vrc-render"))
    a = ap.parse_args()
    name = os.path.splitext(os.path.basename(a.scene))[0]
    os.makedirs(os.path.join(a.work, "scenes"), exist_ok=True)
    ref_path = os.path.join(a.work, f"{name}.exr")
    if not os.path.exists(ref_path):
        scene_at(a.scene, a.compare, os.path.join(a.work, "scenes", f"{name}.json"))
        subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "make_references.py"), "--spp", str(a.ref_spp),
                        "--scenes-dir", os.path.join(a.work, "scenes"), "--out-dir", a.work, name], check=True)
    ref = load_exr(ref_path)
    with open(os.path.join(a.work, f"{name}_reference.json")) as f:
        made = json.load(f)
    var_ref, ref_spp = made["relmse_reference"], made["spp"]
    big = os.path.join(a.work, f"{name}_{a.width}.json")
    scene_at(a.scene, a.width, big)
    rows = []
    for order in [int(o) for o in a.orders.split(",")]:
        out = os.path.join(a.work, f"{name}_{a.width}_sh{order}.exr")
        stats = out[:-4] + ".json"
        subprocess.run([a.render, big, "--integrator", "rc", "--spp", str(a.spp), "--seed", "1", "--sh-order", str(order),
                        "-o", out, "--stats", stats, "-q"], check=True)
        with open(stats) as f:
            st = json.load(f)
        img = box(load_exr(out), a.compare)
        e = max(relmse(img, ref) - var_ref, 1e-12)
        try:
            import flip_evaluator
            flip = f"{flip_evaluator.evaluate(ref.astype(np.float32), img.astype(np.float32), 'HDR')[1]:.3f}"
        except Exception:  # no flip-evaluator in this environment
            flip = "-"
        cache = st["cache"]
        label = {-1: "-1 (toward the camera)", 0: f"0 (default: {int(cache['sh_order'])})"}.get(order, str(order))
        rows.append((label, e, flip, st["time_s"], st["time"]["kernels"], st["time"]["lookup"],
                     cache["bytes_per_record"].get("indirect", 0), cache["records"].get("indirect", 0),
                     img.mean() / ref.mean()))
        print(f"sh_order {label}: relMSE {e:.3g}, {st['time_s']:.1f} s", file=sys.stderr)
    print(f"{name}, {a.width} px across box-filtered to {a.compare}, rc {a.spp} spp, reference Mitsuba 3 "
          f"{ref_spp} spp (noise {var_ref:.2g} subtracted)\n")
    print("| sh_order | relMSE | FLIP | time s | kernels s | lookup s | bytes/record | records | mean/ref |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r[0]} | {r[1]:.3g} | {r[2]} | {r[3]:.1f} | {r[4]:.1f} | {r[5]:.1f} | {r[6]:.0f} | {r[7]:.0f} | {r[8]:.4f} |")


if __name__ == "__main__":
    main()
