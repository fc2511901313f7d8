"""pytest: Mitsuba 3 XML scenes through the Python bindings (Scene.load_file on a .xml file), the
same bits as vrc-render's, and a refusal as an exception naming the element and its line."""
import os
import subprocess
import tempfile

import numpy as np
import pytest

import vrc

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
SCENE = os.path.join(ROOT, "examples", "mitsuba", "spot_fog_box.xml")


def test_mitsuba_xml_renders_as_vrc_render_does():
    device = vrc.Device()
    scene = vrc.Scene(device).load_file(SCENE).commit()
    image = vrc.Renderer(device, "pt", scene, spp=2, seed=5).render()
    assert image.shape == (64, 64, 3) and np.isfinite(image).all() and image.mean() > 0
    renderer = os.environ.get("VRC_RENDER", os.path.join(ROOT, "build", "vrc-render"))
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "a.exr")
        subprocess.run([renderer, SCENE, "-o", out, "--spp", "2", "--seed", "5", "-q"], check=True)
        assert np.array_equal(image, vrc.read_image(out))


def test_refused_element_raises_with_element_and_line(tmp_path):
    path = tmp_path / "sky.xml"
    path.write_text('<scene version="3.0.0">\n<sensor type="perspective"><float name="fov" value="40"/></sensor>\n'
                    '<emitter type="envmap"/>\n</scene>\n')
    with pytest.raises(vrc.VrcError) as e:
        vrc.Scene(vrc.Device()).load_file(str(path))
    assert "line 3" in e.value.message and '<emitter type="envmap">' in e.value.message
