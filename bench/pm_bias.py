#!/usr/bin/env python3
"""pm's kernel-radius bias estimate checked (docs/photon-mapping.md, "Bias estimate"): per scene,
PASSES pm renders (seeds 1..PASSES) at SIZE px across; their mean image's relMSE against
bench/accuracy_vs_time.py's pt reference (its own noise subtracted) minus the passes' noise of the
mean is the true squared bias, beside the passes' mean bias_estimate; and each pass's noise from its
own halves (pm.noise_estimate, docs/photon-mapping.md "Noise from one pass's halves") beside the
passes' spread. Run with the bench Python (scripts/bench-venv.sh):

    "$(bash scripts/bench-venv.sh)" bench/pm_bias.py [--size 32] [--passes 8] [--option NAME=VALUE ...]
                                                      [SCENE.json ...]
"""
import argparse
import json
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import accuracy_vs_time as study  # noqa: E402  (its scenes, references and relMSE)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="pm-bias", description=__doc__.split("\n\n")[0])
    ap.add_argument("scenes", nargs="*", help="default: accuracy-vs-time's four test scenes and bench/scenes/*.json")
    ap.add_argument("--size", type=int, default=32)
    ap.add_argument("--passes", type=int, default=8)
    ap.add_argument("--option", action="append", default=[], help="pm option NAME=VALUE (repeatable)")
    ap.add_argument("--reference-spp", type=int, default=8192)
    ap.add_argument("--out", default=os.path.join(study.ROOT, "build", "pm-bias"))
    ap.add_argument("--vrc-render", default=os.path.join(os.environ.get("VRC_BUILD_DIR", os.path.join(study.ROOT, "build")),
                                                         "vrc-render"))
    a = ap.parse_args(argv)
    bench = os.path.join(study.ROOT, "bench", "scenes")
    scenes = a.scenes or study.DEFAULT_SCENES + sorted(os.path.join(bench, f) for f in os.listdir(bench)
                                                       if f.endswith(".json"))
    a.cache = os.path.join(os.path.dirname(os.path.abspath(a.out)), "accuracy-references")  # target_error.py's
    os.makedirs(a.out, exist_ok=True)
    progress = study.Progress()
    vrc = study.Vrc(os.path.abspath(a.vrc_render), progress)
    options = sum((["--option", o] for o in a.option), [])
    lines = [f"{a.size} px across, {a.passes} passes, pt reference {a.reference_spp} spp; relMSE units.", "",
             "| scene | noise, one pass | bias true | bias_estimate, mean | one pass's sd | reported stderr, mean | "
             "true / estimate | passes' mean: true / (noise/P + bias_estimate) | without it | "
             "noise from each pass's halves, mean | halves / noise |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for path in scenes:
        scene, name, key, size = study.prepare_scene(path, a.size, os.path.join(a.out, "scenes"))
        ref = study.reference(vrc, scene, key, size, a, progress, name, name)
        images, stats = [], []
        for k in range(a.passes):
            progress(f"{name} pm pass {k + 1}/{a.passes}")
            exr, js = os.path.join(a.out, f"{name}-{k}.exr"), os.path.join(a.out, f"{name}-{k}.json")
            subprocess.run([a.vrc_render, scene, "--integrator", "pm", "-o", exr, "--stats", js, "--quiet",
                            "--seed", str(k + 1)] + options, check=True)
            images.append(study.read_exr(exr))
            with open(js) as f:
                stats.append(json.load(f))
        images = np.array(images)
        w = 1.0 / (ref["img"] ** 2 + study.RELMSE_EPS)
        noise = float(np.mean(images.var(0, ddof=1) * w))  # one pass's, from the passes' spread
        true_mean = study.relmse(images.mean(0), ref["img"]) - ref["noise"]
        bias_true = true_mean - noise / a.passes
        est = np.array([s["bias_estimate"] for s in stats])
        stderr = np.array([s["bias_estimate_stderr"] for s in stats])
        ratio = f"{bias_true / est.mean():.2f}" if est.mean() > 0 else "-"
        halves = np.array([s["pm"]["noise_estimate"] for s in stats])
        lines.append(f"| {name} | {noise:.2e} | {bias_true:.2e} | {est.mean():.2e} | {est.std(ddof=1):.1e} | "
                     f"{stderr.mean():.1e} | {ratio} | {true_mean / (noise / a.passes + est.mean()):.2f} | "
                     f"{true_mean / (noise / a.passes):.2f} | {halves.mean():.2e} | {halves.mean() / noise:.2f} |")
    sys.stderr.write("\n")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "report.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
