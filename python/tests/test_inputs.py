"""Loading folders and building inputs from arrays: the same data and the same refusals as the tools."""

import os

import numpy as np
import pytest

import clps


def test_error_classes_are_value_and_runtime_errors():
    assert issubclass(clps.InputError, ValueError) and issubclass(clps.InputError, clps.Error)
    assert issubclass(clps.DeviceError, RuntimeError) and issubclass(clps.DeviceError, clps.Error)
    assert not issubclass(clps.InputError, RuntimeError)


def test_load_reads_the_folder_the_renderer_wrote(sphere_folder):
    obj = clps.load(sphere_folder)
    assert (obj.width, obj.height, obj.num_lights) == (16, 16, 20)
    assert obj.images.dtype == np.float32 and obj.images.shape == (20, 16, 16)
    assert obj.lights.shape == (20, 3) and np.allclose(np.linalg.norm(obj.lights, axis=1), 1, atol=1e-6)
    assert obj.mask.dtype == np.bool_ and 100 < obj.mask.sum() < 16 * 16
    assert obj.normals.shape == (16, 16, 3)
    assert obj.image_numbers == list(range(1, 21))
    assert clps.load(sphere_folder, ground_truth=False).normals is None
    assert clps.load(sphere_folder, drop_first=5).num_lights == 15
    assert clps.load(sphere_folder, light_subset="even:6").image_numbers != list(range(1, 7))


def quantised(scene):
    # What writeDiligentFolder stores: 16-bit PNGs of round(value * 65535).
    return np.round(np.clip(scene.images, 0, 1) * 65535).astype(np.uint16)


def test_arrays_of_a_files_pixels_give_the_files_input(sphere_folder, tmp_path):
    scene = clps.render_scene(seed=3, size=20, shape="sphere", lights=12, cap=50, colour=True,
                              min_intensity=0.5, max_intensity=2)
    scene.save(str(tmp_path / "s"))
    from_files = clps.load(tmp_path / "s")
    # The lights as the files hold them (six decimals), parsed as the library parses them (strtod).
    lights = np.loadtxt(tmp_path / "s" / "light_directions.txt").astype(np.float32)
    intensities = np.loadtxt(tmp_path / "s" / "light_intensities.txt").astype(np.float32)
    from_arrays = clps.from_arrays(quantised(scene), lights, intensities, scene.mask, scene.normals)
    # Bit for bit: the same conversion (OpenCV's), division by the intensity and grey reduction.
    assert np.array_equal(from_arrays.images, from_files.images)
    assert np.array_equal(from_arrays.lights, from_files.lights)
    assert np.array_equal(from_arrays.mask, from_files.mask)


def test_requantise_reads_as_the_export_it_simulates(tmp_path):
    scene = clps.render_scene(seed=5, size=20, shape="sphere", lights=12, cap=50, colour=True)
    scene.save(str(tmp_path / "s"))
    lights = np.loadtxt(tmp_path / "s" / "light_directions.txt").astype(np.float32)
    intensities = np.loadtxt(tmp_path / "s" / "light_intensities.txt").astype(np.float32)
    # The 16-bit files as the loader reads them, then each channel exposed and stored at 8 bits
    # (round half away from zero, as the library rounds).
    read = quantised(scene).astype(np.float32) * np.float32(1 / 65535)
    for spec, exposure in (("8", 1.0), ("8:0.3", 0.3)):
        export = np.floor(np.clip(read.astype(np.float64) * exposure, 0, 1) * 255 + 0.5).astype(np.uint8)
        expected = clps.from_arrays(export, lights, intensities, scene.mask)
        assert np.array_equal(clps.load(tmp_path / "s", requantise=spec).images, expected.images), spec
    assert not np.array_equal(clps.load(tmp_path / "s", requantise="8").images, clps.load(tmp_path / "s").images)
    with pytest.raises(clps.InputError, match=r"--requantise '12'"):
        clps.load(tmp_path / "s", requantise="12")
    with pytest.raises(clps.InputError, match=r"s: --requantise 8:1e-9 rounds every image to black"):
        clps.load(tmp_path / "s", requantise="8:1e-9")


def test_array_forms_and_dtypes():
    rng = np.random.default_rng(1)
    grey = rng.random((4, 5, 6), dtype=np.float32)
    lights = np.array([[0, 0, 1], [0.5, 0, 0.866], [0, 0.5, 0.866], [-0.5, 0, 0.866]])
    obj = clps.from_arrays(grey, lights)
    assert np.array_equal(obj.images, grey) and obj.mask.all() and obj.normals is None
    rgb = np.repeat(grey[..., None], 3, axis=3)
    assert np.allclose(clps.from_arrays(rgb, lights).images, grey, rtol=1e-6)
    assert np.allclose(clps.from_arrays(grey, lights, intensities=[2, 2, 2, 2]).images, grey / 2, rtol=1e-6)
    u8 = (grey * 255).astype(np.uint8)
    assert np.allclose(clps.from_arrays(u8, lights).images, u8 / 255, rtol=1e-6)
    u16 = (grey * 65535).astype(np.uint16)
    assert np.allclose(clps.from_arrays(u16, lights).images, u16 / 65535, rtol=1e-6)
    assert np.array_equal(clps.from_arrays(u16.astype(">u2"), lights).images, clps.from_arrays(u16, lights).images)
    assert np.allclose(clps.from_arrays(grey.astype(np.float64), lights).images, grey)
    # A non-contiguous view is read as numpy indexes it.
    assert np.array_equal(clps.from_arrays(grey[:, ::-1, :], lights).images, grey[:, ::-1, :])


def test_a_non_unit_direction_is_normalised_with_a_warning():
    with pytest.warns(UserWarning, match="lights:2: warning: light direction has length 2"):
        obj = clps.from_arrays(np.ones((3, 2, 2), np.float32), [[0, 0, 1], [0, 0, 2], [0, 0.6, 0.8]])
    assert np.allclose(obj.lights[1], [0, 0, 1])


GOOD = dict(images=np.ones((3, 4, 5), np.float32), lights=np.array([[0, 0, 1], [0.6, 0, 0.8], [0, 0.6, 0.8]]))


@pytest.mark.parametrize("change, message", [
    (dict(images=np.ones((3, 4, 5), np.int32)), "images: dtype int32 is not supported"),
    (dict(images=np.ones((3, 4, 5), np.complex64)), "images: dtype complex64 is not supported"),
    (dict(images=np.ones((3, 4, 5, 4), np.float32)), r"images: shape \(3, 4, 5, 4\); expected \[L, H, W\]"),
    (dict(images=np.ones((4, 5), np.float32)), r"images: shape \(4, 5\); expected"),
    (dict(images=np.ones((0, 4, 5), np.float32), lights=np.zeros((0, 3))), "holds no pixel"),
    (dict(lights=np.ones((2, 3))), r"lights: shape \(2, 3\); expected \(3, 3\)"),
    (dict(lights=np.ones((3, 2))), r"lights: shape \(3, 2\); expected \(3, 3\)"),
    (dict(lights=np.array([["a", "b", "c"]] * 3)), "lights: dtype <U1 is not numeric"),
    (dict(lights=np.array([[0, 0, 1], [0, 0, 0], [0, 1, 1]])), "lights:2: light direction is the zero vector"),
    (dict(lights=np.array([[0, 0, 1], [0, 0, 1], [0, 1, -1]])), r"lights:3: light direction has z <= 0"),
    (dict(lights=np.array([[0, 0, 1], [np.nan, 0, 1], [0, 1, 1]])), "lights:2: light direction is not finite"),
    (dict(intensities=[1, -1, 1]), "intensities:2: light intensity must be a positive number"),
    (dict(intensities=[1, 1e-40, 1]), r"intensities:2: light intensity \S+ is below 1e-30 \(too small to divide by\)"),
    (dict(intensities=np.ones((3, 2))), r"intensities: shape \(3, 2\); expected \(3, 3\)"),
    (dict(intensities=[1, 1]), r"intensities: shape \(2,\); expected \(3,\)"),
    (dict(mask=np.zeros((4, 5))), "mask: the mask is empty"),
    (dict(mask=np.ones((5, 4))), r"mask: shape \(5, 4\); expected \(4, 5\)"),
    (dict(normals=np.zeros((4, 5, 3))), "normals is zero at every pixel of the mask"),
    (dict(normals=np.ones((4, 5))), r"normals: shape \(4, 5\); expected \(4, 5, 3\)"),
    (dict(normals=np.full((4, 5, 3), np.nan)), "normals: non-finite normal at row 0, column 0"),
    (dict(images=np.full((3, 4, 5), np.inf, np.float32)), r"images\[0\]: non-finite value \(NaN or infinity\) at row 0, column 0"),
    (dict(intensities=[1e-30, 1, 1], images=np.full((3, 4, 5), 1e10, np.float32)),
     r"images\[0\]: pixel 0 divided by its light's intensity is not a finite float"),
])
def test_bad_arrays_raise_input_errors_naming_the_argument(change, message):
    args = {**GOOD, **change}
    with pytest.raises(clps.InputError, match=message):
        clps.from_arrays(**args)


def test_bad_folders_raise_the_tools_messages(tmp_path, sphere_folder):
    with pytest.raises(clps.InputError, match="not a folder"):
        clps.load(tmp_path / "missing")
    with pytest.raises(ValueError, match="neither a DiLiGenT folder"):
        clps.load(tmp_path)
    broken = tmp_path / "broken"
    broken.mkdir()
    for f in os.listdir(sphere_folder):
        os.symlink(sphere_folder / f, broken / f)
    (broken / "light_directions.txt").unlink()
    (broken / "light_directions.txt").write_text("0 0 1\n")
    with pytest.raises(clps.InputError, match=r"light_directions.txt:1: 1 light directions for 20 images"):
        clps.load(broken)
    with pytest.raises(clps.InputError, match="cannot drop image 30"):
        clps.load(sphere_folder, drop=[30])
    with pytest.raises(clps.InputError, match="--light-subset"):
        clps.load(sphere_folder, light_subset="even:2")


def test_device_selectors(monkeypatch):
    devs = clps.devices()
    assert devs and all(d.index == i for i, d in enumerate(devs))
    chosen = clps.select_device()
    assert chosen.reason and chosen.label
    assert clps.select_device(0).index == clps.select_device(np.int64(0)).index == 0
    assert clps.select_device(devs[-1].label.upper()).index == devs[-1].index  # substrings, any case
    monkeypatch.setenv("CLPS_DEVICE", str(devs[-1].index))
    assert clps.select_device().reason == f"CLPS_DEVICE={devs[-1].index}"
    assert clps.select_device(0).index == 0  # the argument wins over the environment
    with pytest.raises(clps.DeviceError, match="no-such-device"):
        clps.select_device("no-such-device")
    with pytest.raises(RuntimeError):
        clps.select_device(99)
    with pytest.raises(clps.InputError):
        clps.select_device(1.5)
