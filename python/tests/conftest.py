"""Fixtures of the Python package's tests (run by scripts/test.sh in a fresh virtual environment).

The tools the tests compare against are the built ones: $CLPS_BUILD_DIR (default build/ of the
repository); DiLiGenT objects come from $CLPS_DILIGENT_DIR (default ../shared/data/diligent), as
for the C++ tests. A test whose tool or data is missing is skipped, saying which.
"""

import os
import pathlib
import subprocess

import numpy as np
import pytest

import clps

REPO = pathlib.Path(__file__).resolve().parents[2]


def build_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("CLPS_BUILD_DIR") or REPO / "build")


def diligent_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("CLPS_DILIGENT_DIR") or REPO.parent / "shared" / "data" / "diligent")


@pytest.fixture
def tool():
    """tool(name, *args): runs a built tool, returns its CompletedProcess (skips when not built)."""

    def run(name, *args, check=True):
        exe = build_dir() / name
        if not exe.exists():
            pytest.skip(f"{exe} not built (set CLPS_BUILD_DIR to the tools' build folder)")
        r = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, timeout=600)
        if check and r.returncode != 0:
            raise AssertionError(f"{name} exited {r.returncode}:\n{r.stdout}\n{r.stderr}")
        return r

    return run


@pytest.fixture
def diligent():
    """diligent(name): the folder of a DiLiGenT object (skips when absent)."""

    def find(name):
        d = diligent_dir() / name
        if not (d / "filenames.txt").exists():
            pytest.skip(f"DiLiGenT object {name} not found under {diligent_dir()} (set CLPS_DILIGENT_DIR)")
        return d

    return find


@pytest.fixture(scope="session")
def sphere_folder(tmp_path_factory):
    """A small rendered sphere in the DiLiGenT layout (16 x 16, 20 specular lights, ground truth):
    small because unet4d evaluates about 50 pixels a second on a busy 2-core machine."""
    folder = tmp_path_factory.mktemp("scenes") / "sphere"
    clps.render_scene(seed=7, size=16, shape="sphere", material="specular", lights=20, cap=60).save(str(folder))
    return folder


def read_npy(path) -> np.ndarray:
    return np.load(str(path))
