"""pytest for heterogeneous media from Python: a numpy density grid and the same grid read from the
repository's .vdb give finite in-scattering that grows with the density; bad grids raise VrcError
with the library's message; an animated scene file reports its frames."""
import os

import numpy as np
import pytest

import vrc

ROOT = os.path.join(os.path.dirname(__file__), "..", "..", "..")


def bump(n=12, peak=2.0):
    c = (np.arange(n) + 0.5) / n - 0.5
    z, y, x = np.meshgrid(c, c, c, indexing="ij")
    return (peak * np.exp(-(x * x + y * y + z * z) / 0.05)).astype(np.float32)


def query(device, density=None, path=None):
    s = vrc.Scene(device)
    if path:
        s.add_grid_medium_file(path, "density", sigma_t=2.0, albedo=0.9)
    else:
        s.add_grid_medium(density, origin=(-1, -1, -1), voxel_size=2.0 / density.shape[0], sigma_t=2.0, albedo=0.9)
    s.add_point_light((0.3, 2.0, 0.2), (6, 6, 6))
    s.commit()
    points = np.array([[0.0, 0.0, 0.0], [0.3, -0.2, 0.1]], np.float32)
    return s.in_scattering(points, samples=16, seed=3)


def test_numpy_grid_renders_and_denser_means_darker_inside():
    device = vrc.Device()
    thin, thick = query(device, bump(peak=0.5)), query(device, bump(peak=4.0))
    assert np.all(np.isfinite(thin)) and np.all(thin > 0)
    # The light reaches the centre through the bump: more density, more attenuation.
    assert thick[0, 0] < thin[0, 0]


def test_vdb_file_grid():
    device = vrc.Device()
    L = query(device, path=os.path.join(ROOT, "tests", "data", "grids", "smoke40.vdb"))
    assert np.all(np.isfinite(L))


def test_bad_grids_raise_with_the_message():
    device = vrc.Device()
    bad = bump()
    bad[3, 4, 5] = np.nan
    with pytest.raises(vrc.VrcError, match="NaN"):
        vrc.Scene(device).add_grid_medium(bad, voxel_size=0.1)
    with pytest.raises(vrc.VrcError, match="missing.vdb"):
        vrc.Scene(device).add_grid_medium_file("missing.vdb")
    with pytest.raises(ValueError):
        vrc.Scene(device).add_grid_medium(np.zeros((4, 4)), voxel_size=0.1)


def test_animated_scene_frames():
    device = vrc.Device()
    s = vrc.Scene(device).load_frame(os.path.join(ROOT, "tests", "scenes", "smoke_flythrough.json"), 5)
    assert s.frame_count == 24
    s.commit()


def test_hostile_grid_inputs_raise_short_clear_errors(tmp_path):
    device = vrc.Device()
    whole = open(os.path.join(ROOT, "tests", "data", "grids", "smoke40.vdb"), "rb").read()
    # The first 100 bytes raised a message of 843 M characters after 25-33 s.
    cut = tmp_path / "first100.vdb"
    cut.write_bytes(whole[:100])
    for _ in range(2):
        with pytest.raises(vrc.VrcError) as e:
            vrc.Scene(device).add_grid_medium_file(cut)
        assert e.value.code == "IO" and "truncated" in e.value.message and len(e.value.message) < 1024
    # A bytes path is the path, not its repr ('b'g/ok.vdb'').
    missing = str(tmp_path / "missing.vdb")
    with pytest.raises(vrc.VrcError) as e:
        vrc.Scene(device).add_grid_medium_file(os.fsencode(missing))
    assert "'%s'" % missing in e.value.message
    # Complex values were taken with only numpy's warning (the imaginary part dropped).
    with pytest.raises(TypeError, match="real"):
        vrc.Scene(device).add_grid_medium(bump().astype(np.complex128), voxel_size=0.1)
    # A voxel size OpenVDB cannot take was UNKNOWN ("Non-zero scale values required").
    with pytest.raises(vrc.VrcError) as e:
        vrc.Scene(device).add_grid_medium(bump(), voxel_size=1e-12)
    assert e.value.code == "INVALID_ARGUMENT" and "voxel size" in e.value.message
