"""Renders an animation's frames in parallel on Dask distributed, one vrc device per worker process.

The animation is a camera orbit around a homogeneous fog scene (built in Python through the typed
scene calls). Each frame is a task: the worker renders it with its own vrc.Device (made once per
worker process and kept) and writes frame_NNNN.exr as soon as it is done (to a temporary name, then
renamed, so a worker that dies mid-write leaves no partial frame). Dask reschedules a task whose
worker died onto another worker, so every frame is rendered even when a worker is lost; each frame
has a fixed seed, so it has the same bits wherever it is rendered.

Usage: python3 examples/python/dask_frames.py OUT_DIR [frames] [workers] [scheduler address]
(no address: a local cluster of `workers` processes on 127.0.0.1)."""
import math
import logging
import os
import sys

import numpy as np

import vrc

WIDTH, HEIGHT, SPP = 24, 24, 8

_device = None  # this worker process's vrc device


def worker_device():
    global _device
    if _device is None:
        _device = vrc.Device()
    return _device


BOX = np.array([[(v & 1) * 2 - 1, (v >> 1 & 1) * 1.5, (v >> 2 & 1) * 2 - 1] for v in range(8)], np.float32)
BOX_FACES = np.array([[0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4],
                      [2, 6, 7], [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5]], np.uint32)
FLOOR = np.array([[-3, 0, -3], [3, 0, -3], [3, 0, 3], [-3, 0, 3]], np.float32)


def frame_scene(device, frame, frames):
    """Frame `frame` of `frames`: the camera a little further round its orbit."""
    angle = 2 * math.pi * frame / frames
    scene = vrc.Scene(device)
    scene.add_mesh(FLOOR, [[0, 2, 1], [0, 3, 2]], albedo=0.6)
    scene.add_homogeneous_medium(BOX, BOX_FACES, sigma_t=0.6, albedo=0.9, g=0.2)
    scene.add_point_light((0.2, 1.1, 0.1), 4)
    scene.add_spot_light((0, 3, 0), (0, -1, 0), 12, cutoff_angle=25)
    scene.set_camera((4 * math.sin(angle), 1.5, 4 * math.cos(angle)), (0, 0.6, 0), fov=45, width=WIDTH, height=HEIGHT)
    return scene.commit()


def render_frame(frame, frames, spp=SPP, device=None):
    """The frame's image, (HEIGHT, WIDTH, 3) float32; its seed is its number."""
    device = device or worker_device()
    return vrc.Renderer(device, "pt", frame_scene(device, frame, frames), spp=spp, seed=frame).render()


def frame_path(out_dir, frame):
    return os.path.join(out_dir, "frame_%04d.exr" % frame)


def render_and_write(frame, frames, out_dir, spp=SPP):
    """Task body: render on this worker's device, write the frame, return its path and the worker's pid."""
    image = render_frame(frame, frames, spp)
    path = frame_path(out_dir, frame)
    tmp = "%s.%d.tmp.exr" % (path[:-4], os.getpid())
    vrc.write_image(tmp, image)
    os.replace(tmp, path)
    return path, os.getpid()


def render_on(client, frames, out_dir, spp=SPP, on_done=None):
    """Submits every frame, returns {frame: (path, pid)} once all are written; on_done(frame, result)
    is called on the client as each finishes."""
    from distributed import as_completed
    os.makedirs(out_dir, exist_ok=True)
    futures = {client.submit(render_and_write, f, frames, out_dir, spp, pure=False, key="frame-%d" % f): f
               for f in range(frames)}
    done = {}
    for future in as_completed(futures):
        frame = futures[future]
        done[frame] = future.result()
        if on_done:
            on_done(frame, done[frame])
    return done


def main(argv):
    if len(argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 1
    from distributed import Client, LocalCluster
    out_dir = argv[1]
    frames = int(argv[2]) if len(argv) > 2 else 8
    workers = int(argv[3]) if len(argv) > 3 else 2
    if len(argv) > 4:
        client, cluster = Client(argv[4]), None
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None,
                               silence_logs=logging.CRITICAL)  # 2022.12 logs a harmless shutdown assertion
        client = Client(cluster)
    try:
        render_on(client, frames, out_dir, on_done=lambda f, r: print("frame %d: %s (worker pid %d)" % (f, r[0], r[1])))
    finally:
        client.close()
        if cluster:
            cluster.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
