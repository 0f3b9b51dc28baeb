"""`pip install .`: builds the Python package mrtasim with CMake.

The extension, libmrtasim and the plugins go inside the package
(mrtasim/_core*.so, mrtasim/lib/libmrtasim.so, mrtasim/lib/mrtasim/plugins),
where each finds the next relative to itself (docs/python.md). Nothing is
downloaded: the C++ dependencies are the Debian packages of
tools/install-deps.sh.
"""
import os
import pathlib
import shutil
import subprocess
import sys

from setuptools import Distribution, setup
from setuptools.command.build_py import build_py

ROOT = pathlib.Path(__file__).resolve().parent


class CMakeBuildPy(build_py):
    def run(self):
        super().run()
        build = ROOT / "build" / "pip"
        stage = build / "stage"
        configure = [
            "cmake", "-S", str(ROOT), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
            "-DMRTASIM_BUILD_TESTS=OFF", "-DMRTASIM_BUILD_BENCH=OFF", "-DMRTASIM_MPI=OFF",
            "-DMRTASIM_PYTHON=ON", f"-DPython3_EXECUTABLE={sys.executable}",
            # The package is the prefix's mrtasim/, its libraries below it.
            "-DCMAKE_INSTALL_LIBDIR=mrtasim/lib", "-DMRTASIM_PYTHON_INSTALL_DIR=.",
        ]
        subprocess.run(configure, check=True)
        jobs = str(os.cpu_count() or 1)
        subprocess.run(["cmake", "--build", str(build), "-j", jobs], check=True)
        shutil.rmtree(stage, ignore_errors=True)
        subprocess.run(["cmake", "--install", str(build), "--prefix", str(stage)], check=True)
        target = pathlib.Path(self.build_lib) / "mrtasim"
        # The links of the library's versioned names stay links, and the
        # CMake package (for C++ builds) stays out of a Python wheel.
        shutil.copytree(stage / "mrtasim", target, symlinks=True, dirs_exist_ok=True,
                        ignore=shutil.ignore_patterns("cmake", "__pycache__"))


class BinaryDistribution(Distribution):
    def has_ext_modules(self):
        return True  # a platform wheel: the package holds compiled code


setup(cmdclass={"build_py": CMakeBuildPy}, distclass=BinaryDistribution)
