"""Frames on Dask distributed (examples/python/dask_frames.py): a local cluster of two worker
processes, one killed (SIGKILL) while it renders; every frame must still be written, by the other
workers, and equal bit for bit the frame rendered here on one machine."""
import logging
import os
import signal
import sys

import numpy as np
import pytest

import vrc

EXAMPLES = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", "..", "examples", "python"))
sys.path.insert(0, EXAMPLES)


def test_frames_survive_a_killed_worker(tmp_path):
    distributed = pytest.importorskip("distributed")
    import dask_frames
    # The worker processes import vrc and dask_frames as this process does.
    os.environ["PYTHONPATH"] = os.pathsep.join([EXAMPLES] + sys.path)
    frames, spp = 8, 32
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address=None,
                                       silence_logs=logging.CRITICAL)  # 2022.12 logs a harmless shutdown assertion
    client = distributed.Client(cluster)
    killed = {}

    def kill_a_busy_worker(frame, result):
        if killed:
            return
        busy = {addr: keys for addr, keys in client.processing().items() if keys}
        assert busy, "no worker was rendering when the first frame finished"
        addr = sorted(busy)[0]
        pid = client.run(os.getpid, workers=[addr])[addr]
        os.kill(pid, signal.SIGKILL)
        killed.update(pid=pid, keys=list(busy[addr]))

    try:
        done = dask_frames.render_on(client, frames, str(tmp_path), spp, on_done=kill_a_busy_worker)
    finally:
        client.close()
        cluster.close()

    assert killed and killed["keys"]
    assert sorted(done) == list(range(frames))
    redone = [int(k.split("-")[1]) for k in killed["keys"]]
    for frame in redone:
        assert done[frame][1] != killed["pid"], "frame %d was not rendered elsewhere" % frame
    device = vrc.Device()
    for frame in range(frames):
        path = dask_frames.frame_path(str(tmp_path), frame)
        assert os.path.exists(path)
        single = dask_frames.render_frame(frame, frames, spp, device)
        assert np.array_equal(vrc.read_image(path), single), "frame %d differs from the single-machine render" % frame
    print("killed worker pid %d while it held frames %s; all %d frames present and identical"
          % (killed["pid"], redone, frames))
