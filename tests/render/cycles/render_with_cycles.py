"""Renders a mesh scene of clps' renderer with Blender's Cycles, as the independent reference of
tests/render/test_cycles_agreement.cpp (docs/renderer.md, "Checked against Cycles").

    blender -b --factory-startup --python render_with_cycles.py -- job.json

The job (JSON) describes the scene in clps' conventions: orthographic camera looking down -z,
x right, y up, one unit = one pixel, pixel (r, c) centred at x = c - (W-1)/2, y = (H-1)/2 - r;
lights directional, unit direction toward the light, a pixel's value per unit intensity being
pi * f * max(0, n.l). A Sun lamp of strength pi W/m^2 and angle 0 gives exactly that unit.

    {"width": W, "height": H, "seed": s, "threads": 0 (all cores),
     "bounces": [2, 0],                      one image set per entry: Cycles' max bounces
     "samples": [512, 4],                    samples per pixel for each entry (or one number)
     "lights": [[lx, ly, lz], ...],          one render per light, only that sun enabled
     "objects": [{"ply": path, "matrix": [16 numbers, row-major world-from-file],
                  "material": {"type": "lambertian", "base": [r, g, b]} or
                              {"type": "principled", "base": [...], "metallic", "specular",
                               "specular_tint", "roughness", "sheen", "sheen_tint",
                               "clearcoat", "clearcoat_roughness"}}],
     "output": folder}

Writes into the folder: cycles.npy, float32 [len(bounces)][L][H][W] (channel R; the tests' materials
are grey), normals.npy, float32 [H][W][3] (Cycles' shading normal at each pixel centre, 0 where
nothing is hit), cycles.json (Blender's version, seconds per render). Rows are top first.

Python's standard library only (Debian's Blender has no numpy). The PLY reader is this file's own
(Blender 3.4's importer ignores normals): ASCII or binary little-endian, triangles or polygons,
per-vertex normals nx ny nz used as custom split normals, so Cycles interpolates exactly the
normals the file carries (a file whose corners are separate vertices gives per-corner normals).
"""
import json
import math
import os
import struct
import sys
import time

import bpy
from mathutils import Matrix, Vector

PLY_TYPES = {"char": "b", "int8": "b", "uchar": "B", "uint8": "B", "short": "h", "int16": "h",
             "ushort": "H", "uint16": "H", "int": "i", "int32": "i", "uint": "I", "uint32": "I",
             "float": "f", "float32": "f", "double": "d", "float64": "d"}


def read_ply(path):
    """(positions, normals or None, faces) of a PLY file."""
    data = open(path, "rb").read()
    end = data.index(b"end_header") + len(b"end_header")
    end = data.index(b"\n", end) + 1
    lines = data[:end].decode("ascii").splitlines()
    if not lines or lines[0].strip() != "ply":
        raise ValueError(path + ": not a PLY file")
    fmt, elements = None, []
    for line in lines[1:]:
        w = line.split()
        if not w or w[0] in ("comment", "obj_info"):
            continue
        if w[0] == "format":
            fmt = w[1]
        elif w[0] == "element":
            elements.append((w[1], int(w[2]), []))
        elif w[0] == "property":
            if w[1] == "list":
                elements[-1][2].append((w[4], PLY_TYPES[w[2]], PLY_TYPES[w[3]]))
            else:
                elements[-1][2].append((w[2], None, PLY_TYPES[w[1]]))
    if fmt not in ("ascii", "binary_little_endian"):
        raise ValueError(path + ": PLY format " + str(fmt) + " not read here")
    # A property is a scalar or a counted list; the two formats differ only in how they read one.
    if fmt == "ascii":
        tokens = data[end:].split()
        pos = 0

        def scalar(value_type):
            nonlocal pos
            pos += 1
            return float(tokens[pos - 1])

        def values(count_type, value_type):
            nonlocal pos
            k = int(tokens[pos])
            pos += 1 + k
            return [int(t) for t in tokens[pos - k:pos]]
    else:
        off = end

        def scalar(value_type):
            nonlocal off
            (v,) = struct.unpack_from("<" + value_type, data, off)
            off += struct.calcsize(value_type)
            return v

        def values(count_type, value_type):
            nonlocal off
            (k,) = struct.unpack_from("<" + count_type, data, off)
            off += struct.calcsize(count_type)
            v = list(struct.unpack_from("<%d%s" % (k, value_type), data, off))
            off += k * struct.calcsize(value_type)
            return v
    records = {}
    for name, count, props in elements:
        records[name] = [{pname: scalar(value_type) if count_type is None else values(count_type, value_type)
                          for pname, count_type, value_type in props} for _ in range(count)]
    verts = records.get("vertex", [])
    positions = [(v["x"], v["y"], v["z"]) for v in verts]
    normals = None
    if verts and all(k in verts[0] for k in ("nx", "ny", "nz")):
        normals = [(v["nx"], v["ny"], v["nz"]) for v in verts]
    faces = []
    for f in records.get("face", []):
        idx = f.get("vertex_indices", f.get("vertex_index"))
        if idx is None or len(idx) < 3 or any(i < 0 or i >= len(positions) for i in idx):
            raise ValueError(path + ": bad face " + str(f))
        faces.append(idx)
    if not faces:
        raise ValueError(path + ": no faces")
    return positions, normals, faces


def make_mesh_object(name, path, matrix):
    positions, normals, faces = read_ply(path)
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(positions, [], faces)
    mesh.validate(clean_customdata=False)
    for p in mesh.polygons:
        p.use_smooth = True
    if normals is not None:
        # Custom split normals: Cycles then uses them (Blender splits the mesh by loop normals
        # when auto smooth is on) and interpolates them barycentrically, normalised.
        if hasattr(mesh, "use_auto_smooth"):  # before Blender 4.1 custom normals need it
            mesh.use_auto_smooth = True
            mesh.auto_smooth_angle = math.pi
        mesh.normals_split_custom_set_from_vertices([Vector(n).normalized() for n in normals])
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    obj.matrix_world = Matrix([matrix[0:4], matrix[4:8], matrix[8:12], matrix[12:16]])
    # No terminator offsets: shadow rays leave the true surface, as in clps' renderer.
    obj.cycles.shadow_terminator_offset = 0.0
    obj.cycles.shadow_terminator_geometry_offset = 0.0
    return obj, len(faces)


def make_material(name, spec):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    base = list(spec["base"]) + [1.0]
    if spec["type"] == "lambertian":
        bsdf = nodes.new("ShaderNodeBsdfDiffuse")  # roughness 0: Lambert, base / pi
        bsdf.inputs["Color"].default_value = base
        bsdf.inputs["Roughness"].default_value = 0.0
    elif spec["type"] == "principled":
        if bpy.app.version >= (4, 0, 0):
            raise ValueError("Blender %s's Principled BSDF is v2; the inputs below are v1's (Blender 3.x)" % bpy.app.version_string)
        bsdf = nodes.new("ShaderNodeBsdfPrincipled")
        bsdf.distribution = "GGX"  # single scattering, as clps' specular lobe
        bsdf.subsurface_method = "BURLEY"
        values = {"Base Color": base, "Subsurface": 0.0, "Metallic": spec.get("metallic", 0.0),
                  "Specular": spec.get("specular", 0.5), "Specular Tint": spec.get("specular_tint", 0.0),
                  "Roughness": spec.get("roughness", 0.5), "Anisotropic": 0.0,
                  "Sheen": spec.get("sheen", 0.0), "Sheen Tint": spec.get("sheen_tint", 0.5),
                  "Clearcoat": spec.get("clearcoat", 0.0),
                  "Clearcoat Roughness": spec.get("clearcoat_roughness", 0.03), "Transmission": 0.0,
                  "Emission Strength": 0.0, "Alpha": 1.0}
        for key, value in values.items():
            bsdf.inputs[key].default_value = value
    else:
        raise ValueError("unknown material type " + str(spec["type"]))
    links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    return mat


def set_up_scene(job):
    scene = bpy.context.scene
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj, do_unlink=True)
    width, height = int(job["width"]), int(job["height"])
    render = scene.render
    render.engine = "CYCLES"
    render.resolution_x, render.resolution_y, render.resolution_percentage = width, height, 100
    render.pixel_aspect_x = render.pixel_aspect_y = 1.0
    render.film_transparent = False
    render.use_compositing = True
    render.use_sequencer = False
    render.threads_mode = "FIXED" if job.get("threads", 0) > 0 else "AUTO"
    if job.get("threads", 0) > 0:
        render.threads = int(job["threads"])
    cy = scene.cycles
    cy.device = "CPU"
    cy.seed = int(job.get("seed", 0))
    cy.use_animated_seed = False
    cy.use_adaptive_sampling = False
    cy.use_denoising = False
    cy.sample_clamp_direct = 0.0
    cy.sample_clamp_indirect = 0.0
    cy.blur_glossy = 0.0  # filter glossy off: the same equation, not a smoothed one
    cy.caustics_reflective = True
    cy.caustics_refractive = True
    cy.light_sampling_threshold = 0.0  # no probabilistic dropping of shadow rays
    cy.use_fast_gi = False
    cy.transmission_bounces = 0
    cy.transparent_max_bounces = 0
    cy.volume_bounces = 0
    # Every sample within 0.005 px of the pixel centre, as clps samples pixels (its edge pixels'
    # sub-samples aside, which the test leaves out). Not "BOX": Cycles gives a box width 1
    # whatever filter_width says.
    cy.pixel_filter_type = "GAUSSIAN"
    cy.filter_width = 0.01
    cy.film_exposure = 1.0
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.view_settings.use_curve_mapping = False
    scene.display_settings.display_device = "sRGB"

    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0, 0, 0, 1)
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world

    cam_data = bpy.data.cameras.new("ortho")
    cam_data.type = "ORTHO"
    cam_data.ortho_scale = float(max(width, height))  # the larger side: one unit per pixel
    cam_data.sensor_fit = "AUTO"
    cam_data.shift_x = cam_data.shift_y = 0.0
    cam_data.clip_start, cam_data.clip_end = 0.01, 1.0e6
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    cam.matrix_world = Matrix.Translation((0.0, 0.0, 1.0e4))  # looks down -z, y up
    scene.camera = cam

    triangles = 0
    for i, o in enumerate(job["objects"]):
        obj, n = make_mesh_object("mesh%d" % i, o["ply"], o.get("matrix", [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]))
        obj.data.materials.append(make_material("material%d" % i, o["material"]))
        triangles += n

    suns = []
    for i, l in enumerate(job["lights"]):
        light = bpy.data.lights.new("sun%d" % i, type="SUN")
        light.energy = math.pi  # W/m^2: a white Lambertian facing it reads 1
        light.angle = 0.0       # a point on the sky: hard shadows
        light.color = (1, 1, 1)
        light.cycles.cast_shadow = True
        light.cycles.max_bounces = 1024
        obj = bpy.data.objects.new("sun%d" % i, light)
        scene.collection.objects.link(obj)
        d = Vector(l).normalized()
        # A sun shines along its local -z: local +z toward the light.
        obj.matrix_world = Vector((0, 0, 1)).rotation_difference(d).to_matrix().to_4x4()
        suns.append(obj)

    # The compositor writes the linear image and the normal pass as 32-bit EXR files, read back below.
    scene.view_layers[0].use_pass_normal = True
    scene.use_nodes = True
    tree = scene.node_tree
    tree.nodes.clear()
    layers = tree.nodes.new("CompositorNodeRLayers")
    out = tree.nodes.new("CompositorNodeOutputFile")
    out.base_path = job["output"]
    out.format.file_format = "OPEN_EXR"
    out.format.color_depth = "32"
    out.format.exr_codec = "NONE"
    out.file_slots.clear()
    out.file_slots.new("image_")
    out.file_slots.new("normal_")
    tree.links.new(layers.outputs["Image"], out.inputs["image_"])
    tree.links.new(layers.outputs["Normal"], out.inputs["normal_"])
    composite = tree.nodes.new("CompositorNodeComposite")
    tree.links.new(layers.outputs["Image"], composite.inputs["Image"])
    return suns, triangles


def read_exr(path, width, height):
    """Rows top first, 4 channels per pixel (Blender's buffers start at the bottom row)."""
    img = bpy.data.images.load(path)
    img.colorspace_settings.name = "Non-Color"  # linear as written, no transform
    if tuple(img.size) != (width, height):
        raise ValueError("%s is %s, expected %dx%d" % (path, tuple(img.size), width, height))
    import array
    buf = array.array("f", [0.0]) * (width * height * 4)
    img.pixels.foreach_get(buf)
    bpy.data.images.remove(img)
    rows = [buf[(height - 1 - r) * width * 4:(height - r) * width * 4] for r in range(height)]
    return rows


def write_npy(path, shape, values):
    header = "{'descr': '<f4', 'fortran_order': False, 'shape': (%s), }" % "".join("%d, " % s for s in shape)
    header += " " * ((64 - (10 + len(header) + 1) % 64) % 64) + "\n"
    with open(path, "wb") as f:
        f.write(b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode("ascii"))
        f.write(struct.pack("<%df" % len(values), *values))


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(argv) != 1:
        raise SystemExit("usage: blender -b --factory-startup --python render_with_cycles.py -- job.json")
    job = json.load(open(argv[0]))
    width, height = int(job["width"]), int(job["height"])
    os.makedirs(job["output"], exist_ok=True)
    t0 = time.time()
    suns, triangles = set_up_scene(job)
    scene = bpy.context.scene
    values, normals, seconds, frame = [], None, [], 0
    samples = job["samples"] if isinstance(job["samples"], list) else [job["samples"]] * len(job["bounces"])
    for bounces, count in zip(job["bounces"], samples):
        cy = scene.cycles
        cy.samples = int(count)
        cy.max_bounces = cy.diffuse_bounces = cy.glossy_bounces = int(bounces)
        cy.min_light_bounces = int(bounces)  # no Russian roulette: less noise, the same mean
        for i in range(len(suns)):
            for k, s in enumerate(suns):
                s.hide_render = k != i
            frame += 1
            scene.frame_set(frame)
            t = time.time()
            bpy.ops.render.render(write_still=False)
            seconds.append(time.time() - t)
            rows = read_exr(os.path.join(job["output"], "image_%04d.exr" % frame), width, height)
            for row in rows:
                values.extend(row[0::4])
            if normals is None:
                normals = []
                for row in read_exr(os.path.join(job["output"], "normal_%04d.exr" % frame), width, height):
                    for c in range(width):
                        normals.extend(row[4 * c:4 * c + 3])
            print("cycles: bounces %d light %d/%d: %.2f s" % (bounces, i + 1, len(suns), seconds[-1]), flush=True)
    write_npy(os.path.join(job["output"], "cycles.npy"), [len(job["bounces"]), len(suns), height, width], values)
    write_npy(os.path.join(job["output"], "normals.npy"), [height, width, 3], normals)
    info = {"blender": bpy.app.version_string, "triangles": triangles, "render_seconds": seconds,
            "total_seconds": time.time() - t0}
    json.dump(info, open(os.path.join(job["output"], "cycles.json"), "w"))
    print("cycles: done, %d renders in %.1f s" % (len(seconds), info["total_seconds"]), flush=True)


try:
    main()
except SystemExit:
    raise
except BaseException:
    import traceback
    traceback.print_exc()
    sys.stdout.flush()
    os._exit(1)  # Blender would otherwise exit 0 after a failed script
