"""Builds a relief scene (scenes/cycles/sphere-plane.json and scenes like it) in Blender 3.4 for
Cycles and saves it as a .blend, so that timed renders only load it. Run by
scripts/cycles_compare.py:

    blender -b --factory-startup --python scripts/cycles_scene.py -- CONFIG.json

CONFIG: {"scene": relief JSON, "method": none|bump|normal|displacement, "width", "height",
"blend": output .blend, "normal_maps": {"<object index>": png} (method normal: relief's own
per-mesh baked tangent-space maps)}.

Only what that scene uses is supported (plane, sphere, diffuse, directional, constant
environment, path integrator, gaussian filter); anything else is refused, so a mismatch
cannot creep in silently.

Conventions (relief → Blender):
  * relief is +Y up, Blender +Z up: (x, y, z) → (x, −z, y), a proper rotation, so windings,
    normals and handedness are kept.
  * relief looks textures up at (s, t) = uv with t = 0 the image's top row (OpenImageIO);
    Blender's v = 0 is the bottom row, so every UV is written as (u, 1 − v). With whole
    uv_scales, scale·(1 − v) ≡ −scale·v (mod 1), so scaling in the shader stays exact.
  * relief's tangent frame (relief/tangent_frame.h) is T = ∂P/∂u, B = N × T (w = +1 on both
    primitives) = the direction of decreasing relief v = increasing Blender v, which is the
    MikkTSpace frame Blender builds from these UVs: relief's baked maps (x along T, y along
    B, row 0 at t = 0) read back unchanged through a Normal Map node.
"""
import json
import math
import sys

import bpy
import mathutils


def fail(msg):
    print("cycles_scene.py: " + msg, file=sys.stderr)
    sys.exit(2)


def to_blender(p):
    return (p[0], -p[2], p[1])


def colour(v, where):
    if isinstance(v, (int, float)):
        return (float(v),) * 3
    if isinstance(v, list) and len(v) == 3:
        return tuple(float(c) for c in v)
    fail(where + ": a colour must be a number or [r, g, b] (textures are not supported)")


def pair(v, default):
    if v is None:
        return default
    if isinstance(v, (int, float)):
        return (float(v), float(v))
    return (float(v[0]), float(v[1]))


# ---------------------------------------------------------------------------- meshes
# Each returns (positions, normals, triangles, per-corner uvs) in relief's object space,
# exactly as renderer/src/scene/procedural.cpp makes them, with relief's duplicated
# seam/pole vertices welded (Blender keeps UVs per face corner), so smooth normals close.


def relief_plane(spec):
    sx, sz = pair(spec.get("size"), (2.0, 2.0))
    n = int(spec.get("subdivisions", 1))
    su, sv = pair(spec.get("uv_scale"), (1.0, 1.0))
    side = n + 1
    pos, uv = [], []
    for j in range(side):
        for i in range(side):
            fx, fz = i / n, j / n
            pos.append(((fx - 0.5) * sx, 0.0, (fz - 0.5) * sz))
            uv.append((fx * su, fz * sv))
    tris, tri_uv = [], []
    for j in range(n):
        for i in range(n):
            c = lambda di, dj: (j + dj) * side + i + di
            for t in ((c(0, 0), c(0, 1), c(1, 1)), (c(0, 0), c(1, 1), c(1, 0))):
                tris.append(t)
                tri_uv.append([uv[k] for k in t])
    normals = [(0.0, 1.0, 0.0)] * len(pos)
    return pos, normals, tris, tri_uv


def relief_sphere(spec):
    r = float(spec.get("radius", 1.0))
    n = int(spec.get("segments", 64))
    rings = int(spec.get("rings", 32))
    # Unwelded vertices as relief numbers them, with the welded index of each.
    uvs, weld = [], []
    pos, normals = [], []
    key_to_index = {}

    def add(u, v, row, col):
        phi = 0.0 if u == 1.0 else 2.0 * math.pi * u
        theta = math.pi * v
        nrm = (math.sin(theta) * math.cos(phi), math.cos(theta), -math.sin(theta) * math.sin(phi))
        if v == 0.0 or v == 1.0:
            nrm = (0.0, 1.0 if v == 0.0 else -1.0, 0.0)
        key = ("N",) if v == 0.0 else ("S",) if v == 1.0 else (row, col % n)
        if key not in key_to_index:
            key_to_index[key] = len(pos)
            pos.append(tuple(r * c for c in nrm))
            normals.append(nrm)
        uvs.append((u, v))
        weld.append(key_to_index[key])

    for j in range(n):
        add((j + 0.5) / n, 0.0, 0, j)
    for row in range(1, rings):
        for j in range(n + 1):
            add(j / n, row / rings, row, j)
    for j in range(n):
        add((j + 0.5) / n, 1.0, rings, j)

    def row_start(row):
        return 0 if row == 0 else n + (row - 1) * (n + 1)

    tris_unwelded = []
    for row in range(rings):
        upper, lower = row_start(row), row_start(row + 1)
        for j in range(n):
            a, b, c, d = upper + j, lower + j, lower + j + 1, upper + j + 1
            if row == 0:
                tris_unwelded.append((a, b, c))
            elif row + 1 == rings:
                tris_unwelded.append((a, b, d))
            else:
                tris_unwelded.append((a, b, c))
                tris_unwelded.append((a, c, d))
    tris = [tuple(weld[k] for k in t) for t in tris_unwelded]
    tri_uv = [[uvs[k] for k in t] for t in tris_unwelded]
    return pos, normals, tris, tri_uv


def transform_of(obj, where):
    for key in ("rotation", "scale", "matrix"):
        if key in obj:
            fail(where + ": \"" + key + "\" is not supported here (position only)")
    p = obj.get("position", [0, 0, 0])
    return tuple(float(c) for c in p)


def make_mesh_object(name, pos, normals, tris, tri_uv, offset):
    mesh = bpy.data.meshes.new(name)
    verts = [to_blender((p[0] + offset[0], p[1] + offset[1], p[2] + offset[2])) for p in pos]
    mesh.from_pydata(verts, [], tris)
    mesh.update()
    uv_layer = mesh.uv_layers.new(name="UVMap")
    for poly, corners in zip(mesh.polygons, tri_uv):
        for loop_index, (u, v) in zip(poly.loop_indices, corners):
            uv_layer.data[loop_index].uv = (u, 1.0 - v)
    for poly in mesh.polygons:
        poly.use_smooth = True
    # relief's analytic vertex normals, not Blender's face averages.
    mesh.use_auto_smooth = True
    mesh.normals_split_custom_set_from_vertices([to_blender(nv) for nv in normals])
    ob = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(ob)
    return ob


# ---------------------------------------------------------------------------- materials


def image_node(nodes, path, interpolation):
    img = bpy.data.images.load(path, check_existing=True)
    img.colorspace_settings.name = "Non-Color"
    node = nodes.new("ShaderNodeTexImage")
    node.image = img
    node.interpolation = interpolation
    node.extension = "REPEAT"
    return node


def make_material(name, spec, method, scene_dir, normal_map, where):
    if spec.get("type") != "diffuse":
        fail(where + ": only \"diffuse\" materials map exactly onto Cycles (Diffuse BSDF)")
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    nodes, links = nt.nodes, nt.links
    for node in list(nodes):
        nodes.remove(node)
    out = nodes.new("ShaderNodeOutputMaterial")
    out.target = "CYCLES"
    bsdf = nodes.new("ShaderNodeBsdfDiffuse")
    bsdf.inputs["Color"].default_value = colour(spec.get("color", 0.5), where) + (1.0,)
    bsdf.inputs["Roughness"].default_value = 0.0  # Lambert, as relief's diffuse
    links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    mat.cycles.displacement_method = "BUMP"

    relief = spec.get("relief")
    if method == "none" or relief is None:
        return mat
    height = relief["height"]
    uv_scale = (1.0, 1.0)
    midlevel = 0.5
    if isinstance(height, dict):
        if height.get("type") != "image":
            fail(where + ": only image heights are supported")
        uv_scale = pair(height.get("uv_scale"), (1.0, 1.0))
        if height.get("wrap", "periodic") not in ("periodic", "repeat"):
            fail(where + ": only periodic heights are supported")
        midlevel = float(height.get("midlevel", 0.5))
        height = height["file"]
    if "midlevel" in relief:
        midlevel = float(relief["midlevel"])
    scale = float(relief["scale"])
    path = height if height.startswith("/") else scene_dir + "/" + height

    texco = nodes.new("ShaderNodeUVMap")
    texco.uv_map = "UVMap"

    def height_node():
        # Cubic: Cycles' cubic B-spline, as OIIO's smart bicubic magnifies relief's heights.
        img = image_node(nodes, path, "Cubic")
        if uv_scale != (1.0, 1.0):
            mapping = nodes.new("ShaderNodeMapping")
            mapping.vector_type = "POINT"
            mapping.inputs["Scale"].default_value = (uv_scale[0], uv_scale[1], 1.0)
            links.new(texco.outputs["UV"], mapping.inputs["Vector"])
            links.new(mapping.outputs["Vector"], img.inputs["Vector"])
        else:
            links.new(texco.outputs["UV"], img.inputs["Vector"])
        return img

    if method == "bump":
        img = height_node()
        bump = nodes.new("ShaderNodeBump")
        bump.inputs["Strength"].default_value = 1.0
        bump.inputs["Distance"].default_value = scale
        links.new(img.outputs["Color"], bump.inputs["Height"])
        links.new(bump.outputs["Normal"], bsdf.inputs["Normal"])
    elif method == "normal":
        if not normal_map:
            fail(where + ": method normal needs relief's baked map")
        img = image_node(nodes, normal_map, "Linear")
        links.new(texco.outputs["UV"], img.inputs["Vector"])
        nm = nodes.new("ShaderNodeNormalMap")
        nm.space = "TANGENT"
        nm.uv_map = "UVMap"
        nm.inputs["Strength"].default_value = 1.0
        links.new(img.outputs["Color"], nm.inputs["Color"])
        links.new(nm.outputs["Normal"], bsdf.inputs["Normal"])
    elif method == "displacement":
        img = height_node()
        disp = nodes.new("ShaderNodeDisplacement")
        disp.space = "OBJECT"  # objects are at identity: object = world
        disp.inputs["Midlevel"].default_value = midlevel
        disp.inputs["Scale"].default_value = scale
        links.new(img.outputs["Color"], disp.inputs["Height"])
        links.new(disp.outputs["Displacement"], out.inputs["Displacement"])
        mat.cycles.displacement_method = "DISPLACEMENT"
    else:
        fail("unknown method " + method)
    return mat


# ---------------------------------------------------------------------------- scene


def main():
    argv = sys.argv[sys.argv.index("--") + 1:]
    with open(argv[0]) as f:
        cfg = json.load(f)
    with open(cfg["scene"]) as f:
        scene_json = json.load(f)
    scene_dir = cfg["scene"].rsplit("/", 1)[0] if "/" in cfg["scene"] else "."
    method = cfg["method"]
    render = scene_json.get("render", {})

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    cy = scene.cycles
    cy.device = "CPU"
    cy.samples = int(render.get("spp", 16))
    cy.use_adaptive_sampling = False
    cy.use_denoising = False
    cy.use_preview_denoising = False
    cy.seed = int(render.get("seed", 0))
    cy.use_animated_seed = False
    cy.sample_clamp_direct = 0.0
    cy.sample_clamp_indirect = 0.0
    cy.light_sampling_threshold = 0.0
    cy.blur_glossy = 0.0
    cy.caustics_reflective = True
    cy.caustics_refractive = True
    if render.get("integrator", "path") != "path":
        fail("only the path integrator has a Cycles counterpart")
    # relief's max_depth counts path vertices: NEE at hits 0 .. max_depth − 2, i.e. up to
    # max_depth − 2 bounces; Cycles' max_bounces 0 is direct light only.
    bounces = max(0, int(render.get("max_depth", 8)) - 2)
    cy.max_bounces = bounces
    cy.diffuse_bounces = bounces
    cy.glossy_bounces = bounces
    cy.transmission_bounces = bounces
    cy.volume_bounces = 0
    cy.transparent_max_bounces = bounces
    # relief: Gaussian, σ = radius/3, truncated to a disc of `radius` px. Cycles' Gaussian
    # "width" w was matched by measurement, not from its formula: at 160x120, 256 spp, against
    # relief's radius 1.5, the RGB RMSE of `none` was 0.0023 / 0.0017 / 0.0015 / 0.0017 /
    # 0.0023 / 0.0035 / 0.0100 for w = 1.5 / 1.75 / 2 / 2.25 / 2.5 / 3 / 6 (two relief seeds
    # differ by 0.0018; Blackman-Harris 1.5, the default, 0.0018): w = radius·4/3.
    if render.get("filter", "gaussian") == "gaussian":
        cy.pixel_filter_type = "GAUSSIAN"
        cy.filter_width = float(render.get("filter_radius", 1.5)) * 4.0 / 3.0
    else:
        cy.pixel_filter_type = "BOX"
        cy.filter_width = 1.0
    if method == "displacement":
        cy.feature_set = "EXPERIMENTAL"  # adaptive subdivision
        cy.dicing_rate = float(render.get("dicing_rate", 1.0))
        cy.max_subdivisions = int(render.get("dicing_max_depth", 12))
        cy.offscreen_dicing_scale = 4.0

    scene.render.resolution_x = int(cfg["width"])
    scene.render.resolution_y = int(cfg["height"])
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
    scene.render.film_transparent = False
    scene.render.use_persistent_data = False
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.exr_codec = "ZIP"
    scene.render.image_settings.color_mode = "RGBA"
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.display_settings.display_device = "sRGB"
    scene.sequencer_colorspace_settings.name = "Linear"

    # Camera: a pinhole, vertical fov.
    c = scene_json.get("camera", {})
    cam_data = bpy.data.cameras.new("camera")
    cam_data.sensor_fit = "VERTICAL"
    cam_data.sensor_height = 24.0
    fov = math.radians(float(c.get("fov", 40)))
    cam_data.lens = 12.0 / math.tan(fov / 2)
    cam_data.clip_start = 1e-3
    cam_data.clip_end = 1e4
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    eye = mathutils.Vector(to_blender(c.get("position", [0, 1, 5])))
    target = mathutils.Vector(to_blender(c.get("look_at", [0, 0, 0])))
    up = c.get("up", [0, 1, 0])
    if list(up) != [0, 1, 0]:
        fail("camera up must be +Y")
    cam.location = eye
    cam.rotation_mode = "QUATERNION"
    cam.rotation_quaternion = (target - eye).to_track_quat("-Z", "Y")
    scene.camera = cam

    # Lights.
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    bg.inputs["Strength"].default_value = 1.0
    scene.world = world
    for i, light in enumerate(scene_json.get("lights", [])):
        where = "lights[%d]" % i
        t = light.get("type")
        if t == "directional":
            ld = bpy.data.lights.new("sun%d" % i, "SUN")
            e = colour(light.get("irradiance", 1.0), where)
            strength = max(e)
            ld.energy = strength  # W/m², irradiance on a surface facing it
            ld.color = tuple(x / strength for x in e) if strength > 0 else (1, 1, 1)
            ld.angle = 0.0  # relief's directional light is a delta light
            ld.cycles.cast_shadow = True
            ob = bpy.data.objects.new("sun%d" % i, ld)
            scene.collection.objects.link(ob)
            d = mathutils.Vector(to_blender(light["direction"])).normalized()
            ob.rotation_mode = "QUATERNION"
            ob.rotation_quaternion = d.to_track_quat("-Z", "Y")  # a sun shines along −Z
        elif t == "environment":
            if "file" in light:
                fail(where + ": only constant environments are supported")
            lr = colour(light.get("radiance", 1.0), where)
            s = float(light.get("scale", 1.0))
            bg.inputs["Color"].default_value = tuple(x * s for x in lr) + (1.0,)
        else:
            fail(where + ": light type " + str(t) + " is not supported")

    # Materials and objects.
    materials = scene_json.get("materials", {})
    normal_maps = cfg.get("normal_maps", {})
    for i, obj in enumerate(scene_json["objects"]):
        where = "objects[%d]" % i
        t = obj.get("type")
        if t == "plane":
            geo = relief_plane(obj)
        elif t == "sphere":
            geo = relief_sphere(obj)
        else:
            fail(where + ": object type " + str(t) + " is not supported")
        offset = transform_of(obj, where)
        ob = make_mesh_object("%s%d" % (t, i), *geo, offset)
        mname = obj.get("material")
        if not isinstance(mname, str) or mname not in materials:
            fail(where + ": needs a named material")
        mat = make_material(mname + "_%d" % i, materials[mname], method, scene_dir,
                            normal_maps.get(str(i)), where + "." + mname)
        ob.data.materials.append(mat)
        # Hanika 2021 in full, as relief's shadow_terminator "hanika" (Cycles' default 0.1).
        hanika = render.get("shadow_terminator", "hanika") == "hanika"
        ob.cycles.shadow_terminator_geometry_offset = 1.0 if hanika else 0.0
        ob.cycles.shadow_terminator_offset = 0.0
        if method == "displacement" and materials[mname].get("relief"):
            mod = ob.modifiers.new("subdivision", "SUBSURF")
            mod.subdivision_type = "SIMPLE"  # relief dices the flat facets, no smoothing
            mod.levels = 0
            mod.render_levels = 0
            ob.cycles.use_adaptive_subdivision = True
            ob.cycles.dicing_rate = 1.0

    bpy.ops.wm.save_as_mainfile(filepath=cfg["blend"], compress=False)
    print("cycles_scene.py: wrote " + cfg["blend"])


main()
