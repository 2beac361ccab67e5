"""clps: calibrated photometric stereo, numpy in, numpy out.

The same library and OpenCL kernels as the command-line tools (clps-infer, clps-render,
clps-integrate): the same inputs are refused with the same messages, and the same inputs give the
same normals. docs/python.md has a worked example.

    import clps
    obj = clps.load("DiLiGenT/ballPNG")                 # an object folder (docs/inputs.md)
    normals = clps.estimate(obj, "unet4d")              # float32 [H, W, 3]
    errors = clps.angular_error(normals, obj.normals, obj.mask)
    print(clps.error_stats(errors)["mean_deg"])

Errors: clps.InputError (a ValueError) for bad input, clps.DeviceError (a RuntimeError) for
OpenCL problems; both derive from clps.Error.
"""

from __future__ import annotations

import os
import warnings
from typing import Callable, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

from . import _clps
from ._clps import (  # noqa: F401  (re-exported)
    Device,
    DeviceError,
    Error,
    Input,
    InputError,
    Scene,
    Surface,
    albedo,
    angular_error,
    devices,
    error_stats,
    select_device,
    write_error_png,
    write_normal_png,
)

__all__ = [
    "DEFAULT_MODEL", "Device", "DeviceError", "Error", "Input", "InputError", "Scene", "Surface",
    "albedo", "angular_error", "devices", "error_stats", "estimate", "from_arrays", "integrate", "load",
    "render_scene", "select_device", "write_error_png", "write_normal_png",
]

#: The model shipped with the package (the repository's models/clps-default.safetensors,
#: docs/model-card.md); estimate(method="unet4d") uses it unless `model` or $CLPS_MODEL says otherwise.
DEFAULT_MODEL = os.path.join(os.path.dirname(__file__), "models", "clps-default.safetensors")

DeviceSelector = Union[None, int, str, Device]


def _warn(obj: Input) -> Input:
    # The tools print these on stderr (e.g. a light direction that was not unit and was normalised).
    for w in obj.warnings:
        warnings.warn(w, stacklevel=3)
    return obj


def load(folder: Union[str, os.PathLike], *, drop_first: int = 0, drop: Sequence[int] = (),
         flip_gt_y: bool = False, ground_truth: bool = True, light_subset: str = "all",
         requantise: str = "none") -> Input:
    """Reads an object folder, DiLiGenT or generic layout (docs/inputs.md), as clps-infer does.

    drop_first, drop (1-based image positions), flip_gt_y, light_subset ("even:N", "first:N",
    "A,B,C", "all") and requantise ("BITS" or "BITS:EXPOSURE", e.g. "8:0.3"; "none") are
    clps-infer's --drop-first, --drop, --flip-gt-y, --light-subset and --requantise;
    ground_truth=False is --no-gt. Raises InputError with the tools' message (naming the file and
    line) for anything the tools refuse.
    """
    return _warn(_clps._load(os.fspath(folder), drop_first, list(drop), flip_gt_y, ground_truth, light_subset,
                             requantise))


def from_arrays(images: npt.ArrayLike, lights: npt.ArrayLike, intensities: Optional[npt.ArrayLike] = None,
                mask: Optional[npt.ArrayLike] = None, normals: Optional[npt.ArrayLike] = None, *,
                name: str = "arrays") -> Input:
    """Builds an input from arrays, checked as the tools check files.

    images       [L, H, W] (grey) or [L, H, W, 3] (RGB); uint8 or uint16 (fractions of full scale,
                 as in 8- and 16-bit files) or float32/float64 (as stored, as in EXR files)
    lights       [L, 3] directions, x right, y up, z toward the camera (normalised with a warning
                 when not unit; z <= 0 or zero is an error)
    intensities  [L] or [L, 3] (R, G, B), all positive; None: 1
    mask         [H, W], non-zero = inside; None: every pixel
    normals      [H, W, 3] ground truth; None: none

    The images are divided by the intensities and reduced to grey as when read from files, so an
    array holding a file's pixels gives the same Input as clps.load. Raises InputError naming
    the argument for a wrong dtype, shape or value.
    """
    return _warn(_clps._from_arrays(images, lights, intensities, mask, normals, name))


def estimate(input: Input, method: str = "lstsq", *, device: DeviceSelector = None,
             model: Optional[Union[str, os.PathLike]] = None, k_test: int = 12,
             decoder: str = "log-parabola", tile: int = 24, per_patch: bool = False,
             robust_dark: float = 0.25, robust_bright: float = 0.10,
             progress: Optional[Callable[[int, int], None]] = None) -> npt.NDArray[np.float32]:
    """Surface normals of `input`, float32 [H, W, 3], unit inside the mask, zero outside.

    method "lstsq" (Woodham's least squares), "robust" (least squares without each pixel's
    darkest robust_dark and brightest robust_bright fraction) or "unet4d" (the network: `model`, a
    weights file, default $CLPS_MODEL else DEFAULT_MODEL; k_test rotations averaged; decoder
    "log-parabola" or "com"; tile: output pixels per tile side; per_patch: the slower per-patch
    path). The same normals as clps-infer with the same options, bit for bit.

    unet4d runs on an OpenCL device: `device` (an index, a name substring or a Device), else
    $CLPS_DEVICE, else the first GPU, else the first device. progress(done, total) is called after
    each tile; raising in it stops the estimate, and so does Ctrl-C (KeyboardInterrupt). Other
    Python threads run while the device works (the GIL is released).
    """
    if model is not None:
        model = os.fspath(model)
    return _clps._estimate(input, method, device, model, k_test, decoder, tile, per_patch, robust_dark,
                           robust_bright, progress)


def render_scene(*, seed: int = 1, size: int = 256, shape: str = "random", material: str = "mixed",
                 lights: int = 96, cap: float = 0, jitter: float = 0,
                 light_file: Optional[Union[str, os.PathLike]] = None, min_intensity: float = 1,
                 max_intensity: float = 1, colour: bool = False, shadows: bool = True,
                 interreflections: bool = True, saturation: bool = True, ambient: float = 0,
                 bits: int = 16, full_well: float = 0, read_noise: float = 0,
                 calibration_error: float = 0, intensity_error: float = 0, threads: int = 0) -> Scene:
    """Renders one synthetic scene, as `clps-render scene` does with the same options (docs/samples.md).

    shape "random", "sphere", "turtle" or "bowl"; material "diffuse", "specular", "metallic",
    "glossy", "mixed" or "lambertian"; lights uniform over the hemisphere, or within `cap` degrees
    of the view axis, or read from light_file; shadows=False, interreflections=False and
    saturation=False are --no-shadows, --no-interreflections and --no-saturation. The Scene holds
    the images, lights, intensities, mask and true normals as arrays; Scene.input() is the
    object ready for estimate(), Scene.save(folder) writes it in the DiLiGenT layout.
    """
    o = _clps._SceneOptions()
    o.seed, o.size, o.shape, o.material, o.lights = seed, size, shape, material, lights
    o.cap, o.jitter, o.light_file = cap, jitter, "" if light_file is None else os.fspath(light_file)
    o.min_intensity, o.max_intensity, o.colour = min_intensity, max_intensity, colour
    o.no_shadows, o.no_interreflections, o.no_saturation = not shadows, not interreflections, not saturation
    o.ambient, o.bits, o.full_well, o.read_noise = ambient, bits, full_well, read_noise
    o.calibration_error, o.intensity_error, o.threads = calibration_error, intensity_error, threads
    return _clps._render_scene(o)


def integrate(normals: npt.ArrayLike, mask: Optional[npt.ArrayLike] = None, *, method: str = "bilateral", k: float = 2.0,
              focal: Optional[float] = None, principal: Optional[Sequence[float]] = None,
              max_iterations: int = 150, tolerance: float = 1e-4) -> Surface:
    """Integrates a normal map [H, W, 3] into a surface (depth and mesh), as clps-integrate does.

    mask [H, W]: the pixels to integrate (None: all); pixels whose normal is shorter than 0.5 or
    not finite are left out either way. method "bilateral" (keeps depth steps; k its sharpness)
    or "poisson"; focal (pixels) for a perspective camera with its principal point (column, row),
    default the image centre (docs/integration.md). Returns a Surface: .depth, .points(),
    .mesh(), .save(folder).
    """
    return _clps._integrate(normals, mask, method, k, 0.0 if focal is None else float(focal),
                            [] if principal is None else [float(v) for v in principal],
                            max_iterations, tolerance)
