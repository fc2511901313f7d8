#!/usr/bin/env python3
"""What accuracy costs in time: error-vs-time curves of rc, pt, pm and Mitsuba 3 on the bench scenes.

Run it through bench/accuracy-vs-time (which creates the Python environment); see docs/accuracy.md.

    bench/accuracy-vs-time [--quick] [--size W] [--out DIR] [--reference-spp N] [SCENE.json ...]

For each scene, at W pixels across (the height follows the scene's aspect):
  * a reference: vrc's `pt` at --reference-spp, rendered as two halves with their own seeds; the two
    halves give the reference's own relMSE (relMSE(A, B) / 4, as in tests/data/README.md), which is
    subtracted from every relMSE measured against it. Cached in --cache, keyed by the resized scene's
    text, the files it reads, and the reference settings;
  * sweeps, every render timed: `rc` over its knobs (one at a time from its defaults), `pt` over spp,
    `pm` over photons (when the build has it), Mitsuba 3 `volpath` over spp (in a worker process,
    llvm_ad_rgb when it works, else scalar_rgb; its JIT compilation and scene load excluded);
  * relMSE = mean over pixels and channels of (a - b)^2 / (b^2 + eps), eps = 0.01 (the repo's
    convention: lib/render/image_metrics.h, tests/data), minus the reference's own; FLIP
    (flip-evaluator, HDR) against the reference.
Writes DIR/report.md (tables), DIR/<scene>-error-vs-time.png, DIR/<scene>-equal-time.png,
DIR/all-scenes.png and DIR/results.json (every point). --report-only redraws them from results.json.
"""
import argparse
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
RELMSE_EPS = 1e-2
DEFAULT_SCENES = [os.path.join(ROOT, "tests", "scenes", n + ".json")
                  for n in ("fog_point", "spot_sphere", "camera_in_fog", "cornell_aniso")]
REFERENCE_SEEDS = (900001, 900002)
PROG = "accuracy-vs-time"


class StudyError(RuntimeError):
    pass


def die(msg):
    print(f"{PROG}: {msg}", file=sys.stderr)
    sys.exit(1)


# ------------------------------------------------------------------------------------------------
# progress line, images, metrics
# ------------------------------------------------------------------------------------------------

class Progress:
    """One status line on stderr: redrawn in place on a terminal, one line per update elsewhere."""

    def __init__(self):
        self.t0 = time.time()
        self.tty = sys.stderr.isatty()
        self.renders = 0

    def elapsed(self):
        s = int(time.time() - self.t0)
        return f"{s // 60}m{s % 60:02d}s"

    def __call__(self, text):
        line = f"{PROG} [{self.elapsed()}, {self.renders} renders] {text}"
        if self.tty:
            cols = shutil.get_terminal_size((120, 20)).columns
            sys.stderr.write("\r\033[K" + line[:cols - 1])
        else:
            sys.stderr.write(line + "\n")
        sys.stderr.flush()

    def note(self, text):
        """A line that stays (a skipped sweep, a failure)."""
        if self.tty:
            sys.stderr.write("\r\033[K")
        sys.stderr.write(f"{PROG}: {text}\n")
        sys.stderr.flush()


def read_exr(path):
    import OpenEXR
    with OpenEXR.File(path) as f:
        ch = f.channels()
        if "RGB" in ch:
            img = np.asarray(ch["RGB"].pixels, dtype=np.float64)
        else:
            img = np.stack([np.asarray(ch[c].pixels, dtype=np.float64) for c in "RGB"], axis=-1)
    return img[:, :, :3]


def write_exr(path, img):
    import OpenEXR
    header = {"compression": OpenEXR.PIZ_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {"RGB": np.ascontiguousarray(img, dtype=np.float32)}) as f:
        f.write(path)


def relmse(img, ref):
    return float(np.mean((img - ref) ** 2 / (ref ** 2 + RELMSE_EPS)))


def flip_hdr(img, ref):
    import flip_evaluator
    return float(flip_evaluator.evaluate(np.ascontiguousarray(ref, dtype=np.float32),
                                         np.ascontiguousarray(img, dtype=np.float32), "HDR")[1])


def srgb(img, exposure):
    x = np.clip(img * exposure, 0, 1)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


# ------------------------------------------------------------------------------------------------
# scenes
# ------------------------------------------------------------------------------------------------

def prepare_scene(path, width, workdir):
    """Copy of the scene at `width` pixels across, relative file paths made absolute. Returns
    (path of the copy, name, key text: the copy and the content of every file it reads)."""
    try:
        with open(path) as f:
            scene = json.load(f)
    except (OSError, ValueError) as e:
        raise StudyError(f"{path}: cannot read the scene: {e}")
    cam = scene.get("camera", {})
    w0, h0 = cam.get("width", 64), cam.get("height", 64)
    cam["width"], cam["height"] = int(width), max(1, int(round(h0 * width / w0)))
    scene["camera"] = cam
    base = os.path.dirname(os.path.abspath(path))
    files = []

    def absolutize(node):
        if isinstance(node, dict):
            for k, v in node.items():
                if k == "file" and isinstance(v, str):
                    node[k] = v if os.path.isabs(v) else os.path.join(base, v)
                    files.append(node[k])
                else:
                    absolutize(v)
        elif isinstance(node, list):
            for v in node:
                absolutize(v)
    absolutize(scene)
    name = os.path.splitext(os.path.basename(path))[0]
    text = json.dumps(scene, sort_keys=True)
    key = hashlib.sha256(text.encode())
    for p in files:
        try:
            with open(p, "rb") as f:
                key.update(f.read())
        except OSError as e:
            raise StudyError(f"{path}: cannot read '{p}': {e}")
    os.makedirs(workdir, exist_ok=True)
    out = os.path.join(workdir, f"{name}.json")
    with open(out, "w") as f:
        f.write(text)
    return out, name, key.hexdigest(), (cam["width"], cam["height"])


# ------------------------------------------------------------------------------------------------
# vrc renders
# ------------------------------------------------------------------------------------------------

class Vrc:
    def __init__(self, exe, progress):
        self.exe = exe
        self.progress = progress

    def render(self, scene, integrator, out_exr, spp=None, seed=None, options=None):
        """Renders; returns {time_s (from --stats: the integrator's time_s plus the planner's plan.time_s),
        plan_s, wall_s (the whole process), stats, img}."""
        stats_path = out_exr[:-4] + ".stats.json"
        cmd = [self.exe, scene, "--integrator", integrator, "-o", out_exr, "--stats", stats_path, "--quiet"]
        if spp is not None:
            cmd += ["--spp", str(int(spp))]
        if seed is not None:
            cmd += ["--seed", str(int(seed))]
        for k, v in (options or {}).items():
            cmd += ["--option", f"{k}={v}"]
        t0 = time.perf_counter()
        run = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        self.progress.renders += 1
        if run.returncode != 0:
            last = (run.stderr.strip().splitlines() or ["(no message)"])[-1]
            raise StudyError(f"vrc-render {integrator} failed ({run.returncode}): {last}")
        with open(stats_path) as f:
            stats = json.load(f)
        # The integrator's time plus the effects planner's (its pilot runs before it, in vrcRender).
        plan = stats.get("plan") if isinstance(stats.get("plan"), dict) else {}
        t = float(stats.get("time_s", wall)) + float(plan.get("time_s", 0.0))
        return {"time_s": t, "plan_s": float(plan.get("time_s", 0.0)), "wall_s": wall, "stats": stats,
                "img": read_exr(out_exr)}

    def supports(self, integrator, options, workdir):
        """Whether this build renders `integrator` (a 16x16 scene); (ok, message)."""
        tiny, _, _, _ = prepare_scene(os.path.join(ROOT, "tests", "scenes", "cli_tiny.json"), 16, workdir)
        try:
            self.render(tiny, integrator, os.path.join(workdir, f"probe-{integrator}.exr"), spp=1, options=options)
            return True, ""
        except StudyError as e:
            return False, str(e)


def reference(vrc, scene, key, size, args, progress, tag, label):
    """pt reference in two halves, cached on disk; returns {img, noise (its own relMSE), ...}."""
    settings = {"integrator": "pt", "spp": args.reference_spp, "seeds": list(REFERENCE_SEEDS),
                "size": list(size), "halves": 2}
    digest = hashlib.sha256((key + json.dumps(settings, sort_keys=True)).encode()).hexdigest()[:16]
    d = os.path.join(args.cache, f"{label}-{size[0]}x{size[1]}-{digest}")
    meta_path, img_path = os.path.join(d, "reference.json"), os.path.join(d, "reference.npy")
    if os.path.exists(meta_path) and os.path.exists(img_path):
        with open(meta_path) as f:
            meta = json.load(f)
        meta["img"] = np.load(img_path)
        meta["cached"] = True
        return meta
    os.makedirs(d, exist_ok=True)
    half, t = [], 0.0
    for k, seed in enumerate(REFERENCE_SEEDS):
        progress(f"{tag} reference pt {args.reference_spp} spp, half {k + 1}/2")
        r = vrc.render(scene, "pt", os.path.join(d, f"half{k}.exr"), spp=args.reference_spp // 2, seed=seed)
        half.append(r["img"])
        t += r["time_s"]
    img = 0.5 * (half[0] + half[1])
    meta = {"spp": args.reference_spp, "time_s": t, "seeds": list(REFERENCE_SEEDS), "size": list(size),
            "noise": float(np.mean((half[0] - half[1]) ** 2 / (img ** 2 + RELMSE_EPS))) / 4,
            "mean_rgb": [float(x) for x in img.reshape(-1, 3).mean(0)], "dir": d}
    np.save(img_path, img)
    write_exr(os.path.join(d, "reference.exr"), img)
    with open(meta_path, "w") as f:
        json.dump(meta, f, indent=1)
    meta["img"] = img
    meta["cached"] = False
    return meta


# ------------------------------------------------------------------------------------------------
# sweeps
# ------------------------------------------------------------------------------------------------

RECORD_SAMPLE_OPTIONS = ("record_samples_ms", "record_samples_surfaces", "record_samples_irradiance")


def rc_families(defaults, quick):
    """The rc configurations, as {family: [(value label, options)]}; one knob at a time from the
    defaults (`defaults`: the option values rc reports in its stats)."""
    def scaled_samples(f):
        return {k: max(1, int(round(defaults[k] * f))) for k in RECORD_SAMPLE_OPTIONS}
    fam = {}
    fam["spp"] = [(str(s), {"spp": s}) for s in ((1, 2, 4) if quick else (1, 2, 4, 8))]
    fam["record samples"] = [(f"x{f:g}", scaled_samples(f)) for f in ((0.25, 1) if quick else (0.25, 0.5, 1, 2))]
    if not quick:
        # tolerance and metric act on the cached single scattering from lights only, which rc
        # evaluates directly by default (direct_lights > 0): cache it (direct_lights = 0) to see them.
        for metric in (2, 1):
            fam[f"tolerance, metric {metric}, ss_lights cached"] = [
                (f"{tol:g}", {"direct_lights": 0, "metric": metric, "tolerance": tol})
                for tol in ((0.2, 0.05, 0.02) if metric == 2 else (0.05,))]
        fam["radius_scale"] = [(f"{defaults['radius_scale'] * f:g}", {"radius_scale": defaults["radius_scale"] * f})
                               for f in (0.5, 1, 2)]
        fam["surface_radius_scale"] = [(f"{defaults['surface_radius_scale'] * f:g}",
                                        {"surface_radius_scale": defaults["surface_radius_scale"] * f})
                                       for f in (0.5, 1, 2)]
    for k in fam:
        fam[k] = [(lab, {o: v for o, v in opts.items() if o == "spp" or v != defaults.get(o)}) for lab, opts in fam[k]]
    return fam


def score(point, ref):
    img = point.pop("img")
    raw = relmse(img, ref["img"])
    point["relmse_raw"] = raw
    point["relmse"] = raw - ref["noise"]
    try:
        point["flip"] = flip_hdr(img, ref["img"])
    except Exception as e:  # noqa: BLE001 (FLIP is a second opinion; the study goes on without it)
        point["flip"] = None
        point["flip_error"] = str(e)
    return img


def doubling(start, limit):
    v = start
    while v <= limit:
        yield v
        v *= 2


def sweep_unbiased(run_one, values, stop_relmse, cap_s, progress, what):
    """Renders values in order until the error drops below stop_relmse or a render takes cap_s."""
    pts = []
    for v in values:
        progress(f"{what} {v}")
        p = run_one(v)
        if p is None:
            break
        pts.append(p)
        if p["relmse"] < stop_relmse or p["time_s"] > cap_s:
            break
    return pts


def mitsuba_points(args, scene_json, ref, ref_path, stop_relmse, cap_s, out_dir, progress, tag):
    """Mitsuba 3 sweep in a worker process; falls back from llvm_ad_rgb to scalar_rgb when llvm fails."""
    variants = [args.mitsuba_variant] if args.mitsuba_variant != "auto" else ["llvm_ad_rgb", "scalar_rgb"]
    notes = []
    for variant in variants:
        cmd = [sys.executable, os.path.abspath(__file__), "--mitsuba-worker", "--scene", scene_json,
               "--reference-npy", ref_path, "--noise", repr(ref["noise"]), "--stop-relmse", repr(stop_relmse),
               "--cap-s", repr(cap_s), "--max-spp", str(args.reference_spp // 2), "--variant", variant,
               "--out", out_dir]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        pts, info = [], {}
        for line in proc.stdout:
            try:
                msg = json.loads(line)
            except ValueError:
                continue
            if "info" in msg:
                info = msg["info"]
                progress(f"{tag} Mitsuba {variant} (scene load {info['load_s']:.2f} s, JIT warm-up {info['warmup_s']:.2f} s)")
            else:
                progress.renders += 1
                pts.append(msg)
                progress(f"{tag} Mitsuba {variant} {msg['spp']} spp: {msg['time_s']:.2f} s")
        err = proc.stderr.read()
        proc.wait()
        if proc.returncode == 0 and pts:
            for p in pts:
                p.update(method="mitsuba", family="spp", value=str(p["spp"]), variant=variant)
            return pts, dict(info, variant=variant), notes
        last = (err.strip().splitlines() or ["(no message)"])[-1]
        notes.append(f"Mitsuba {variant} failed ({proc.returncode}): {last}")
        progress.note(f"{tag} {notes[-1]}")
    return [], {}, notes


def mitsuba_render_timed(mi, dr, sc, spp, seed, passes, llvm):
    """The average of `passes` mi.render calls of spp // passes samples (seeds seed, seed + 1, ...) as
    float64 (H, W, 3), the wall time and the time drjit spent compiling kernels for it (llvm variants
    with JitFlag.KernelHistory set; 0 otherwise)."""
    w, h = sc.sensors()[0].film().crop_size()
    if llvm:
        dr.kernel_history_clear()
    t = time.perf_counter()
    acc = np.zeros((h, w, 3))
    for k in range(passes):
        img = mi.render(sc, seed=seed + k, spp=spp // passes)
        dr.eval(img)
        dr.sync_thread()
        acc += np.array(img, dtype=np.float64)[:, :, :3]
    t = time.perf_counter() - t
    jit = 0.0
    if llvm:
        jit = sum(k.get("codegen_time", 0) + k.get("backend_time", 0) for k in dr.kernel_history()) / 1000
    return acc / passes, t, jit


def mitsuba_worker(a):
    """--mitsuba-worker: loads the scene, renders once untimed (JIT), then 1, 2, 4, ... spp, each
    timed with wall clock minus the JIT compile time drjit reports for it; one JSON line each."""
    sys.path.insert(0, os.path.join(ROOT, "scripts"))
    import mitsuba_scene as ms
    mi = ms.setup_mitsuba(a.variant)
    import drjit as dr
    llvm = a.variant.startswith("llvm")
    if llvm:
        dr.set_flag(dr.JitFlag.KernelHistory, True)
    ref = np.load(a.reference_npy)
    t0 = time.perf_counter()
    sc, parsed = ms.load_mitsuba_scene(a.scene, spp=1)
    load_s = time.perf_counter() - t0
    w, h = parsed["camera"]["width"], parsed["camera"]["height"]

    def render(spp, seed):
        return mitsuba_render_timed(mi, dr, sc, spp, seed, ms.default_pass_count(w, h, spp), llvm)

    _, warm, _ = render(1, 77777)
    print(json.dumps({"info": {"load_s": load_s, "warmup_s": warm, "mitsuba_version": mi.__version__,
                               "threads": os.cpu_count()}}), flush=True)
    spp, seed = 1, 1
    while spp <= a.max_spp:
        img, t, jit = render(spp, seed)
        seed += spp
        out = os.path.join(a.out, f"mitsuba-spp{spp}.exr")
        write_exr(out, img)
        raw = relmse(img, ref)
        p = {"spp": spp, "time_s": max(t - jit, 1e-6), "wall_s": t, "jit_s": jit, "relmse_raw": raw,
             "relmse": raw - a.noise, "exr": out}
        print(json.dumps(p), flush=True)
        if p["relmse"] < a.stop_relmse or p["time_s"] > a.cap_s:
            break
        spp *= 2
    return 0


# ------------------------------------------------------------------------------------------------
# the study
# ------------------------------------------------------------------------------------------------

def study_scene(vrc, scene_path, args, progress, pm_ok, k, n, previous=None):
    work = os.path.join(args.out, "scenes")
    scene, label, key, size = prepare_scene(scene_path, args.size, work)
    tag = f"[{k}/{n} {label}]"
    rdir = os.path.join(args.out, "renders", label)
    os.makedirs(rdir, exist_ok=True)
    ref = reference(vrc, scene, key, size, args, progress, tag, label)
    res = {"scene": label, "scene_file": os.path.relpath(scene_path, ROOT) if scene_path.startswith(ROOT) else scene_path,
           "size": list(size), "notes": [],
           "reference": {k2: v for k2, v in ref.items() if k2 != "img"}, "points": []}
    if ref["noise"] <= 0 or not math.isfinite(ref["noise"]):
        res["notes"].append("the reference's halves are identical: its own error cannot be estimated")
    points, seed = res["points"], [1]

    def vrc_point(method, family, value, integrator, **kw):
        fname = f"{method}-{family}-{value}".replace(" ", "_").replace(",", "").replace("&", "and").replace("/", "_")
        exr = os.path.join(rdir, fname + ".exr")
        seed[0] += 1
        try:
            r = vrc.render(scene, integrator, exr, seed=seed[0], **kw)
        except StudyError as e:
            progress.note(f"{tag} {method} {family}={value}: {e}")
            res["notes"].append(f"{method} {family} = {value}: {e}")
            return None
        p = {"method": method, "family": family, "value": str(value), "time_s": r["time_s"], "wall_s": r["wall_s"],
             "plan_s": r["plan_s"], "exr": exr, "img": r["img"]}
        st = r["stats"]
        if method == "rc":
            p["rc_time"] = st.get("time", {})
            p["records"] = st.get("cache", {}).get("records", {})
        if method == "pm":
            p["pm_stats"] = {k2: v for k2, v in st.items() if k2 not in ("output", "device", "platform")}
        score(p, ref)
        points.append(p)
        return p

    # Warm-up (kernel builds or cache loads), untimed.
    progress(f"{tag} warm-up")
    for integ, opts in (("pt", {}), ("rc", {"record_samples_ms": 4, "record_samples_surfaces": 4,
                                           "record_samples_irradiance": 4})):
        try:
            vrc.render(scene, integ, os.path.join(rdir, f"warmup-{integ}.exr"), spp=1, options=opts)
        except StudyError as e:
            raise StudyError(f"{label}: {e}")

    # rc: its defaults, then each knob (or, without rc in --methods, its points from the last run).
    if "rc" not in args.methods:
        kept = [p for p in (previous or {}).get("points", []) if p["method"] == "rc"]
        d = next((p for p in kept if p.get("default")), None)
        if d is None:
            raise StudyError(f"{label}: --methods without rc needs rc's points in {args.out}/results.json")
        points += kept
        res["notes"] += [n_ for n_ in previous.get("notes", []) if n_.startswith("rc ")]
    else:
        progress(f"{tag} rc defaults")
        d = vrc_point("rc", "defaults", "defaults", "rc")
        if d is None:
            raise StudyError(f"{label}: rc fails at its defaults")
        d["default"] = True
        defaults = {k2: d_v for k2, d_v in vrc_last_stats(d).items()}
        rc_cap = args.rc_cap_factor * d["time_s"]
        rc_budget, rc_spent, skipped = args.rc_budget_factor * d["time_s"], 0.0, []
        for fam, configs in rc_families(defaults, args.quick).items():
            for j, (lab, opts) in enumerate(configs):
                opts = dict(opts)
                if not opts or opts == {"spp": int(defaults["spp"])}:
                    points.append(dict(d, family=fam, value=lab, default=True))
                    continue
                if rc_spent > rc_budget:
                    skipped.append(f"{fam} = {lab}")
                    continue
                progress(f"{tag} rc {fam} = {lab}")
                spp = opts.pop("spp", None)
                p = vrc_point("rc", fam, lab, "rc", spp=spp, options=opts)
                if p is None:
                    continue
                rc_spent += p["time_s"]
                if p["time_s"] > rc_cap:
                    skipped += [f"{fam} = {lab2}" for lab2, _ in configs[j + 1:]]
                    break
        if skipped:
            res["notes"].append(f"rc settings not run (over the time budget of {args.rc_budget_factor:g} x rc's default "
                                f"time, or past {args.rc_cap_factor:g} x it in a knob's sweep): " + "; ".join(skipped))
    rc_pts = [p for p in points if p["method"] == "rc"]
    best_rc = min(p["relmse"] for p in rc_pts)
    stop = args.stop_factor * max(best_rc, 0.5 * ref["noise"])
    cap = min(args.max_point_s, max(args.min_cap_s, args.cap_factor * d["time_s"]))
    res["sweep_stop"] = {"relmse": stop, "cap_s": cap}

    for m in ("pt", "pm", "mitsuba"):
        if m not in args.methods and previous:
            points += [p for p in previous.get("points", []) if p["method"] == m]
            for k2 in (("mitsuba", "mitsuba_check") if m == "mitsuba" else ()):
                if k2 in previous:
                    res[k2] = previous[k2]
    if "pt" in args.methods:
        sweep_unbiased(lambda s: vrc_point("pt", "spp", s, "pt", spp=s), doubling(1, args.reference_spp // 2),
                       stop, cap, lambda s: progress(f"{tag} {s}"), "pt spp")
    if "pm" in args.methods and pm_ok[0]:
        sweep_unbiased(lambda n_: vrc_point("pm", "photons", n_, "pm", options={"photons": n_}),
                       doubling(args.pm_start, 1 << 30), stop, cap, lambda s: progress(f"{tag} {s}"), "pm photons")
    elif "pm" in args.methods:
        res["notes"].append(f"pm not run: {pm_ok[1]}")
    if "mitsuba" in args.methods:
        ref_path = os.path.join(rdir, "reference.npy")
        np.save(ref_path, ref["img"])
        mp, info, notes = mitsuba_points(args, scene, ref, ref_path, stop, cap, rdir, progress, tag)
        res["notes"] += notes
        res["mitsuba"] = info
        for p in mp:
            img = read_exr(p["exr"])
            try:
                p["flip"] = flip_hdr(img, ref["img"])
            except Exception:  # noqa: BLE001
                p["flip"] = None
            points.append(p)
        if mp:
            img = read_exr(mp[-1]["exr"])
            res["mitsuba_check"] = {"spp": mp[-1]["spp"], "relmse_vs_reference": mp[-1]["relmse"],
                                    "mean_ratio_pt_reference_over_mitsuba":
                                        [float(a / b) if b > 0 else None for a, b in
                                         zip(ref["img"].reshape(-1, 3).mean(0), img.reshape(-1, 3).mean(0))]}
    mts_ref = os.path.join(ROOT, "tests", "data", label + ".exr")
    if os.path.exists(mts_ref):
        m = read_exr(mts_ref)
        if m.shape == ref["img"].shape:
            res["committed_mitsuba_reference"] = {"relmse_pt_reference_vs_it": relmse(ref["img"], m),
                                                  "mean_ratio": [float(a / b) for a, b in zip(
                                                      ref["img"].reshape(-1, 3).mean(0), m.reshape(-1, 3).mean(0))]}
    return res


def vrc_last_stats(point):
    """rc's option values at its defaults, from its stats file."""
    with open(point["exr"][:-4] + ".stats.json") as f:
        st = json.load(f)
    return {k: v for k, v in st.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}


# ------------------------------------------------------------------------------------------------
# analysis: equal-error times, tables, plots
# ------------------------------------------------------------------------------------------------

UNBIASED = {"pt", "mitsuba"}
# Mitsuba's mean off the reference's by more than this: its curve levels off at that bias.
MITSUBA_BIAS_FLAG = 0.02


def curve(points, method):
    """(time, relMSE) of a method's points on its lower envelope: sorted by time, keeping only points
    better than every faster one (for rc, the best setting found at each time)."""
    pts = sorted((p["time_s"], p["relmse"]) for p in points if p["method"] == method and p["relmse"] > 0)
    env = []
    for t, e in pts:
        if not env or e < env[-1][1]:
            env.append((t, e))
    return env


def time_at(env, target, unbiased):
    """Time at which the envelope reaches relMSE `target`, interpolated in log-log; (time, how):
    how is '' (interpolated), 'extrapolated' (along relMSE ~ 1/time from the nearest end: unbiased
    methods only) or 'not reached'."""
    if not env:
        return None, "no points"
    if target >= env[0][1]:
        t0, e0 = env[0]
        if target == e0:
            return t0, ""
        return (t0 * e0 / target, "extrapolated") if unbiased else (t0, "first point already below")
    for (t0, e0), (t1, e1) in zip(env, env[1:]):
        if e0 >= target >= e1:
            f = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0))), ""
    t1, e1 = env[-1]
    return (t1 * e1 / target, "extrapolated") if unbiased else (t1, "not reached")


def fmt_t(t, how):
    if t is None:
        return f"– ({how})" if how else "–"
    if how == "not reached":
        return f"> {t:.3g} (n)"
    s = f"{t:.3g}"
    return s + (" (e)" if how == "extrapolated" else " (≤)" if how.startswith("first") else "")


def fmt_ratio(t, how, t_rc):
    if t is None or not t_rc:
        return "–"
    r = t / t_rc
    if how == "not reached":
        return f"**> {r:.2g}×** (n)"
    mark = " (e)" if how == "extrapolated" else " (≤)" if how.startswith("first") else ""
    return f"**{r:.2g}×**{mark}"


def equal_error_rows(res, target_of):
    rows = []
    for r in res:
        pts = r["points"]
        rc_env = curve(pts, "rc")
        target, t_rc, what = target_of(r)
        if target is None:
            continue
        cols = {"scene": r["scene"], "target": target, "rc": (t_rc, ""), "what": what}
        for m in ("pt", "pm", "mitsuba"):
            cols[m] = time_at(curve(pts, m), target, m in UNBIASED)
            if cols[m][1] == "not reached":  # the bound: the slowest render of the sweep
                cols[m] = (max(p["time_s"] for p in pts if p["method"] == m), "not reached")
        mc = r.get("mitsuba_check", {}).get("mean_ratio_pt_reference_over_mitsuba") or []
        cols["mitsuba_bias"] = max([abs(x - 1) for x in mc if x] or [0])
        rows.append(cols)
    return rows


def table_md(rows, have_pm, have_mts):
    head = ["scene", "relMSE", "rc s", "pt s"] + (["pm s"] if have_pm else []) + (["Mitsuba s"] if have_mts else []) + \
        ["pt / rc"] + (["pm / rc"] if have_pm else []) + (["Mitsuba / rc"] if have_mts else [])
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in rows:
        t_rc = c["rc"][0]
        cells = [c["scene"], f"{c['target']:.2g}", f"{t_rc:.3g}", fmt_t(*c["pt"])]
        if have_pm:
            cells.append(fmt_t(*c["pm"]))
        biased = " (b)" if c["mitsuba_bias"] > MITSUBA_BIAS_FLAG else ""
        if have_mts:
            cells.append(fmt_t(*c["mitsuba"]) + biased)
        cells.append(fmt_ratio(*c["pt"], t_rc))
        if have_pm:
            cells.append(fmt_ratio(*c["pm"], t_rc))
        if have_mts:
            cells.append(fmt_ratio(*c["mitsuba"], t_rc) + biased)
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def target_rc_default(r):
    d = next((p for p in r["points"] if p["method"] == "rc" and p.get("default")), None)
    return (d["relmse"], d["time_s"], "rc defaults") if d and d["relmse"] > 0 else (None, None, "")


def target_rc_best(r):
    env = curve(r["points"], "rc")
    if not env:
        return None, None, ""
    t, e = env[-1]
    p = next(p for p in r["points"] if p["method"] == "rc" and p["time_s"] == t and p["relmse"] == e)
    return e, t, f"rc {p['family']} = {p['value']}"


COLOURS = {"pt": "tab:blue", "mitsuba": "tab:green", "pm": "tab:purple"}
RC_STYLES = ["o", "s", "^", "v", "D", "P", "X", "<", ">"]


def plot_scene(ax, r, metric="relmse", legend=True, small=False):
    import matplotlib
    pts = r["points"]
    ms_ = 3 if small else 5
    for m, lab in (("pt", "pt (spp)"), ("pm", "pm (photons)"), ("mitsuba", "Mitsuba 3 volpath (spp)")):
        mp = sorted((p for p in pts if p["method"] == m and p.get(metric) and p[metric] > 0), key=lambda p: p["time_s"])
        if mp:
            ax.plot([p["time_s"] for p in mp], [p[metric] for p in mp], "-o", color=COLOURS[m], ms=ms_, lw=1.4, label=lab)
            if not small:
                for p in (mp[0], mp[-1]):
                    ax.annotate(p["value"], (p["time_s"], p[metric]), fontsize=6, color=COLOURS[m],
                                xytext=(3, 3), textcoords="offset points")
    fams = []
    for p in pts:
        if p["method"] == "rc" and p["family"] != "defaults" and p["family"] not in fams:
            fams.append(p["family"])
    if small:
        rp = [p for p in pts if p["method"] == "rc" and p.get(metric) and p[metric] > 0]
        ax.plot([p["time_s"] for p in rp], [p[metric] for p in rp], "o", color="tab:orange", ms=2.5, alpha=0.7,
                label="rc: one knob changed")
    else:
        cmap = matplotlib.colormaps["autumn"]
        for i, fam in enumerate(fams):
            fp = sorted((p for p in pts if p["method"] == "rc" and p["family"] == fam and p.get(metric)
                         and p[metric] > 0), key=lambda p: p["time_s"])
            if not fp:
                continue
            col = cmap(i / max(1, len(fams) - 1) * 0.85)
            ax.plot([p["time_s"] for p in fp], [p[metric] for p in fp], "-", marker=RC_STYLES[i % len(RC_STYLES)],
                    color=col, ms=ms_ - 1, lw=1.0, label=f"rc: {fam}")
    env = sorted((p["time_s"], p[metric]) for p in pts if p["method"] == "rc" and p.get(metric) and p[metric] > 0)
    front = []
    for t, e in env:
        if not front or e < front[-1][1]:
            front.append((t, e))
    if len(front) > 1:
        ax.plot([t for t, _ in front], [e for _, e in front], "-", color="tab:red", lw=3 if not small else 2,
                alpha=0.45, label="rc: best setting at each time")
    d = next((p for p in pts if p["method"] == "rc" and p.get("default") and p.get(metric)), None)
    if d:
        ax.plot([d["time_s"]], [d[metric]], "*", color="k", ms=ms_ + 6, label="rc defaults", zorder=5)
    if metric == "relmse" and r["reference"].get("noise", 0) > 0:
        ax.axhline(r["reference"]["noise"], color="0.6", ls=":", lw=1, label="reference's own relMSE (subtracted)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.25)
    ax.set_title(r["scene"], fontsize=9 if small else 11)
    if legend:
        ax.legend(fontsize=6 if small else 7, loc="best")


def plots(res, out, dpi):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    for r in res:
        fig, axs = plt.subplots(1, 2, figsize=(11, 4.6))
        plot_scene(axs[0], r, "relmse")
        axs[0].set_xlabel("render time (s)")
        axs[0].set_ylabel(f"relMSE (eps {RELMSE_EPS:g}), reference noise subtracted")
        plot_scene(axs[1], r, "flip", legend=False)
        axs[1].set_xlabel("render time (s)")
        axs[1].set_ylabel("FLIP (HDR), mean")
        fig.suptitle(f"{r['scene']}, {r['size'][0]}x{r['size'][1]}: error against time", fontsize=11)
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"{r['scene']}-error-vs-time.png"), dpi=dpi)
        plt.close(fig)
    n = len(res)
    if n:
        cols = min(4, n)
        rows = (n + cols - 1) // cols
        fig, axs = plt.subplots(rows, cols, figsize=(3.3 * cols, 2.9 * rows + 0.6), squeeze=False)
        for i, r in enumerate(res):
            ax = axs[i // cols][i % cols]
            plot_scene(ax, r, "relmse", legend=False, small=True)
            ax.tick_params(labelsize=6)
        handles, labels = [], []
        for ax in axs.flat:
            for h_, l_ in zip(*ax.get_legend_handles_labels()):
                if l_ not in labels:
                    handles.append(h_)
                    labels.append(l_)
        for j in range(n, rows * cols):
            axs[j // cols][j % cols].axis("off")
        for ax in axs.flat:
            ax.set_xlabel("render time (s)", fontsize=7)
        axs[0][0].set_ylabel("relMSE", fontsize=7)
        if n < rows * cols:
            axs[-1][-1].legend(handles, labels, loc="center", fontsize=7, frameon=False)
            fig.tight_layout()
        else:
            fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=7, frameon=False)
            fig.tight_layout(rect=(0, 0.12 / rows + 0.03, 1, 1))
        fig.savefig(os.path.join(out, "all-scenes.png"), dpi=dpi)
        plt.close(fig)


def equal_time_points(r):
    d = next((p for p in r["points"] if p["method"] == "rc" and p.get("default")), None)
    if d is None:
        return None, []
    t = d["time_s"]
    sel = [("rc defaults", d)]
    for m, lab in (("pt", "pt"), ("pm", "pm"), ("mitsuba", "Mitsuba")):
        mp = [p for p in r["points"] if p["method"] == m]
        if mp:
            p = min(mp, key=lambda p: abs(math.log(p["time_s"] / t)))
            unit = "photons" if m == "pm" else "spp"
            sel.append((f"{lab} {p['value']} {unit}", p))
    return t, sel


def crops(res, out, dpi):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    for r in res:
        t, sel = equal_time_points(r)
        if not sel:
            continue
        ref = np.load(os.path.join(r["reference"]["dir"], "reference.npy"))
        exposure = 1.0 / max(1e-6, float(np.percentile(ref, 99)))
        h, w = ref.shape[:2]
        # The crop: the quarter-area window around the reference's brightest-gradient region would
        # favour nobody in particular; the centre is simpler and as neutral.
        y0, x0 = h // 4, w // 4
        tiles = [("reference (pt %d spp)" % r["reference"]["spp"], ref)]
        for lab, p in sel:
            tiles.append((f"{lab}\n{p['time_s']:.2g} s, relMSE {p['relmse']:.2g}", read_exr(p["exr"])))
        fig, axs = plt.subplots(2, len(tiles), figsize=(2.0 * len(tiles), 4.3))
        for i, (lab, img) in enumerate(tiles):
            axs[0][i].imshow(srgb(img, exposure), interpolation="nearest")
            axs[0][i].set_title(lab, fontsize=7)
            axs[1][i].imshow(srgb(img[y0:y0 + h // 2, x0:x0 + w // 2], exposure), interpolation="nearest")
            for a in (axs[0][i], axs[1][i]):
                a.set_xticks([])
                a.set_yticks([])
        axs[1][0].set_ylabel("centre crop", fontsize=7)
        fig.suptitle(f"{r['scene']}: equal time (rc's {t:.2g} s; the nearest point of each sweep)", fontsize=9)
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"{r['scene']}-equal-time.png"), dpi=dpi)
        plt.close(fig)


def knob_summary(res):
    """Per rc knob value: median over scenes of time and relMSE relative to rc's defaults."""
    agg = {}
    for r in res:
        d = next((p for p in r["points"] if p["method"] == "rc" and p.get("default")), None)
        if not d or d["relmse"] <= 0:
            continue
        for p in r["points"]:
            if p["method"] != "rc" or p["family"] == "defaults" or p.get("default"):
                continue
            a = agg.setdefault((p["family"], p["value"]), {"t": [], "e": [], "f": []})
            a["t"].append(p["time_s"] / d["time_s"])
            a["e"].append(p["relmse"] / d["relmse"] if p["relmse"] > 0 else float("nan"))
            if p.get("flip") and d.get("flip"):
                a["f"].append(p["flip"] / d["flip"])
    med = lambda v: float(np.nanmedian(v)) if v else float("nan")  # noqa: E731
    lines = ["| rc knob | value | scenes | time / defaults (median, min–max) | relMSE / defaults (median, min–max) | FLIP / defaults (median) |",
             "|---|---|---|---|---|---|"]
    for (fam, val), a in agg.items():
        e = [x for x in a["e"] if math.isfinite(x)]
        lines.append(f"| {fam} | {val} | {len(a['t'])} | {med(a['t']):.2f} ({min(a['t']):.2f}–{max(a['t']):.2f}) | "
                     + (f"{med(e):.2f} ({min(e):.2f}–{max(e):.2f})" if e else "–") + f" | {med(a['f']):.2f} |")
    return "\n".join(lines)


def report(results, out, dpi=80):
    res = results["scenes"]
    plots(res, out, dpi)
    crops(res, out, dpi)
    have_pm = any(p["method"] == "pm" for r in res for p in r["points"])
    have_mts = any(p["method"] == "mitsuba" for r in res for p in r["points"])
    L = [f"# accuracy vs time: {results.get('when', '')}", "",
         f"{len(res)} scenes at {results['size']} px across, reference `pt` {results['reference_spp']} spp in two halves "
         f"(its own relMSE subtracted), relMSE eps {RELMSE_EPS:g}. Times are seconds of rendering on "
         f"{results.get('device', '?')}; vrc: the integrator's time plus the effects planner's, from --stats (no device set-up, scene load or kernel build); "
         f"Mitsuba: wall time of mi.render minus drjit's JIT compile time, after an untimed warm-up render, "
         f"scene load excluded. Study wall time: {results.get('wall_s', 0):.0f} s; load average "
         f"{results.get('loadavg_start', [0])[0]:.1f} at the start, {results.get('loadavg_end', [0])[0]:.1f} at the end."
         + (" Quick mode." if results.get("quick") else "")
         + (f" The points of the sweeps not in this run's --methods are from the run of {results['kept_from']}."
            if results.get("kept_from") else ""),
         ""]
    for n in results.get("notes", []):
        L.append(f"- {n}")
    L += ["", "## Time to rc's error at its defaults", "",
          "Each method's time to reach the relMSE of rc at its defaults, interpolated in log-log on its curve "
          "(rc: the measured point). Ratios > 1: rc is faster. (e): extrapolated along relMSE ∝ 1/time from the "
          "method's nearest point (unbiased methods only); (n): not reached by the method's sweep (its slowest point's time is the lower bound); (≤): the method's fastest point was already below it; "
          f"(b): Mitsuba's last render's mean differs from the reference's by more than {MITSUBA_BIAS_FLAG:.0%} "
          "(the conversion does not match vrc's scene there; see Reference checks), so its curve levels off "
          "at that bias and the ratio says little.", "",
          table_md(equal_error_rows(res, target_rc_default), have_pm, have_mts), "",
          "## Time to rc's lowest error", "",
          "The same at the lowest relMSE any rc setting reached (its setting in the last column of the next table).", "",
          table_md(equal_error_rows(res, target_rc_best), have_pm, have_mts), "",
          "| scene | rc's lowest relMSE from |", "|---|---|"]
    for r in res:
        e, t, what = target_rc_best(r)
        if e is not None:
            L.append(f"| {r['scene']} | {what}: {t:.3g} s, relMSE {e:.2g} |")
    L += ["", "## rc's time by component (defaults)", "",
          "From `--stats` (`time.*`, seconds; components: kernels per cache).", "",
          "| scene | total | camera pass | surface term | kernels (per cache) | lookup | insert | records |",
          "|---|---|---|---|---|---|---|---|"]
    for r in res:
        d = next((p for p in r["points"] if p["method"] == "rc" and p.get("default")), None)
        if not d:
            continue
        t = d.get("rc_time", {})
        comp = ", ".join(f"{k} {v:.2f}" for k, v in t.get("components", {}).items())
        rec = ", ".join(f"{k} {int(v)}" for k, v in d.get("records", {}).items())
        L.append(f"| {r['scene']} | {d['time_s']:.2f} | {t.get('camera_pass', 0):.2f} | {t.get('surface', 0):.2f} | "
                 f"{t.get('kernels', 0):.2f} ({comp}) | {t.get('lookup', 0):.2f} | {t.get('insert', 0):.2f} | {rec} |")
    L += ["", "## rc's knobs, relative to its defaults", "", knob_summary(res), "",
          "## Reference checks", "",
          "| scene | reference spp | its relMSE | its time s | Mitsuba's last point vs it: spp, relMSE, mean ratio (pt ref / Mitsuba) | committed Mitsuba reference (tests/data) vs it |",
          "|---|---|---|---|---|---|"]
    for r in res:
        ref = r["reference"]
        mc = r.get("mitsuba_check")
        mcs = (f"{mc['spp']}, {mc['relmse_vs_reference']:.2g}, " + " ".join(f"{x:.4f}" for x in mc["mean_ratio_pt_reference_over_mitsuba"] if x)) if mc else "–"
        cm_ = r.get("committed_mitsuba_reference")
        cms = (f"relMSE {cm_['relmse_pt_reference_vs_it']:.2g}, mean ratio " + " ".join(f"{x:.4f}" for x in cm_["mean_ratio"])) if cm_ else "– (size differs or none)"
        L.append(f"| {r['scene']} | {ref['spp']} | {ref['noise']:.2g} | {ref['time_s']:.1f} | {mcs} | {cms} |")
    L += ["", "## Every point", "", "| scene | method | knob | value | time s | relMSE | FLIP |", "|---|---|---|---|---|---|---|"]
    for r in res:
        for p in sorted(r["points"], key=lambda p: (p["method"], p["family"], p["time_s"])):
            fl = f"{p['flip']:.3f}" if p.get("flip") is not None else "–"
            L.append(f"| {r['scene']} | {p['method']} | {p['family']} | {p['value']} | {p['time_s']:.3g} | {p['relmse']:.3g} | {fl} |")
        for n in r.get("notes", []):
            L.append(f"| {r['scene']} | note | {n} | | | | |")
    L += ["", "Plots: " + ", ".join(f"[{r['scene']}]({r['scene']}-error-vs-time.png)" for r in res) +
          "; equal time: " + ", ".join(f"[{r['scene']}]({r['scene']}-equal-time.png)" for r in res) +
          "; [all scenes](all-scenes.png)."]
    with open(os.path.join(out, "report.md"), "w") as f:
        f.write("\n".join(L) + "\n")
    return table_md(equal_error_rows(res, target_rc_default), have_pm, have_mts)


# ------------------------------------------------------------------------------------------------

def parse_args(argv):
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n")[0])
    ap.add_argument("scenes", nargs="*", help="scene JSON files (default: four test scenes and bench/scenes/*.json)")
    ap.add_argument("--quick", action="store_true", help="32 px, few points, fog_point and spot_sphere (CI)")
    ap.add_argument("--size", type=int, help="pixels across (default 96; --quick 32)")
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "accuracy"))
    ap.add_argument("--cache", default=None, help="reference cache (default: OUT/../accuracy-references)")
    ap.add_argument("--reference-spp", type=int, help="pt reference spp, two halves (default 2048; --quick 512)")
    ap.add_argument("--vrc-render", default=os.path.join(os.environ.get("VRC_BUILD_DIR", os.path.join(ROOT, "build")), "vrc-render"))
    ap.add_argument("--mitsuba-variant", default="auto", help="auto (llvm_ad_rgb, else scalar_rgb), or a variant")
    ap.add_argument("--methods", default="rc,pt,pm,mitsuba",
                    help="which sweeps to run (comma-separated); the others' points are kept from OUT/results.json")
    ap.add_argument("--no-mitsuba", action="store_true", help="the same as leaving mitsuba out of --methods")
    ap.add_argument("--no-pm", action="store_true", help="the same as leaving pm out of --methods")
    ap.add_argument("--pm-start", type=int, default=None, help="first photon count of the pm sweep (doubling)")
    ap.add_argument("--cap-factor", type=float, default=2.0,
                    help="pt/pm/Mitsuba sweeps stop after a render longer than this x rc's default time")
    ap.add_argument("--min-cap-s", type=float, default=None)
    ap.add_argument("--max-point-s", type=float, default=None, help="and never go on past a render this long")
    ap.add_argument("--rc-cap-factor", type=float, default=3.0, help="an rc knob's sweep stops past this x rc's default time")
    ap.add_argument("--rc-budget-factor", type=float, default=18.0,
                    help="no further rc settings once the scene's rc renders took this x rc's default time")
    ap.add_argument("--stop-factor", type=float, default=0.5,
                    help="pt/pm/Mitsuba sweeps stop below this x rc's lowest relMSE")
    ap.add_argument("--dpi", type=int, default=80)
    ap.add_argument("--report-only", action="store_true", help="redraw the report from OUT/results.json")
    # the Mitsuba worker (internal)
    ap.add_argument("--mitsuba-worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--scene", help=argparse.SUPPRESS)
    ap.add_argument("--reference-npy", help=argparse.SUPPRESS)
    ap.add_argument("--noise", type=float, default=0.0, help=argparse.SUPPRESS)
    ap.add_argument("--stop-relmse", type=float, default=0.0, help=argparse.SUPPRESS)
    ap.add_argument("--cap-s", type=float, default=1e9, help=argparse.SUPPRESS)
    ap.add_argument("--max-spp", type=int, default=1 << 16, help=argparse.SUPPRESS)
    ap.add_argument("--variant", default="llvm_ad_rgb", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.size is None:
        a.size = 32 if a.quick else 96
    if a.reference_spp is None:
        a.reference_spp = 4096 if a.quick else 2048
    if a.min_cap_s is None:
        a.min_cap_s = 0.5 if a.quick else 2.0
    if a.max_point_s is None:
        a.max_point_s = 4.0 if a.quick else 40.0
    if a.pm_start is None:
        a.pm_start = 4096 if a.quick else 16384
    if a.cache is None:
        a.cache = os.path.join(os.path.dirname(os.path.abspath(a.out)), "accuracy-references")
    a.methods = {m.strip() for m in a.methods.split(",") if m.strip()}
    if a.no_mitsuba:
        a.methods.discard("mitsuba")
    if a.no_pm:
        a.methods.discard("pm")
    if not a.methods <= {"rc", "pt", "pm", "mitsuba"}:
        ap.error(f"--methods: unknown {', '.join(sorted(a.methods - {'rc', 'pt', 'pm', 'mitsuba'}))} (rc, pt, pm, mitsuba)")
    if a.size < 4 or a.reference_spp < 4:
        ap.error("--size and --reference-spp must be at least 4")
    return a


def main(argv=None):
    a = parse_args(argv)
    if a.mitsuba_worker:
        return mitsuba_worker(a)
    os.makedirs(a.out, exist_ok=True)
    if a.report_only:
        try:
            with open(os.path.join(a.out, "results.json")) as f:
                results = json.load(f)
        except (OSError, ValueError) as e:
            die(f"--report-only: cannot read {a.out}/results.json: {e}")
        print(report(results, a.out, a.dpi))
        print(os.path.join(a.out, "report.md"))
        return 0
    if not os.access(a.vrc_render, os.X_OK):
        die(f"{a.vrc_render} not found: build first (bash scripts/build.sh) or pass --vrc-render")
    scenes = a.scenes or (DEFAULT_SCENES[:2] if a.quick else
                          DEFAULT_SCENES + sorted(os.path.join(ROOT, "bench", "scenes", f)
                                                  for f in os.listdir(os.path.join(ROOT, "bench", "scenes"))
                                                  if f.endswith(".json")))
    for s in scenes:
        if not os.path.isfile(s):
            die(f"no scene file '{s}'")
    progress = Progress()
    vrc = Vrc(os.path.abspath(a.vrc_render), progress)
    t_start = time.time()
    results = {"when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "size": a.size,
               "reference_spp": a.reference_spp, "quick": a.quick, "notes": [], "scenes": []}
    probe_dir = os.path.join(a.out, "probe")
    progress("checking which integrators this build has")
    ok, msg = vrc.supports("pt", {}, probe_dir)
    if not ok:
        die(f"vrc-render cannot render: {msg}")
    with open(os.path.join(probe_dir, "probe-pt.stats.json")) as f:
        results["device"] = json.load(f).get("device", "?")
    pm_ok = (False, "not in --methods") if "pm" not in a.methods else vrc.supports("pm", {"photons": 1000}, probe_dir)
    if "pm" in a.methods and not pm_ok[0]:
        msg = f"pm sweep skipped: this build does not render --integrator pm ({pm_ok[1]})"
        progress.note(msg)
        results["notes"].append(msg)
    previous = {}
    if a.methods != {"rc", "pt", "pm", "mitsuba"}:
        try:
            with open(os.path.join(a.out, "results.json")) as f:
                old = json.load(f)
            if old.get("size") == a.size and old.get("reference_spp") == a.reference_spp:
                previous = {r["scene"]: r for r in old["scenes"]}
                results["notes"] += [n_ for n_ in old.get("notes", []) if not n_.startswith("pm sweep skipped")]
                results["kept_from"] = old.get("when")
        except (OSError, ValueError, KeyError):
            pass
    results["loadavg_start"] = os.getloadavg()
    for i, s in enumerate(scenes):
        name = os.path.splitext(os.path.basename(s))[0]
        try:
            results["scenes"].append(study_scene(vrc, s, a, progress, pm_ok, i + 1, len(scenes), previous.get(name)))
        except StudyError as e:
            progress.note(str(e))
            results["notes"].append(f"{os.path.basename(s)} left out: {e}")
        results["wall_s"] = time.time() - t_start
        results["loadavg_end"] = os.getloadavg()
        with open(os.path.join(a.out, "results.json"), "w") as f:
            json.dump(results, f, indent=1)
    progress("plots and tables")
    table = report(results, a.out, a.dpi)
    progress.note(f"done in {time.time() - t_start:.0f} s: {os.path.join(a.out, 'report.md')}")
    print(f"Time to rc's relMSE at its defaults ({a.size} px across; ratios > 1: rc faster):\n{table}")
    print(os.path.join(a.out, "report.md"))
    return 0 if results["scenes"] else 1


if __name__ == "__main__":
    sys.exit(main())
