"""Normals from the package equal clps-infer's on the same input (lstsq, robust, unet4d); the
progress callback, interruption and the errors of estimate()."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import clps

from conftest import read_npy


def cli_normals(tool, folder, out, *args):
    tool("clps-infer", folder, "-o", out, *args)
    return read_npy(out / "normal.npy")


@pytest.mark.parametrize("method", ["lstsq", "robust"])
def test_classical_normals_equal_clps_infer(tool, sphere_folder, tmp_path, method):
    expected = cli_normals(tool, sphere_folder, tmp_path / "cli", "--method", method)
    got = clps.estimate(clps.load(sphere_folder), method)
    assert got.dtype == np.float32 and got.shape == (16, 16, 3)
    assert np.array_equal(got, expected)


def test_unet4d_normals_equal_clps_infer_and_progress_is_reported(tool, sphere_folder, tmp_path):
    # The shipped model on a 16 x 16 object with K_test = 3 (rotations off the pixel grid too) and
    # 8 x 8 tiles: several tiles per rotation, every step of the fully-convolutional path.
    expected = cli_normals(tool, sphere_folder, tmp_path / "cli", "--method", "unet4d", "--k-test", "3", "--tile", "8")
    calls = []
    got = clps.estimate(clps.load(sphere_folder), "unet4d", k_test=3, tile=8, model=clps.DEFAULT_MODEL,
                        progress=lambda done, total: calls.append((done, total)))
    assert np.array_equal(got, expected)
    total = calls[-1][1]
    assert total > 3 and calls == [(i + 1, total) for i in range(total)]


def test_an_exception_in_the_progress_callback_stops_the_estimate(sphere_folder):
    obj = clps.load(sphere_folder)

    class Stop(Exception):
        pass

    def stop(done, total):
        raise Stop(f"{done}/{total}")

    with pytest.raises(Stop, match="^1/"):
        clps.estimate(obj, "unet4d", k_test=1, tile=8, progress=stop)
    # The device and its context stay usable.
    assert clps.estimate(obj, "unet4d", k_test=1, tile=8).shape == (16, 16, 3)


def test_ctrl_c_interrupts_unet4d(tmp_path):
    # A child process estimating a large object with no progress callback gets SIGINT: the
    # estimator's tile loop checks for signals, so KeyboardInterrupt arrives within a tile.
    script = textwrap.dedent("""
        import sys, time, clps
        warm = clps.render_scene(seed=1, size=8, shape="sphere", lights=24).input()
        clps.estimate(warm, "unet4d", k_test=1, tile=4)  # the kernels of these settings built first
        obj = clps.render_scene(seed=1, size=64, shape="sphere", lights=24).input()
        print("started", flush=True)
        t = time.time()
        try:
            clps.estimate(obj, "unet4d", k_test=12, tile=4)
        except KeyboardInterrupt:
            print(f"interrupted after {time.time() - t:.1f} s", flush=True)
            sys.exit(3)
        print("finished", flush=True)
    """)
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "started", child.stderr.read()
        time.sleep(1.0)
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=120)
    finally:
        child.kill()
    assert child.returncode == 3, out + err
    assert out.startswith("interrupted after")


def test_estimate_errors(sphere_folder, tmp_path):
    obj = clps.load(sphere_folder)
    with pytest.raises(clps.InputError, match="unknown method 'nope'"):
        clps.estimate(obj, "nope")
    with pytest.raises(clps.InputError, match="no such model file"):
        clps.estimate(obj, "unet4d", model=tmp_path / "none.safetensors")
    not_model = os.path.join(os.path.dirname(__file__), "..", "..", "tests", "fixtures", "numpy_sample.safetensors")
    with pytest.raises(clps.InputError, match="numpy_sample.safetensors"):
        clps.estimate(obj, "unet4d", model=not_model)
    with pytest.raises(clps.InputError, match="heat-map decoding .median.: expected com or log-parabola"):
        clps.estimate(obj, "unet4d", decoder="median")
    with pytest.raises(clps.InputError, match="k_test"):
        clps.estimate(obj, "unet4d", k_test=0)
    with pytest.raises(clps.DeviceError, match="no-such-device"):
        clps.estimate(obj, "unet4d", device="no-such-device")
    coplanar = clps.from_arrays(np.ones((3, 2, 2), np.float32), [[0, 0, 1], [0, 0, 1], [0, 0, 1]])
    with pytest.raises(clps.InputError, match="coplanar"):
        clps.estimate(coplanar, "lstsq")


def test_scores_equal_clps_infer_stats(tool, sphere_folder, tmp_path):
    import json
    tool("clps-infer", sphere_folder, "-o", tmp_path / "cli")
    stats = json.loads((tmp_path / "cli" / "stats.json").read_text())["stats"]
    obj = clps.load(sphere_folder)
    errors = clps.angular_error(clps.estimate(obj), obj.normals, obj.mask)
    assert errors.shape == (16, 16) and (errors[~obj.mask] == -1).all()
    assert clps.error_stats(errors) == stats
    clps.write_error_png(str(tmp_path / "error.png"), errors)
    clps.write_normal_png(str(tmp_path / "normal.png"), clps.estimate(obj), obj.mask)
    assert (tmp_path / "error.png").read_bytes() == (tmp_path / "cli" / "error.png").read_bytes()
    assert (tmp_path / "normal.png").read_bytes() == (tmp_path / "cli" / "normal.png").read_bytes()
    with pytest.raises(clps.InputError, match=r"truth: 3 x 2, expected 16 x 16"):
        clps.angular_error(obj.normals, np.ones((2, 3, 3)))


def test_ballpng_least_squares_error_is_the_clis(tool, diligent, tmp_path):
    folder = diligent("ballPNG")
    r = tool("clps-infer", folder, "-o", tmp_path / "cli")
    obj = clps.load(folder)
    normals = clps.estimate(obj, "lstsq")
    assert np.array_equal(normals, read_npy(tmp_path / "cli" / "normal.npy"))
    stats = clps.error_stats(clps.angular_error(normals, obj.normals, obj.mask))
    assert f"mean {stats['mean_deg']:.2f} deg" in r.stdout
    assert round(stats["mean_deg"], 2) == 4.29


@pytest.mark.skipif(not os.environ.get("CLPS_SLOW_TESTS"),
                    reason="unet4d on the whole of ballPNG takes minutes per run; set CLPS_SLOW_TESTS=1")
def test_ballpng_unet4d_normals_equal_clps_infer(tool, diligent, tmp_path):
    folder = diligent("ballPNG")
    expected = cli_normals(tool, folder, tmp_path / "cli", "--method", "unet4d", "--k-test", "1")
    assert np.array_equal(clps.estimate(clps.load(folder), "unet4d", k_test=1), expected)
