"""test_install.py: `cmake --install` puts the package where Debian's python3 finds it: the
configured destination is on /usr/bin/python3's sys.path, and a staged install imports on its own.
Skipped unless ctest gives the build directory (AUGUR_BUILD_DIR) and the configured paths."""
import os
import pathlib
import subprocess
import sys

import pytest

BUILD_DIR = os.environ.get("AUGUR_BUILD_DIR")
pytestmark = pytest.mark.skipif(not BUILD_DIR, reason="needs AUGUR_BUILD_DIR (run from ctest)")


def test_install_destination_is_on_debians_sys_path():
    prefix = os.environ["AUGUR_INSTALL_PREFIX"]
    destination = os.path.join(prefix, os.environ["AUGUR_PYTHON_INSTALL_DIR"])
    paths = subprocess.run(["/usr/bin/python3", "-c", "import sys; print('\\n'.join(sys.path))"],
                           capture_output=True, text=True, check=True,
                           env={"PATH": "/usr/bin:/bin"}).stdout.split("\n")
    assert os.path.normpath(destination) in [os.path.normpath(p) for p in paths if p]


def test_a_staged_install_imports_without_the_build_tree(tmp_path):
    subprocess.run(["cmake", "--install", BUILD_DIR, "--component", "python", "--prefix",
                    str(tmp_path)], check=True, capture_output=True)
    installed = tmp_path / os.environ["AUGUR_PYTHON_INSTALL_DIR"]
    assert (installed / "augur" / "__init__.py").is_file()
    script = ("import augur; print(augur.__file__); "
              "print(augur.HMM([1.0], [[1.0]], [[0.5, 0.5]]).score([0, 1]))")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            check=True, cwd=tmp_path, env={"PYTHONPATH": str(installed),
                                                           "PATH": "/usr/bin:/bin"})
    module_file, score = result.stdout.split()
    assert pathlib.Path(module_file).is_relative_to(installed)
    assert float(score) == pytest.approx(2 * -0.6931471805599453, abs=1e-15)
