"""Run inside Blender (`blender -b -P cycles_render.py -- MODEL OUT.exr SAMPLES SEED WxH CAMERA.json`,
or `python cycles_render.py -- …` with the `bpy` module):
imports a glTF file with Blender's own importer, frames it as `lucent render` frames a file
without cameras (Camera::framing: 45° vertical field of view, from direction (0.55, 0.35, 1)
in glTF axes, at the distance that fits the bounding sphere), sets the Principled BSDFs to
single-scattering GGX (as the glTF BRDF), lights it with a uniform white
world (radiance 1, as `--env white`), renders it with Cycles (no denoising, box filter of one
pixel, 8 bounces as Lucent's default) to a linear EXR, and writes the camera it used (glTF
axes) to CAMERA.json so Lucent can render the same view."""

import json
import math
import sys

import bpy
import numpy
from mathutils import Vector

# Blender 3.4's glTF importer still names numpy.bool, which numpy 1.24 (Debian 12) removed.
if not hasattr(numpy, "bool"):
    numpy.bool = numpy.bool_

model, out, samples, seed, size, camera_json = sys.argv[sys.argv.index("--") + 1 :]
width, height = (int(v) for v in size.split("x"))

# The factory start-up scene's cube, light and camera go first.
for obj in list(bpy.data.objects):
    bpy.data.objects.remove(obj, do_unlink=True)
bpy.ops.import_scene.gltf(filepath=model)
scene = bpy.context.scene
# Single-scattering GGX, as glTF's BRDF and Lucent have it (Blender defaults to multiscatter).
for material in bpy.data.materials:
    for node in material.node_tree.nodes if material.node_tree else []:
        if node.type == "BSDF_PRINCIPLED":
            node.distribution = "GGX"


def to_gltf(v):
    return Vector((v.x, v.z, -v.y))


def to_blender(v):
    return Vector((v.x, -v.z, v.y))


lo = Vector((math.inf,) * 3)
hi = Vector((-math.inf,) * 3)
for obj in scene.objects:
    if obj.type != "MESH" or obj.hide_render:
        continue
    for corner in obj.bound_box:
        p = to_gltf(obj.matrix_world @ Vector(corner))
        lo = Vector(map(min, lo, p))
        hi = Vector(map(max, hi, p))
centre = (lo + hi) * 0.5
radius = max((hi - lo).length * 0.5, 1e-3)
yfov = math.radians(45.0)
aspect = width / height
fov = 2.0 * math.atan(math.tan(yfov * 0.5) * aspect) if aspect < 1.0 else yfov
distance = radius / math.sin(fov * 0.5) * 1.05
eye = centre + Vector((0.55, 0.35, 1.0)).normalized() * distance

cam_data = bpy.data.cameras.new("Reference")
cam_data.sensor_fit = "VERTICAL"
cam_data.angle = yfov
cam_data.clip_start = max(distance - radius, distance * 1e-3) * 0.5
cam_data.clip_end = distance + radius * 2.0
cam = bpy.data.objects.new("Reference", cam_data)
scene.collection.objects.link(cam)
cam.location = to_blender(eye)
cam.rotation_euler = (to_blender(centre) - to_blender(eye)).to_track_quat("-Z", "Y").to_euler()
scene.camera = cam

world = bpy.data.worlds.new("White")
world.use_nodes = True
background = world.node_tree.nodes["Background"]
background.inputs[0].default_value = (1.0, 1.0, 1.0, 1.0)
background.inputs[1].default_value = 1.0
scene.world = world

scene.render.engine = "CYCLES"
cycles = scene.cycles
cycles.device = "CPU"
cycles.samples = int(samples)
cycles.seed = int(seed)
cycles.use_denoising = False
cycles.use_adaptive_sampling = False
cycles.pixel_filter_type = "BOX"
cycles.filter_width = 1.0
cycles.max_bounces = 8
cycles.diffuse_bounces = 8
cycles.glossy_bounces = 8
cycles.transmission_bounces = 8
cycles.transparent_max_bounces = 8
cycles.sample_clamp_direct = 0.0
cycles.sample_clamp_indirect = 0.0
cycles.caustics_reflective = True
cycles.caustics_refractive = True
cycles.blur_glossy = 0.0
scene.render.resolution_x = width
scene.render.resolution_y = height
scene.render.resolution_percentage = 100
scene.render.film_transparent = False
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.image_settings.color_depth = "32"
scene.render.filepath = out
bpy.ops.render.render(write_still=True)

with open(camera_json, "w") as f:
    json.dump({"eye": list(eye), "target": list(centre), "yfov_degrees": 45.0}, f)
