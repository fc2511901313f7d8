"""Renders a vrc JSON scene from Python and writes the image (EXR or PNG by extension), then prints
what the renderer reports. Usage: python3 examples/python/render.py SCENE.json OUT.png [pt|rc|pm] [spp]"""
import sys

import vrc


def main(argv):
    if len(argv) < 3:
        print(__doc__.strip(), file=sys.stderr)
        return 1
    scene_path, out = argv[1], argv[2]
    integrator = argv[3] if len(argv) > 3 else "rc"
    device = vrc.Device()
    scene = vrc.Scene(device).load_file(scene_path).commit()
    renderer = vrc.Renderer(device, integrator, scene)
    if len(argv) > 4:
        renderer["spp"] = int(argv[4])
    image = renderer.render(progress=lambda f: print("\r%3d%%" % (100 * f), end="", file=sys.stderr) or True)
    print(file=sys.stderr)
    vrc.write_image(out, image)
    stats = renderer.stats()
    print("%s: %dx%d, %s, %.3f s on %s" % (out, image.shape[1], image.shape[0], integrator, stats["time_s"],
                                           device.info("name")))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except vrc.VrcError as e:
        print("render.py: %s" % e, file=sys.stderr)
        sys.exit(1)
