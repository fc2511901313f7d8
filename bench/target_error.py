#!/usr/bin/env python3
"""Target error and time limit, checked: for each scene, integrator and target E, vrc-render
--target-error E (with --time-limit CAP as a backstop) and the estimate it reports against the true
relMSE (against bench/accuracy_vs_time.py's pt reference, its own noise subtracted); then
--time-limit S and the time the render took. Run it through bench/target-error; docs/accuracy.md,
"Target error and time limit".

    bench/target-error [--size W] [--targets 1e-2,3e-3,1e-3] [--integrators pt,rc,pm] [--cap S]
                       [--limits 2,5] [--reference-spp N] [--out DIR] [SCENE.json ...]
"""
import argparse
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import accuracy_vs_time as study  # noqa: E402  (its scenes, references, renders and relMSE)

PROG = "target-error"


def parse_args(argv):
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    ap.add_argument("scenes", nargs="*", help="scene files (default: accuracy-vs-time's: four test scenes and bench/scenes/*.json)")
    ap.add_argument("--size", type=int, default=32, help="pixels across (default 32)")
    ap.add_argument("--targets", default="1e-2,3e-3,1e-3", help="relMSE targets")
    ap.add_argument("--integrators", default="pt,rc,pm")
    ap.add_argument("--cap", type=float, default=60.0, help="--time-limit beside each target, seconds (default 60)")
    ap.add_argument("--limits", default="5,10,20", help="time limits to check, seconds")
    ap.add_argument("--limit-scenes", type=int, default=1, help="the first N scenes get the time limits (default 1)")
    ap.add_argument("--seeds", default="", help="render seeds, each a row (default: the renderer's; a bias hides at one seed)")
    ap.add_argument("--repeat-under", type=float, default=1.0,
                    help="renders faster than this many seconds are timed as the median of 5 (default 1)")
    ap.add_argument("--reference-spp", type=int, default=8192)
    ap.add_argument("--adaptive-ab", action="store_true",
                    help="pt twice per target, adaptive sampling on and off (alternating which goes first), and their times side by side")
    ap.add_argument("--out", default=os.path.join(study.ROOT, "build", "target-error"))
    ap.add_argument("--cache", default=None, help="reference cache (default: OUT/../accuracy-references)")
    ap.add_argument("--vrc-render", default=os.path.join(os.environ.get("VRC_BUILD_DIR", os.path.join(study.ROOT, "build")),
                                                         "vrc-render"))
    a = ap.parse_args(argv)
    bench = os.path.join(study.ROOT, "bench", "scenes")
    a.scenes = a.scenes or study.DEFAULT_SCENES + sorted(os.path.join(bench, f) for f in os.listdir(bench)
                                                         if f.endswith(".json"))
    a.targets = [float(x) for x in a.targets.split(",") if x]  # "": only the time limits
    a.integrators = a.integrators.split(",")
    a.limits = [float(x) for x in a.limits.split(",") if x]
    a.seeds = [int(x) for x in a.seeds.split(",") if x] or [None]
    if a.cache is None:
        a.cache = os.path.join(os.path.dirname(os.path.abspath(a.out)), "accuracy-references")
    return a


def auto_lines(rows):
    """auto's time against the fastest fixed integrator's per scene and target: among those that
    stopped at the target, and among those whose true relMSE met it (within 1.5 x E, the estimate's
    tolerance)."""
    autos = [r for r in rows if r["integrator"] == "auto"]
    if not autos:
        return []
    out = ["", "auto against the fastest fixed integrator (time ratio; ≤ 1.3 is issue 29's bound).", "",
           "| scene | target | auto (s) | fastest stopped at E | auto / it | fastest with true ≤ 1.5 E | auto / it |",
           "|---|---|---|---|---|---|---|"]
    for a in autos:
        fixed = [r for r in rows if r["scene"] == a["scene"] and r["target"] == a["target"]
                 and r.get("seed") == a.get("seed") and r["integrator"] != "auto"]
        stopped = [r for r in fixed if r["stop"] == "target_error"]
        met = [r for r in fixed if r["true"] <= 1.5 * a["target"]]
        cells = []
        for group in (stopped, met):
            if group:
                best = min(group, key=lambda r: r["time_s"])
                cells += [f"{best['integrator']} {best['time_s']:.2f}", f"{a['time_s'] / best['time_s']:.2f}"]
            else:
                cells += ["-", "-"]
        scene = a["scene"] if a.get("seed") is None else f"{a['scene']} (seed {a['seed']})"
        out.append(f"| {scene} | {a['target']:g} | {a['time_s']:.2f} | " + " | ".join(cells) + " |")
    return out


def adaptive_lines(rows):
    """pt's adaptive sampling on against off per scene and target (--adaptive-ab): time and true / estimate."""
    on = {(r["scene"], r["target"]): r for r in rows if r["integrator"] == "pt"}
    off = {(r["scene"], r["target"]): r for r in rows if r["integrator"] == "pt adaptive=0"}
    keys = [k for k in on if k in off]
    if not keys:
        return []
    ratio = lambda r: f"{r['true'] / r['estimate']:.2f}" if isinstance(r["estimate"], (int, float)) and r["estimate"] > 0 else "-"  # noqa: E731
    out = ["", "pt: adaptive sampling on against off (same run, alternating order).", "",
           "| scene | target | on (s) | off (s) | off / on | true / est on | true / est off | stop on | stop off |",
           "|---|---|---|---|---|---|---|---|---|"]
    for k in keys:
        a, b = on[k], off[k]
        out.append(f"| {k[0]} | {k[1]:g} | {a['time_s']:.2f} | {b['time_s']:.2f} | {b['time_s'] / a['time_s']:.2f} | "
                   f"{ratio(a)} | {ratio(b)} | {a['stop']} | {b['stop']} |")
    return out


def write_report(a, rows, limits):
    """results.json and report.md of the rows so far; returns the report's text."""
    with open(os.path.join(a.out, "results.json"), "w") as f:
        json.dump({"size": a.size, "reference_spp": a.reference_spp, "rows": rows, "limits": limits}, f, indent=1)
    lines = [f"{a.size} px across, reference pt {a.reference_spp} spp; relMSE true = against the reference, "
             "its own noise subtracted; time = the stats' elapsed_s (vrcRender's time: planner, auto's forecast and race included), "
             f"the median of 5 or more runs for renders under {a.repeat_under:g} s (until they add up to {2 * a.repeat_under:g} s, at most 41).", "",
             "| scene | integrator | target | seed | estimate | noise | bias | true | true / estimate | passes | spp | stop | time (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        est = r["estimate"]
        ratio = f"{r['true'] / est:.2f}" if isinstance(est, (int, float)) and est > 0 else "-"
        sci = lambda v: f"{v:.2e}" if isinstance(v, (int, float)) else "-"  # noqa: E731 (null: none reported)
        seed = "-" if r.get("seed") is None else r["seed"]
        lines.append(f"| {r['scene']} | {r['integrator']} | {r['target']:g} | {seed} | {sci(est)} | {sci(r.get('noise'))} | "
                     f"{sci(r.get('bias'))} | {r['true']:.2e} | {ratio} | "
                     f"{r['passes']} | {r['spp_total']:.0f} | {r['stop']} | {r['time_s']:.2f} |")
    lines += auto_lines(rows)
    lines += adaptive_lines(rows)
    if limits:
        lines += ["", "elapsed = vrcRender's time (planner included), what the limit bounds; process = the whole "
                  "vrc-render run (device, scene load, kernel build: not bounded).", "",
                  "| scene | integrator | time limit (s) | elapsed (s) | elapsed / limit | process (s) | passes | stop |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in limits:
            lines.append(f"| {r['scene']} | {r['integrator']} | {r['limit']:g} | {r['elapsed_s']:.3f} | "
                         f"{r['elapsed_s'] / r['limit']:.3f} | {r['wall_s']:.2f} | {r['passes']} | {r['stop']} |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "report.md"), "w") as f:
        f.write(text)
    return text


def main(argv=None):
    a = parse_args(argv)
    if not os.path.exists(a.vrc_render):
        study.die(f"{a.vrc_render} not found: build first or pass --vrc-render")
    os.makedirs(a.out, exist_ok=True)
    progress = study.Progress()
    vrc = study.Vrc(os.path.abspath(a.vrc_render), progress)
    rows, limits = [], []
    for si, path in enumerate(a.scenes):
        scene, name, key, size = study.prepare_scene(path, a.size, os.path.join(a.out, "scenes"))
        ref = study.reference(vrc, scene, key, size, a, progress, f"[{si + 1}/{len(a.scenes)}] {name}", name)
        runs = []  # (integrator, its label, extra options)
        for integrator in a.integrators:
            runs.append((integrator, integrator, {}))
            if integrator == "pt" and a.adaptive_ab:
                runs.append((integrator, "pt adaptive=0", {"adaptive": 0}))
        failed = set()
        for ti, (target, seed) in enumerate((t, sd) for t in a.targets for sd in a.seeds):
            order = runs
            if a.adaptive_ab and (si + ti) % 2:  # on first, then off first: the load's drift falls on both
                order = [r for r in runs if r[1] == "pt adaptive=0"] + [r for r in runs if r[1] != "pt adaptive=0"]
            for integrator, label, extra in order:
                if label in failed:
                    continue
                tag = "" if seed is None else f"-seed{seed}"
                progress(f"{name} {label} target {target:g}{tag}")
                out = os.path.join(a.out, f"{name}-{label.replace(' ', '-')}-{target:g}{tag}.exr")
                options = {"target_error": target, "time_limit": a.cap, **extra}
                try:
                    r = vrc.render(scene, integrator, out, seed=seed, options=options)
                except study.StudyError as e:
                    progress.note(f"{name} {label}: {e}")
                    failed.add(label)
                    continue
                s = r["stats"]
                elapsed = [float(s.get("elapsed_s", r["time_s"]))]
                # A render under a second is timed as the median of five (the same seed, the same
                # image): at 32 px pt's renders take 10-100 ms, where one run's time is mostly the
                # machine's load (on this shared 2-core machine 15-40 ms for one 17-spp render).
                # Shorter ones are run until the runs add up to twice that (at most 41 runs):
                # dense_block_floor's 0.02-0.3 s renders, timed five times, gave pt and auto (the
                # same passes, 192 spp) 1.34x apart, alternated five times each 0.26 and 0.23 s;
                # fog_box_floor's 0.02 s ones, eleven times, 1.31x apart, nine alternated runs
                # each gave medians 0.0224 and 0.0222 s.
                while elapsed[0] < a.repeat_under and (len(elapsed) < 5 or (sum(elapsed) < 2 * a.repeat_under
                                                                             and len(elapsed) < 41)):
                    again = vrc.render(scene, integrator, out, seed=seed, options=options)["stats"]
                    elapsed.append(float(again.get("elapsed_s", 0.0)))
                true = study.relmse(r["img"], ref["img"]) - ref["noise"]
                rows.append({"scene": name, "integrator": label, "target": target, "seed": seed,
                             "runs": len(elapsed),
                             "estimate": s.get("error_estimate"), "noise": s.get("noise_estimate"),
                             "bias": s.get("bias_estimate"), "true": true,
                             # elapsed_s: since vrcRender began, the planner's time and auto's
                             # forecast and race included (what the time limit bounds)
                             "time_s": sorted(elapsed)[len(elapsed) // 2],
                             "passes": s.get("passes"), "stop": s.get("stop_reason"),
                             "spp_total": s.get("spp_total")})
        if si < a.limit_scenes:
            for integrator in a.integrators:
                for limit in a.limits:
                    progress(f"{name} {integrator} time limit {limit:g} s")
                    out = os.path.join(a.out, f"{name}-{integrator}-limit{limit:g}.exr")
                    r = vrc.render(scene, integrator, out, options={"time_limit": limit})
                    s = r["stats"]
                    limits.append({"scene": name, "integrator": integrator, "limit": limit,
                                   "time_s": float(s["time_s"]), "elapsed_s": float(s["elapsed_s"]),
                                   "plan_s": r["plan_s"], "wall_s": r["wall_s"],
                                   "passes": s.get("passes"), "stop": s.get("stop_reason")})
        write_report(a, rows, limits)  # after each scene: a long run's partial results stay
    sys.stderr.write("\n")
    print(write_report(a, rows, limits))


if __name__ == "__main__":
    main()
