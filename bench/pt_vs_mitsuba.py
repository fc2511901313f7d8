#!/usr/bin/env python3
"""Throughput of vrc's reference path tracer `pt` against Mitsuba 3 `volpath` on the same scene.

Runs both in this one process tree, back to back, and prints samples/s of each and their ratio
(absolute numbers on a shared machine mean little; the ratio is the figure to quote):

    python3 bench/pt_vs_mitsuba.py [SCENE.json] [--spp N] [--vrc-render build/vrc-render]

Mitsuba runs llvm_ad_rgb (multi-threaded JIT) after a warm-up render, so compile time is excluded;
vrc's kernels are likewise warmed (compiled and cached) by a first short render.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def run_vrc(vrc_render, scene, spp, device):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "pt.exr")
        stats = os.path.join(tmp, "stats.json")
        cmd = [vrc_render, scene, "-o", out, "--spp", str(spp), "--stats", stats, "--quiet"]
        if device:
            cmd += ["--device", device]
        subprocess.run(cmd[:4] + ["--spp", "1", "--quiet"], check=True, capture_output=True)  # warm-up
        subprocess.run(cmd, check=True, capture_output=True)
        with open(stats) as f:
            return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?", default=os.path.join(ROOT, "tests", "scenes", "fog_point.json"))
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--vrc-render", default=os.path.join(ROOT, "build", "vrc-render"))
    ap.add_argument("--device", default="")
    args = ap.parse_args()

    vrc = run_vrc(args.vrc_render, args.scene, args.spp, args.device)
    sys.path.insert(0, HERE)
    from bench_mitsuba import measure  # noqa: E402  (imports mitsuba: keep it out of vrc's timing)
    mts = measure(args.scene, args.spp)
    ratio = vrc["samples_per_second"] / mts["mitsuba_samples_per_second"]
    print(json.dumps({
        "scene": os.path.relpath(args.scene, ROOT),
        "spp": args.spp,
        "vrc_pt_device": vrc["device"],
        "vrc_pt_samples_per_second": vrc["samples_per_second"],
        "mitsuba_variant": mts.get("variant", "llvm_ad_rgb"),
        "mitsuba_samples_per_second": mts["mitsuba_samples_per_second"],
        "ratio_pt_over_mitsuba": ratio,
    }, indent=2))


if __name__ == "__main__":
    main()
