"""The error images of one vrc-bench-rc-vs-pt --full --save DIR run: FLIP (HDR) of rc, of pt at rc's
time and of pm against the reference, where each one's squared relative error lies (its share in
each cell of a 3 x 3 grid over the image: top row = upper third), and a PNG panel (reference, the
three images, and their |error| / reference, tonemapped alike).
    python bench/error_images.py DIR [OUT.png]      (the benchmarks' venv: scripts/bench-venv.sh)"""
import json
import os
import sys

import numpy as np
import OpenEXR


def load(path):
    return np.asarray(OpenEXR.File(path).channels()["RGB"].pixels, dtype=np.float32)


def flip(ref, img):
    try:
        import flip_evaluator
        return float(flip_evaluator.evaluate(ref, img, "HDR")[1])
    except Exception:
        return float("nan")


def grid_shares(err):
    """Share of the summed error in each of 3 x 3 cells (rows top to bottom)."""
    h, w = err.shape
    cells = np.array([[err[r * h // 3:(r + 1) * h // 3, c * w // 3:(c + 1) * w // 3].sum() for c in range(3)]
                      for r in range(3)])
    return cells / max(cells.sum(), 1e-30)


def main():
    d = sys.argv[1]
    out_png = sys.argv[2] if len(sys.argv) > 2 else os.path.join(d, "panel.png")
    ref = load(os.path.join(d, "reference.exr"))
    lum = lambda x: x.mean(axis=2)
    report = {}
    images = [("reference", ref)]
    for name in ("rc", "pt_equal_time", "pm"):
        p = os.path.join(d, name + ".exr")
        if not os.path.exists(p):
            continue
        img = load(p)
        # relMSE per pixel as the bench measures it: (img - ref)^2 / (ref^2 + 0.01), channel mean
        e = ((img - ref) ** 2 / (ref ** 2 + 1e-2)).mean(axis=2)
        report[name] = {"flip": flip(ref, img), "relmse": float(e.mean()),
                        "mean_over_ref": float(img.mean() / max(ref.mean(), 1e-30)),
                        "error_share_3x3": np.round(grid_shares(e), 3).tolist(),
                        "error_in_brightest_5pct_of_pixels": float(
                            e[lum(ref) >= np.quantile(lum(ref), 0.95)].sum() / max(e.sum(), 1e-30))}
        images.append((name, img))
    print(json.dumps(report, indent=1))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except Exception:
        return
    scale = np.quantile(lum(ref), 0.99) + 1e-12
    tone = lambda x: np.clip((x / scale) ** (1 / 2.2), 0, 1)
    fig, axes = plt.subplots(2, len(images), figsize=(3 * len(images), 6.2))
    for k, (name, img) in enumerate(images):
        axes[0, k].imshow(tone(img))
        axes[0, k].set_title(name if name == "reference" else f"{name}\nFLIP {report[name]['flip']:.3f}", fontsize=9)
        if name == "reference":
            axes[1, k].axis("off")
        else:
            rel = np.abs(lum(img) - lum(ref)) / (lum(ref) + 0.1 * lum(ref).mean() + 1e-12)
            axes[1, k].imshow(rel, cmap="magma", vmin=0, vmax=1)
            axes[1, k].set_title(f"|{name} - ref| / ref (0..1)", fontsize=9)
        axes[0, k].axis("off")
        axes[1, k].axis("off")
    fig.tight_layout()
    fig.savefig(out_png, dpi=80)


if __name__ == "__main__":
    main()
