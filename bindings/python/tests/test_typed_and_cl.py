"""pytest for the typed scene calls and the in-scattering query on pyopencl arrays: a scene built in
Python equals the JSON one, errors carry the library's message, and the query's output buffers are
read by a pyopencl kernel on the same context without a copy to the host."""
import numpy as np
import pytest

import vrc

# A box [-1, 1]^3, outward-facing (vertex v: x from bit 0, y from bit 1, z from bit 2).
BOX = np.array([[(v & 1) * 2 - 1, (v >> 1 & 1) * 2 - 1, (v >> 2 & 1) * 2 - 1] for v in range(8)], np.float32)
BOX_FACES = np.array([[0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4],
                      [2, 6, 7], [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5]], np.uint32)
POINTS = np.array([[0, 0, 0], [0.5, -0.4, 0.3], [-0.7, 0.6, -0.2], [3, 0, 0]], np.float32)
DIRS = np.array([[0, 0, -1], [0.3, 0.1, -1], [1, 0, 0], [0, 1, 0]], np.float32)


def typed_scene(device):
    s = vrc.Scene(device)
    s.add_homogeneous_medium(BOX, BOX_FACES, sigma_t=(0.5, 0.8, 1.1), albedo=0.8, g=0.3)
    s.add_point_light((0.2, 0.3, -0.1), (3, 2, 1))
    s.add_cosine_light((-0.5, 0.8, 0.1), (0.2, -1, 0.1), 4)
    s.add_spot_light((0, 2, 0), (0, -3, 0.3), 10, cutoff_angle=40, beam_width=25)
    s.add_directional_light((0.3, -1, 0.2), (1, 0.8, 0.6))
    return s.commit()


def test_typed_scene_equals_the_json_scene(tmp_path):
    device = vrc.Device()
    obj = tmp_path / "box.obj"
    obj.write_text("".join("v %g %g %g\n" % tuple(p) for p in BOX) +
                   "".join("f %d %d %d\n" % tuple(f + 1) for f in BOX_FACES))
    json_scene = vrc.Scene(device).load({
        "media": [{"sigma_t": [0.5, 0.8, 1.1], "albedo": 0.8, "g": 0.3, "shape": {"type": "obj", "file": str(obj)}}],
        "lights": [{"type": "point", "position": [0.2, 0.3, -0.1], "intensity": [3, 2, 1]},
                   {"type": "cosine", "position": [-0.5, 0.8, 0.1], "direction": [0.2, -1, 0.1], "intensity": 4},
                   {"type": "spot", "position": [0, 2, 0], "direction": [0, -3, 0.3], "intensity": 10,
                    "cutoff_angle": 40, "beam_width": 25},
                   {"type": "directional", "direction": [0.3, -1, 0.2], "irradiance": [1, 0.8, 0.6]}]}).commit()
    a = json_scene.in_scattering(POINTS, DIRS, samples=16, seed=4, gradient=True)
    b = typed_scene(device).in_scattering(POINTS, DIRS, samples=16, seed=4, gradient=True)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert (a[0][:3] > 0).all() and (a[0][3] == 0).all()


def test_typed_calls_raise_the_library_message():
    scene = vrc.Scene(vrc.Device())
    with pytest.raises(vrc.VrcError) as e:
        scene.add_spot_light((0, 1, 0), (0, -1, 0), 1, cutoff_angle=30, beam_width=31)
    assert e.value.code == "INVALID_ARGUMENT" and "beam_width = 31" in e.value.message
    with pytest.raises(vrc.VrcError) as e:
        scene.add_homogeneous_medium(BOX, BOX_FACES[:, ::-1], sigma_t=1)
    assert "must face outward" in e.value.message
    with pytest.raises(vrc.VrcError) as e:
        scene.add_point_light((0, 0, 0), -1)
    assert "intensity = -1" in e.value.message
    with pytest.raises(ValueError):
        scene.add_point_light((0, 0), 1)


def test_cl_query_on_pyopencl_arrays_feeds_a_pyopencl_kernel():
    cl = pytest.importorskip("pyopencl")
    cla = pytest.importorskip("pyopencl.array")
    ctx = cl.Context([cl.get_platforms()[0].get_devices()[0]])
    queue = cl.CommandQueue(ctx)
    device = vrc.Device.from_pyopencl(queue)
    scene = typed_scene(device)
    host_value, host_grad = scene.in_scattering(POINTS, DIRS, samples=16, seed=9, gradient=True)
    value, grad = scene.in_scattering_cl(cla.to_device(queue, POINTS), cla.to_device(queue, DIRS), samples=16,
                                         seed=9, gradient=True)
    assert isinstance(value, cla.Array) and value.context == ctx and value.shape == (4, 3)
    assert grad.shape == (4, 3, 3)
    # The caller's kernel reads vrc's output buffer on the same context and queue: luminance per point.
    prg = cl.Program(ctx, """
        __kernel void luminance(__global const float* rgb, __global float* y) {
          int i = get_global_id(0);
          y[i] = 0.2126f * rgb[3 * i] + 0.7152f * rgb[3 * i + 1] + 0.0722f * rgb[3 * i + 2];
        }""").build()
    y = cla.empty(queue, (4,), np.float32)
    prg.luminance(queue, (4,), None, value.data, y.data)
    want = (host_value * np.array([0.2126, 0.7152, 0.0722], np.float32)).sum(axis=1)
    np.testing.assert_allclose(y.get(), want, rtol=1e-6)
    # And the values themselves are the host query's, bit for bit.
    assert np.array_equal(value.get(), host_value) and np.array_equal(grad.get(), host_grad)
    with pytest.raises(ValueError):
        scene.in_scattering_cl(POINTS)  # numpy, not a device array
    with pytest.raises(vrc.VrcError) as e:
        vrc.Scene(vrc.Device()).in_scattering_cl(cla.to_device(queue, POINTS))
    assert "from_pyopencl" in e.value.message
