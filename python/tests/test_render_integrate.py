"""Rendering scenes to arrays (clps-render scene) and integrating normals (clps-integrate)."""

import json

import numpy as np
import pytest

import clps

from conftest import read_npy


def test_render_scene_gives_arrays():
    s = clps.render_scene(seed=2, size=32, shape="turtle", lights=10, colour=True)
    assert s.images.shape == (10, 32, 32, 3) and s.images.dtype == np.float32
    assert 0 <= s.images.min() and s.images.max() <= 1
    assert s.lights.shape == (10, 3) and s.intensities.shape == (10, 3)
    assert s.mask.shape == (32, 32) and s.mask.any()
    n = s.normals[s.mask]
    assert np.allclose(np.linalg.norm(n, axis=1), 1, atol=1e-5)
    obj = s.input()
    assert obj.num_lights == 10 and np.array_equal(obj.mask, s.mask)
    # Least squares on a rendered scene is a few degrees off (specular, shadows), not broken.
    err = clps.error_stats(clps.angular_error(clps.estimate(obj), obj.normals, obj.mask))
    assert 0 < err["mean_deg"] < 30


def test_render_scene_writes_what_clps_render_writes(tool, tmp_path):
    args = dict(seed=11, size=16, shape="bowl", material="metallic", lights=8, cap=40)
    tool("clps-render", "scene", tmp_path / "cli", "--seed", 11, "--size", 16, "--shape", "bowl", "--material",
         "metallic", "--lights", 8, "--cap", 40)
    clps.render_scene(**args).save(str(tmp_path / "py"))
    for f in ["filenames.txt", "light_directions.txt", "light_intensities.txt", "mask.png", "001.png", "008.png"]:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f


@pytest.mark.parametrize("kwargs, message", [
    (dict(lights=0), "--lights must be >= 1"),
    (dict(size=4), "--size must be 8 to 4096"),
    (dict(shape="cube"), "unknown shape 'cube'"),
    (dict(material="wood"), "wood"),
    (dict(bits=12), "--bits must be 8 or 16"),
    (dict(min_intensity=2, max_intensity=1), "--min-intensity 2.000000 is above --max-intensity 1.000000"),
])
def test_bad_scene_options_raise(kwargs, message):
    with pytest.raises(clps.InputError, match=message):
        clps.render_scene(size=kwargs.pop("size", 16), **kwargs)


def test_save_refuses_an_existing_folder(tmp_path):
    with pytest.raises(clps.InputError):
        clps.render_scene(size=8, lights=3).save(str(tmp_path))


def test_integrate_equals_clps_integrate(tool, sphere_folder, tmp_path):
    obj = clps.load(sphere_folder)
    normals = clps.estimate(obj)
    np.save(tmp_path / "normals.npy", normals)
    tool("clps-integrate", tmp_path / "normals.npy", "-o", tmp_path / "cli")
    surface = clps.integrate(normals)
    assert np.array_equal(surface.depth, read_npy(tmp_path / "cli" / "depth.npy"), equal_nan=True)
    assert surface.depth.shape == (16, 16) and np.isnan(surface.depth[~obj.mask]).all()
    assert surface.components == 1 and surface.iterations >= 1
    mesh = surface.mesh()
    summary = json.loads((tmp_path / "cli" / "depth.json").read_text())
    assert len(mesh["vertices"]) == summary["mesh"]["vertices"] == obj.mask.sum()
    assert len(mesh["faces"]) == summary["mesh"]["faces"]
    assert mesh["faces"].dtype == np.int32 and mesh["faces"].max() < len(mesh["vertices"])
    assert mesh["grey"] is None
    points = surface.points()
    assert np.array_equal(points[obj.mask], mesh["vertices"])
    surface.save(str(tmp_path / "py"))
    assert (tmp_path / "py" / "mesh.ply").read_bytes() == (tmp_path / "cli" / "mesh.ply").read_bytes()
    coloured = surface.mesh(albedo=clps.albedo(obj, normals))
    assert coloured["grey"].dtype == np.uint8 and coloured["grey"].max() == 255


def test_integrate_options_and_errors():
    s = clps.render_scene(seed=1, size=24, shape="sphere", lights=4)
    poisson = clps.integrate(s.normals, s.mask, method="poisson")
    assert poisson.iterations == 1
    persp = clps.integrate(s.normals, s.mask, focal=100.0, principal=(11.5, 11.5))
    assert np.isfinite(persp.depth[s.mask]).all() and (persp.depth[s.mask] < 0).all()
    with pytest.raises(clps.InputError, match="poisson"):
        clps.integrate(s.normals, method="spline")
    with pytest.raises(clps.InputError, match=r"normals: expected an \[H, W, 3\] array"):
        clps.integrate(s.normals[..., :2])
    with pytest.raises(clps.InputError, match="principal needs focal"):
        clps.integrate(s.normals, principal=(1, 2))
    with pytest.raises(clps.InputError, match="mask"):
        clps.integrate(s.normals, np.ones((3, 3)))
