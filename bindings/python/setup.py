"""Bundles libvrc into the package: the library of the source tree's build/ folder (built with
CMake first when it is missing), or the one named by $VRC_LIBRARY. The rest is pyproject.toml."""
import os
import shutil
import subprocess

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))


def libvrc():
    env = os.environ.get("VRC_LIBRARY")
    if env:
        return env
    built = os.path.join(ROOT, "build", "libvrc.so.0")
    if not os.path.exists(built):
        if not os.path.exists(os.path.join(ROOT, "CMakeLists.txt")):
            raise SystemExit("vrc: no libvrc to bundle: set VRC_LIBRARY to an installed libvrc.so.0")
        subprocess.check_call(["cmake", "-S", ROOT, "-B", os.path.join(ROOT, "build"), "-DCMAKE_BUILD_TYPE=Release"])
        subprocess.check_call(["cmake", "--build", os.path.join(ROOT, "build"), "--target", "vrc", "-j", "2"])
    return built


class BuildWithLibrary(build_py):
    def run(self):
        super().run()
        target = os.path.join(self.build_lib, "vrc", "libvrc.so.0")
        shutil.copyfile(os.path.realpath(libvrc()), target)


setup(cmdclass={"build_py": BuildWithLibrary})
