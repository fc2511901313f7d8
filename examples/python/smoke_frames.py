"""Renders a smoke sequence to PNG frames: each frame's density is a numpy array (three Gaussian
puffs rising and spreading), handed to vrc as a dense grid, lit by a point light above a floor.
Usage: python3 examples/python/smoke_frames.py OUT_DIR [frames] [size] [pt|rc] [spp]"""
import os
import sys

import numpy as np

import vrc

RES = 32  # voxels per axis


def density(t):
    """The smoke at time t in [0, 1] on the unit cube, shape (RES, RES, RES) as (z, y, x)."""
    c = (np.arange(RES) + 0.5) / RES
    z, y, x = np.meshgrid(c, c, c, indexing="ij")
    d = np.zeros_like(x)
    for cx, cz, phase in ((0.40, 0.45, 0.0), (0.60, 0.55, 0.3), (0.50, 0.40, 0.6)):
        cy = 0.25 + 0.45 * ((t + phase) % 1.0)
        r = 0.10 + 0.08 * ((t + phase) % 1.0)
        d += 2.0 * np.exp(-((x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2) / (2 * r * r))
    return d.astype(np.float32)


def main(argv):
    if len(argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 1
    out = argv[1]
    frames = int(argv[2]) if len(argv) > 2 else 8
    size = int(argv[3]) if len(argv) > 3 else 64
    integrator = argv[4] if len(argv) > 4 else "rc"
    spp = int(argv[5]) if len(argv) > 5 else 0
    os.makedirs(out, exist_ok=True)
    device = vrc.Device()
    floor = np.array([[-2, 0, -2], [2, 0, -2], [2, 0, 2], [-2, 0, 2]], dtype=np.float32)
    floor_tris = np.array([[0, 2, 1], [0, 3, 2]], dtype=np.uint32)  # facing +y
    renderer = vrc.Renderer(device, integrator)
    if spp:
        renderer["spp"] = spp
    for f in range(frames):
        scene = vrc.Scene(device)
        scene.add_grid_medium(density(f / max(frames, 1)), origin=(-1, 0.01, -1), voxel_size=2.0 / RES, sigma_t=4.0,
                              albedo=0.85)
        scene.add_mesh(floor, floor_tris, albedo=(0.6, 0.6, 0.6))
        scene.add_point_light((1.2, 2.6, 1.0), (20, 20, 20))
        scene.set_camera((0, 1.1, 3.8), (0, 0.9, 0), fov=45, width=size, height=size)
        scene.commit()
        renderer.set_scene(scene)
        image = renderer.render()
        path = os.path.join(out, "smoke_%04d.png" % f)
        vrc.write_image(path, image)
        print("%s: %.3f s" % (path, renderer.stats()["time_s"]))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except vrc.VrcError as e:
        print("smoke_frames.py: %s" % e, file=sys.stderr)
        sys.exit(1)
