"""conftest.py: shared fixtures of the Python package's tests: where the test data and augurd are.

ctest sets PYTHONPATH to the build tree's Python folder, AUGUR_TEST_DATA_DIR to tests/data and
AUGURD to the daemon (tests/python/CMakeLists.txt); run by hand, the paths default to the
source tree and build/release.
"""
import json
import os
import pathlib

import pytest

SOURCE_DIR = pathlib.Path(__file__).resolve().parents[2]
DATA_DIR = pathlib.Path(os.environ.get("AUGUR_TEST_DATA_DIR", SOURCE_DIR / "tests" / "data"))
CASES = ["tiny_n2_m3", "rand_n4_m6_varlen", "sparse_n5_m4"]


def read_json(path):
    with open(path) as file:
        return json.load(file)


def neg_inf_for_null(values):
    """The reference files write -inf as null."""
    return [float("-inf") if value is None else value for value in values]


@pytest.fixture(params=CASES)
def reference_case(request):
    """One folder of tests/data/hmm: its model, sequences and expected results."""
    folder = DATA_DIR / "hmm" / request.param
    return {
        "name": request.param,
        "model_path": str(folder / "model.json"),
        "model": read_json(folder / "model.json"),
        "sequences": read_json(folder / "seqs.json"),
        "expected": read_json(folder / "expected.json"),
    }


@pytest.fixture
def data_dir():
    return DATA_DIR


@pytest.fixture
def augurd_path():
    path = os.environ.get("AUGURD", str(SOURCE_DIR / "build" / "release" / "server" / "augurd"))
    if not os.access(path, os.X_OK):
        pytest.skip(f"augurd not built ({path})")
    return path
