#!/usr/bin/env python3
"""rc's cache-error estimate (bias_estimate, render/cache_error.h), checked: for each scene, rc at
several seeds against accuracy-vs-time's pt reference. Per render the true relMSE (its reference's
own noise subtracted) is noise + the cache's error; the renders' spread across seeds is the part
that changes with the seed. Reports the mean bias_estimate against the true relMSE minus the spread
(the part every seed shares) and against the whole true relMSE, and the check's cost as a share of
the render's time.

With --pairs the renders run through the Python bindings (build/libvrc.so.0), which hand back the
check's images, and the table adds the error the seeds share as the pairs of different seeds read
it (render/cache_error.h, shared_cache_error), against true - spread.

    bench/cache_error.py [--size W] [--seeds N] [--reference-spp N] [--option K=V ...] [--pairs] [SCENE.json ...]
"""
import argparse
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import accuracy_vs_time as study  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenes", nargs="*")
    ap.add_argument("--size", type=int, default=32)
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--reference-spp", type=int, default=8192)
    ap.add_argument("--option", action="append", default=[], help="rc option K=V (repeatable)")
    ap.add_argument("--pairs", action="store_true", help="render through the bindings; add the pairs' shared error")
    ap.add_argument("--out", default=os.path.join(study.ROOT, "build", "cache-error"))
    ap.add_argument("--cache", default=os.path.join(study.ROOT, "build", "accuracy-references"))
    ap.add_argument("--vrc-render", default=os.path.join(study.ROOT, "build", "vrc-render"))
    a = ap.parse_args(argv)
    bench = os.path.join(study.ROOT, "bench", "scenes")
    a.scenes = a.scenes or study.DEFAULT_SCENES + sorted(os.path.join(bench, f) for f in os.listdir(bench)
                                                         if f.endswith(".json"))
    options = dict(kv.split("=", 1) for kv in a.option)
    os.makedirs(a.out, exist_ok=True)
    progress = study.Progress()
    vrc = study.Vrc(os.path.abspath(a.vrc_render), progress)
    rows = []
    if a.pairs:
        sys.path.insert(0, os.path.join(study.ROOT, "bindings", "python"))
        import vrc as vrcpy
        device = vrcpy.Device()
    for si, path in enumerate(a.scenes):
        scene, name, key, size = study.prepare_scene(path, a.size, os.path.join(a.out, "scenes"))
        ref = study.reference(vrc, scene, key, size, a, progress, f"[{si + 1}/{len(a.scenes)}] {name}", name)
        imgs, est, err, check_s, time_s = [], [], [], [], []
        checks = []
        for k in range(a.seeds):
            progress(f"{name} rc seed {k}")
            if a.pairs:
                sc = vrcpy.Scene(device)
                sc.load_file(scene)
                sc.commit()
                rr = vrcpy.Renderer(device, "rc", scene=sc, seed=1000 + k,
                                    **{key: (float(v) if "." in v or "e" in v else int(v)) for key, v in options.items()})
                rr.render()
                s = rr.stats()
                img = rr.image().astype(np.float64)
                checks.append({"side": [rr.image("cache_check.side1"), rr.image("cache_check.side2")],
                               "pixels": rr.image("cache_check.pixels")[..., 0] > 0,
                               "cached": float(s["cache"]["check"]["pixels_cached"])})
                imgs.append(img)
            else:
                r = vrc.render(scene, "rc", os.path.join(a.out, f"{name}-rc-{k}.exr"), seed=1000 + k, options=options)
                s = r["stats"]
                imgs.append(r["img"])
            est.append(float(s.get("bias_estimate", float("nan"))))
            err.append(float(s.get("bias_estimate_stderr", float("nan"))))
            check_s.append(float(s.get("time", {}).get("cache_check", 0.0)))
            time_s.append(float(s["time_s"]))
        imgs = np.array(imgs)
        true = np.array([study.relmse(im, ref["img"]) for im in imgs]) - ref["noise"]
        var = imgs.var(axis=0, ddof=1)  # one render's variance per pixel channel, across seeds
        spread = float(np.mean(var / (ref["img"] ** 2 + study.RELMSE_EPS)))
        shared = float(true.mean()) - spread
        pairs = pairs_se = float("nan")
        if checks:  # shared_cache_error's pairs, at the pixels every seed checked
            common = np.logical_and.reduce([c["pixels"] for c in checks])
            dbar = np.array([0.5 * (c["side"][0] + c["side"][1]) for c in checks])[:, common, :]
            kk = len(checks)
            mean = imgs.mean(axis=0)[common]
            q = ((dbar.sum(0) ** 2 - (dbar ** 2).sum(0)) / (kk * (kk - 1)) / (mean ** 2 + study.RELMSE_EPS)).mean(axis=1)
            share = np.mean([c["cached"] for c in checks]) / (imgs.shape[1] * imgs.shape[2])
            pairs, pairs_se = float(share * q.mean()), float(share * q.std(ddof=1) / np.sqrt(len(q)))
        rows.append({"scene": name, "true": float(true.mean()), "spread": spread, "shared": shared,
                     "pairs": pairs, "pairs_stderr": pairs_se,
                     "estimate": float(np.mean(est)), "estimate_stderr": float(np.sqrt(np.mean(np.square(err)) / len(err))),
                     "check_s": float(np.mean(check_s)), "time_s": float(np.mean(time_s))})
        progress.note(json.dumps(rows[-1]))
    lines = [f"{a.size} px across, rc options {options or 'default'}, {a.seeds} seeds, reference pt {a.reference_spp} spp.",
             "", "| scene | true relMSE | seed spread | true - spread | bias_estimate (± se) | estimate / (true - spread) | "
             "(spread + estimate) / true | pairs of seeds (± se) | check (s) | render (s) | check share |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ratio = f"{r['estimate'] / r['shared']:.2f}" if r["shared"] > 0 else "-"
        lines.append(f"| {r['scene']} | {r['true']:.2e} | {r['spread']:.2e} | {r['shared']:.2e} | {r['estimate']:.2e} ± "
                     f"{r['estimate_stderr']:.1e} | {ratio} | {(r['spread'] + r['estimate']) / r['true']:.2f} | "
                     f"{r['pairs']:.2e} ± {r['pairs_stderr']:.1e} | "
                     f"{r['check_s']:.3f} | {r['time_s']:.2f} | {100 * r['check_s'] / max(r['time_s'] - r['check_s'], 1e-9):.1f} % |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "report.md"), "w") as f:
        f.write(text)
    with open(os.path.join(a.out, "results.json"), "w") as f:
        json.dump(rows, f, indent=1)
    sys.stderr.write("\n")
    print(text)


if __name__ == "__main__":
    main()
