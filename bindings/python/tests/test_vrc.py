"""pytest for the Python bindings: renders equal to the C API's (vrc-render), errors as exceptions
with the library's message, a progress callback that cancels, scenes built from numpy, in-scattering
queries, pyopencl interop, and no leak over 1000 create/release cycles."""
import json
import os
import subprocess
import tempfile

import numpy as np
import pytest

import vrc

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
SCENE = os.path.join(ROOT, "tests", "scenes", "cli_tiny.json")


@pytest.fixture(scope="module")
def device():
    return vrc.Device()


def test_render_equals_vrc_render(device):
    scene = vrc.Scene(device).load_file(SCENE).commit()
    image = vrc.Renderer(device, "pt", scene, spp=8, seed=3).render()
    renderer = os.environ.get("VRC_RENDER", os.path.join(ROOT, "build", "vrc-render"))
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "a.exr")
        subprocess.run([renderer, SCENE, "-o", out, "--spp", "8", "--seed", "3", "-q"], check=True)
        cli = vrc.read_image(out)
    assert image.shape == cli.shape
    assert np.array_equal(image, cli)  # the same C API underneath: the same bits
    assert np.isfinite(image).all() and image.mean() > 0


def test_errors_carry_the_message(device):
    with pytest.raises(vrc.VrcError) as e:
        vrc.Renderer(device, "no_such_integrator")
    assert e.value.code == "INVALID_ARGUMENT" and "no_such_integrator" in e.value.message
    r = vrc.Renderer(device, "rc")
    with pytest.raises(vrc.VrcError) as e:
        r["spp"] = 0
    assert "out of range" in e.value.message
    with pytest.raises(vrc.VrcError) as e:
        r["no_such_option"] = 1
    assert "no_such_option" in e.value.message
    with pytest.raises(vrc.VrcError) as e:
        r.render()  # no scene
    assert e.value.code == "INVALID_OPERATION"
    with pytest.raises(vrc.VrcError) as e:
        vrc.Scene(device).load('{"camera": {"fov": "wide"}}')
    assert e.value.code == "PARSE"
    # A failed call leaves no error behind for the next one.
    r["spp"] = 1
    assert r["spp"] == 1


def test_progress_cancels(device):
    scene = vrc.Scene(device).load_file(SCENE).commit()
    seen = []

    def stop(fraction):
        seen.append(fraction)
        return False

    with pytest.raises(vrc.VrcError) as e:
        vrc.Renderer(device, "pt", scene, spp=64).render(progress=stop)
    assert e.value.code == "CANCELLED" and seen
    # The renderer stays usable after a cancel.
    r = vrc.Renderer(device, "pt", scene, spp=2)
    assert np.isfinite(r.render(progress=lambda f: True)).all()


def test_scene_from_numpy_and_queries(device):
    scene = vrc.Scene(device)
    scene.load({"media": [{"sigma_t": 1.0, "albedo": 0.8, "shape": {"type": "box", "min": [-1, -1, -1],
                                                                     "max": [1, 1, 1]}}],
                "lights": [{"type": "point", "position": [0, 0.5, 0], "intensity": 5}]})
    floor = np.array([[-2, -1, -2], [2, -1, -2], [2, -1, 2], [-2, -1, 2]], np.float32)
    scene.add_mesh(floor, [[0, 2, 1], [0, 3, 2]], albedo=(0.6, 0.6, 0.6))
    scene.set_camera((0, 0, 4), (0, 0, 0), fov=45, width=16, height=12)
    scene.commit()
    image = vrc.Renderer(device, "pt", scene, spp=4).render()
    assert image.shape == (12, 16, 3) and np.isfinite(image).all() and image.max() > 0
    points = np.array([[0, 0, 0], [0.3, -0.2, 0.1], [5, 5, 5]], np.float32)
    value, grad = scene.in_scattering(points, samples=64, components=vrc.COMPONENT_SS_LIGHTS, gradient=True)
    assert value.shape == (3, 3) and grad.shape == (3, 3, 3)
    assert (value[:2] > 0).all() and (value[2] == 0).all()  # the last point is outside the medium
    with pytest.raises(ValueError):
        scene.in_scattering(np.zeros((2, 2)))


def test_device_on_a_pyopencl_context():
    cl = pytest.importorskip("pyopencl")
    ctx = cl.Context([cl.get_platforms()[0].get_devices()[0]])
    queue = cl.CommandQueue(ctx)
    device = vrc.Device.from_pyopencl(queue)
    assert device.info("spec") == "interop"
    scene = vrc.Scene(device).load_file(SCENE).commit()
    image = vrc.Renderer(device, "pt", scene, spp=8, seed=3).render()
    own = vrc.Device()
    reference = vrc.Renderer(own, "pt", vrc.Scene(own).load_file(SCENE).commit(), spp=8, seed=3).render()
    assert np.array_equal(image, reference)
    # The caller's context still works after vrc used it: a pyopencl kernel on it.
    prg = cl.Program(ctx, "__kernel void twice(__global float* a) { a[get_global_id(0)] *= 2.0f; }").build()
    a = np.arange(8, dtype=np.float32)
    buf = cl.Buffer(ctx, cl.mem_flags.READ_WRITE | cl.mem_flags.COPY_HOST_PTR, hostbuf=a)
    prg.twice(queue, a.shape, None, buf)
    out = np.empty_like(a)
    cl.enqueue_copy(queue, out, buf)
    assert np.array_equal(out, 2 * a)


def test_plan_and_forces(device):
    scene = vrc.Scene(device).load_file(SCENE).commit()
    r = vrc.Renderer(device, "rc", scene, spp=1)
    plan = r.plan()
    names = [e["name"] for e in plan["effects"]]
    assert "ms" in names and all("enabled" in e and "reason" in e for e in plan["effects"])
    r.force("ms", False)
    assert [e for e in r.plan()["effects"] if e["name"] == "ms"][0]["enabled"] is False
    with pytest.raises(vrc.VrcError) as e:
        r.force("ms", "sometimes")
    assert e.value.code == "INVALID_ARGUMENT"


def rss_kib():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


@pytest.mark.skipif("asan" in os.environ.get("LD_PRELOAD", ""),
                    reason="under ASan (scripts/sanitize.sh) freed memory stays resident in its quarantine; "
                           "LeakSanitizer checks the C++ tests of the same calls")
def test_no_leak_over_1000_cycles(device):
    description = json.load(open(SCENE))

    def cycle():
        s = vrc.Scene(device).load(description, os.path.dirname(SCENE)).commit()
        r = vrc.Renderer(device, "pt", s, spp=1)
        r.close()
        s.close()

    for _ in range(100):  # warm-up: allocators and caches settle
        cycle()
    before = rss_kib()
    for _ in range(1000):
        cycle()
    grown = rss_kib() - before
    print("RSS growth over 1000 scene + renderer cycles: %d KiB" % grown)
    assert grown < 2048


def test_integrator_options_are_the_librarys_table(device):
    opts = {o["name"]: o for o in vrc.integrator_options("rc")}
    assert opts["record_samples_ms"]["type"] == "int" and opts["record_samples_ms"]["default"] == 256
    assert opts["tolerance"]["type"] == "float" and opts["tolerance"]["default"] == 0.05
    assert all(o["description"] for o in opts.values())
    r = vrc.Renderer(device, "rc")
    for name, o in opts.items():
        assert r[name] == pytest.approx(o["default"], rel=1e-6), name
    r["tolerance"] = 0.1  # typed by the table: a float option
    assert r["tolerance"] == pytest.approx(0.1)
    with pytest.raises(vrc.VrcError) as e:
        vrc.integrator_options("xx")
    assert "unknown integrator 'xx'" in e.value.message


def test_options_are_range_checked_before_ctypes(device):
    r = vrc.Renderer(device, "pt")
    # 2**32 + 3 read back 3; 2**40 was "'spp' = 0 is out of range"; True was 1.
    for value in (2 ** 32 + 3, 2 ** 40, -2 ** 63):
        with pytest.raises(vrc.VrcError) as e:
            r["spp"] = value
        assert str(value) in e.value.message and "[1, " in e.value.message
    for value in (True, np.bool_(False), "3", None):
        with pytest.raises(vrc.VrcError, match="takes a number"):
            r["spp"] = value
    with pytest.raises(vrc.VrcError, match="takes a number"):
        r["plan_tolerance"] = True
    with pytest.raises(vrc.VrcError, match=r"out of range \[1e-06, 1\]"):
        r["plan_tolerance"] = 1e-7
    r["spp"] = np.int64(5)
    r["spp"] = 6.0
    assert r["spp"] == 6


def test_image_before_any_render_says_so(device):
    with pytest.raises(vrc.VrcError) as e:
        vrc.Renderer(device, "pt").image()
    assert e.value.code == "INVALID_OPERATION" and "no image yet" in e.value.message


def test_ctrl_c_cancels_a_render():
    # SIGINT 4 s into render() was lost: the render ran to its end.
    import signal
    import threading
    import time
    device = vrc.Device()
    scene = vrc.Scene(device).load_file(SCENE).commit()
    r = vrc.Renderer(device, "pt", scene, spp=1 << 24)
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            r.render()
    finally:
        timer.cancel()
    assert time.monotonic() - start < 20
    # The renderer is usable afterwards, and no error is left pending.
    r["spp"] = 2
    assert np.isfinite(r.render()).all()


def test_target_error_passes_and_estimate(device):
    scene = vrc.Scene(device).load_file(SCENE).commit()
    r = vrc.Renderer(device, "pt", scene, spp=4)
    r.render()
    assert r.error_estimate() is None and r.stats()["passes"] == 1  # one pass: no estimate
    with pytest.raises(vrc.VrcError):
        r["target_error"] = -1.0
    with pytest.raises(vrc.VrcError):
        r["time_limit"] = float("nan")
    assert r["target_error"] == 0.0 and r["time_limit"] == 0.0  # refused values change nothing
    r["target_error"] = 1e-2
    passes = []
    image = r.render(on_pass=lambda index, estimate, img: passes.append((index, estimate, img.shape)))
    stats = r.stats()
    assert stats["stop_reason"] == "target_error" and stats["passes"] == len(passes) >= 4
    assert [p[0] for p in passes] == list(range(len(passes))) and passes[0][1] == -1.0
    assert passes[-1][2] == image.shape
    assert 0 < r.error_estimate() <= 1e-2 and r.error_estimate() == passes[-1][1]
    with pytest.raises(vrc.VrcError) as e:
        r.render(on_pass=lambda index, estimate, img: False)
    assert e.value.code == "CANCELLED"
