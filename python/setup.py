"""Builds the extension opd._opd with the repository's CMake (target
opd_python) and installs it with the package python/opd/. No download:
configure with the Debian pybind11-dev and python3-dev (docs/python.md).

OPD_BUILD_DIR=<dir> reuses (or creates) that CMake tree instead of a fresh
one under build/; OPD_BUILD_JOBS sets the parallel jobs (default: all cores).
"""
import os
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        if not os.path.exists(os.path.join(ROOT, "kernel")):
            raise RuntimeError("opd: setup.py must stay in python/ of the opd repository (found no %s)" %
                               os.path.join(ROOT, "kernel"))
        tree = os.environ.get("OPD_BUILD_DIR") or os.path.join(os.path.abspath(self.build_temp), "cmake")
        os.makedirs(tree, exist_ok=True)
        jobs = os.environ.get("OPD_BUILD_JOBS") or str(os.cpu_count() or 1)
        subprocess.check_call([
            "cmake", "-S", ROOT, "-B", tree, "-DCMAKE_BUILD_TYPE=Release", "-DOPD_BUILD_PYTHON=ON",
            "-DPython_EXECUTABLE=" + sys.executable, "-DOPD_BUILD_TESTS=OFF", "-DOPD_BUILD_BENCH=OFF",
            "-DOPD_INSTALL=OFF"])
        subprocess.check_call(["cmake", "--build", tree, "--target", "opd_python", "-j", jobs])
        built_dir = os.path.join(tree, "python", "opd")
        names = [n for n in os.listdir(built_dir) if n.startswith("_opd") and n.endswith(".so")]
        if not names:
            raise RuntimeError("opd: the build left no _opd*.so in " + built_dir)
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(os.path.join(built_dir, names[0]), target)


setup(ext_modules=[CMakeExtension("opd._opd")], cmdclass={"build_ext": CMakeBuild})
