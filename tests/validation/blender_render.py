"""Renders a .vdb with Blender Cycles for firehair's render validation.

usage: blender -b --python-exit-code 1 -P blender_render.py -- ARGS.json

ARGS.json keys: vdb, out (EXR path), width, height, camera_position,
camera_look_at, camera_up, fov (vertical, degrees), light_direction (toward
the light), light_strength, mode ("smoke" or "emission"), sigma_t (per metre
per unit density), albedo, emission_intensity, samples, voxel_size.

smoke: Principled Volume reading `density`, scattering colour = albedo,
absorption colour black, so σs = albedo·σt and σa = (1 − albedo)·σt.
emission: no extinction, emission strength = emission_intensity ·
`temperature`, colour white (compared by luminance).
"""
import json
import sys

import bpy
from mathutils import Matrix, Vector


def camera_matrix(pos, look, up):
    pos, look, up = Vector(pos), Vector(look), Vector(up)
    forward = (look - pos).normalized()
    right = forward.cross(up).normalized()
    true_up = right.cross(forward)
    # Blender cameras look down local -Z with +Y up.
    m = Matrix((right, true_up, -forward)).transposed().to_4x4()
    m.translation = pos
    return m


def main():
    args = json.load(open(sys.argv[sys.argv.index("--") + 1]))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = args["samples"]
    scene.cycles.use_denoising = False
    scene.cycles.volume_bounces = 0
    scene.cycles.max_bounces = 0
    scene.cycles.volume_step_rate = 0.5
    scene.render.threads_mode = "FIXED"
    scene.render.threads = 2
    scene.render.resolution_x = args["width"]
    scene.render.resolution_y = args["height"]
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.color_mode = "RGBA"
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.render.filter_size = 0.01

    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world

    cam_data = bpy.data.cameras.new("cam")
    cam_data.sensor_fit = "VERTICAL"
    import math

    cam_data.angle_y = math.radians(args["fov"])
    cam_data.clip_start = 0.001
    cam = bpy.data.objects.new("cam", cam_data)
    cam.matrix_world = camera_matrix(args["camera_position"], args["camera_look_at"], args["camera_up"])
    scene.collection.objects.link(cam)
    scene.camera = cam

    sun_data = bpy.data.lights.new("sun", type="SUN")
    sun_data.energy = args["light_strength"]
    sun_data.angle = 0.0
    sun = bpy.data.objects.new("sun", sun_data)
    to_light = Vector(args["light_direction"]).normalized()
    # A sun shines along its local -Z: point +Z toward the light.
    sun.rotation_euler = to_light.to_track_quat("Z", "Y").to_euler()
    scene.collection.objects.link(sun)

    vol = bpy.data.volumes.new("fire")
    vol.filepath = args["vdb"]
    obj = bpy.data.objects.new("fire", vol)
    # Cycles samples voxel i at the cell centre i + 1/2 (index space), OpenVDB
    # and firehair at i: shift the object back by half a voxel.
    shift = -0.5 * args["voxel_size"]
    obj.location = (shift, shift, shift)
    scene.collection.objects.link(obj)

    mat = bpy.data.materials.new("fire")
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    pv = nodes.new("ShaderNodeVolumePrincipled")
    if args["mode"] == "smoke":
        a = args["albedo"]
        pv.inputs["Color"].default_value = (a, a, a, 1.0)
        pv.inputs["Absorption Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        pv.inputs["Density"].default_value = args["sigma_t"]
        pv.inputs["Density Attribute"].default_value = "density"
    else:
        pv.inputs["Density"].default_value = 0.0
        attr = nodes.new("ShaderNodeAttribute")
        attr.attribute_name = "temperature"
        mul = nodes.new("ShaderNodeMath")
        mul.operation = "MULTIPLY"
        mul.inputs[1].default_value = args["emission_intensity"]
        mat.node_tree.links.new(attr.outputs["Fac"], mul.inputs[0])
        mat.node_tree.links.new(mul.outputs[0], pv.inputs["Emission Strength"])
        pv.inputs["Emission Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    mat.node_tree.links.new(pv.outputs["Volume"], out.inputs["Volume"])
    obj.data.materials.append(mat)

    scene.render.filepath = args["out"]
    bpy.ops.render.render(write_still=True)


if __name__ == "__main__":
    main()
