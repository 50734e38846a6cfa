"""Build and render one realistic-benchmark scene with Blender's Cycles (run with bpy's Python).

    python blender_scene.py SPEC.json OUT_DIR

``SPEC.json`` comes from ``layout.scene_spec``.  Writes ``OUT_DIR/NNNNNN_left.png``
and ``NNNNNN_right.png`` (8-bit sRGB, Cycles path tracing with OpenImageDenoise)
per frame, and, once per scene, ``OUT_DIR/../geometry/NNNNNN.npz`` with the exact
left-camera depth along the optical axis (``depth`` (H, W) float32 [m], 0 = no
hit) and the visible label per pixel (``labels`` (H, W) uint8: 1 the cup, 2 the
bottle's glass, 3 its paper label and cap, 0 everything else), both by ray casting the same scene.

This file imports ``bpy`` and nothing of kbtool: it is the renderer side only.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import bpy
import numpy as np
from mathutils import Matrix, Vector

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
BOTTLE_MESH = REPO / "knowledge" / "kitchen" / "meshes" / "tea_bottle.obj"
#: pybullet_data's handled mug (zlib licence, copied unchanged by the independent benchmark).
MUG_MESH = REPO / "benchmarks" / "independent" / "knowledge" / "meshes" / "mug.obj"
LABELS = {"cup": 1, "tea_bottle": 2}


def srgb(c: list[float]) -> tuple[float, float, float, float]:
    """Linear RGBA of an sRGB colour (Blender's colour inputs are linear)."""
    return (*(v / 12.92 if v <= 0.04045 else ((v + 0.055) / 1.055) ** 2.4 for v in c), 1.0)


def material(
    name: str,
    color: list[float],
    rough: float = 0.5,
    metal: float = 0.0,
    coat: float = 0.0,
    glass: float = 0.0,
    texture: str | None = None,
):
    """A Principled BSDF material; ``texture``: 'wood', 'tiles' (in the object's xy plane)
    or 'wall_tiles' (in its yz plane) drives the base colour."""
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nt = m.node_tree
    b = nt.nodes["Principled BSDF"]
    b.inputs["Base Color"].default_value = srgb(color)
    b.inputs["Roughness"].default_value = rough
    b.inputs["Metallic"].default_value = metal
    b.inputs["Coat Weight"].default_value = coat
    b.inputs["Transmission Weight"].default_value = glass
    if glass:
        b.inputs["IOR"].default_value = 1.5
    if texture == "wood":
        noise = nt.nodes.new("ShaderNodeTexWave")
        noise.inputs["Scale"].default_value = 6.0
        noise.inputs["Distortion"].default_value = 8.0
        ramp = nt.nodes.new("ShaderNodeValToRGB")
        ramp.color_ramp.elements[0].color = srgb([c * 0.75 for c in color])
        ramp.color_ramp.elements[1].color = srgb(color)
        nt.links.new(noise.outputs["Fac"], ramp.inputs["Fac"])
        nt.links.new(ramp.outputs["Color"], b.inputs["Base Color"])
    elif texture in ("tiles", "wall_tiles"):
        brick = nt.nodes.new("ShaderNodeTexBrick")
        brick.offset = 0.0
        brick.inputs["Color1"].default_value = srgb(color)
        brick.inputs["Color2"].default_value = srgb([c * 0.92 for c in color])
        brick.inputs["Mortar"].default_value = srgb([0.35, 0.35, 0.33])
        brick.inputs["Scale"].default_value = 1.0
        brick.inputs["Mortar Size"].default_value = 0.015
        brick.inputs["Brick Width"].default_value = 0.2
        brick.inputs["Row Height"].default_value = 0.2
        coord = nt.nodes.new("ShaderNodeTexCoord")
        if texture == "wall_tiles":  # tile the yz plane: (y, z, x) as the texture's (x, y, z)
            sep = nt.nodes.new("ShaderNodeSeparateXYZ")
            comb = nt.nodes.new("ShaderNodeCombineXYZ")
            nt.links.new(coord.outputs["Object"], sep.inputs["Vector"])
            for src, dst in (("Y", "X"), ("Z", "Y"), ("X", "Z")):
                nt.links.new(sep.outputs[src], comb.inputs[dst])
            nt.links.new(comb.outputs["Vector"], brick.inputs["Vector"])
        else:
            nt.links.new(coord.outputs["Object"], brick.inputs["Vector"])
        nt.links.new(brick.outputs["Color"], b.inputs["Base Color"])
    return m


def box(name: str, lo: list[float], hi: list[float], mat) -> bpy.types.Object:
    """An axis-aligned box from corner ``lo`` to ``hi`` [m]."""
    bpy.ops.mesh.primitive_cube_add(
        size=1.0, location=[(a + b) / 2 for a, b in zip(lo, hi, strict=True)]
    )
    ob = bpy.context.active_object
    ob.name = name
    ob.scale = [b - a for a, b in zip(lo, hi, strict=True)]
    bpy.ops.object.transform_apply(scale=True)
    ob.data.materials.append(mat)
    return ob


def cylinder(name: str, r: float, z0: float, z1: float, mat, fill: str = "NGON", r2=None):
    """A vertical cylinder (or frustum, top radius ``r2``) from z0 to z1 [m] above its origin."""
    if r2 is None:
        bpy.ops.mesh.primitive_cylinder_add(
            vertices=64, radius=r, depth=z1 - z0, location=(0, 0, (z0 + z1) / 2), end_fill_type=fill
        )
    else:
        bpy.ops.mesh.primitive_cone_add(
            vertices=64,
            radius1=r,
            radius2=r2,
            depth=z1 - z0,
            location=(0, 0, (z0 + z1) / 2),
            end_fill_type=fill,
        )
    ob = bpy.context.active_object
    # the origin at z = 0 of the given span (not at the primitive's centre), so
    # that placing the object at a pose on a surface stands it on the surface
    bpy.ops.object.transform_apply(location=True, rotation=False, scale=False)
    ob.name = name
    ob.data.materials.append(mat)
    bpy.ops.object.shade_smooth()
    return ob


def open_vessel(name: str, r_bottom: float, r_top: float, h: float, wall: float, mat):
    """A cup- or bowl-like vessel: open side wall (solidified) and a bottom disc."""
    wall_ob = cylinder(name, r_bottom, 0.0, h, mat, fill="NOTHING", r2=r_top)
    mod = wall_ob.modifiers.new("wall", "SOLIDIFY")
    mod.thickness = wall
    mod.offset = -1.0
    base = cylinder(name + "_base", r_bottom - wall / 2, 0.0, 0.008, mat)
    base.parent = wall_ob
    return wall_ob


def import_obj(path: Path, name: str, mat) -> bpy.types.Object:
    """An OBJ mesh in its own coordinates (+z up), one material."""
    bpy.ops.wm.obj_import(filepath=str(path), forward_axis="Y", up_axis="Z")
    ob = bpy.context.selected_objects[0]
    ob.name = name
    ob.data.materials.clear()
    ob.data.materials.append(mat)
    bpy.ops.object.shade_smooth()
    return ob


def place(ob, T: list[list[float]]) -> None:
    ob.matrix_world = Matrix(T)


def build(spec: dict) -> None:
    """Furniture, objects, light and world of the spec."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    c = spec["counter"]
    cx, cy = c["xy"]
    dx, dy, top = c["size"]
    o, t = c["overhang"], c["top_thickness"]
    wood = material("counter_top", [0.55, 0.38, 0.22], rough=0.35, coat=0.3, texture="wood")
    dark = material("edge_band", [0.18, 0.12, 0.08], rough=0.4)
    body = material("cabinet", [0.82, 0.80, 0.76], rough=0.6)
    metal = material("legs", [0.7, 0.7, 0.72], rough=0.3, metal=1.0)
    tiles = material("tiles", [0.78, 0.78, 0.74], rough=0.25, texture="wall_tiles")
    floor = material("floor", [0.45, 0.42, 0.40], rough=0.5, texture="tiles")
    # counter top overhanging the modelled box at the front and both sides
    slab = box(
        "counter_top",
        [cx - dx / 2 - o, cy - dy / 2 - o, top - t],
        [cx + dx / 2, cy + dy / 2 + o, top],
        wood,
    )
    for k, gy in enumerate((cy - 0.25, cy + 0.25)):  # two grooves, 5 mm wide, 3 mm deep
        cutter = box(
            f"groove{k}",
            [cx - dx / 2 - o - 0.01, gy - 0.0025, top - 0.003],
            [cx + dx / 2 + 0.01, gy + 0.0025, top + 0.01],
            dark,
        )
        mod = slab.modifiers.new(f"groove{k}", "BOOLEAN")
        mod.operation, mod.object = "DIFFERENCE", cutter
        cutter.hide_render = True
        cutter.hide_viewport = True
    box(
        "edge_band",
        [cx - dx / 2 - o - 0.004, cy - dy / 2 - o, top - t - 0.012],
        [cx - dx / 2 - o, cy + dy / 2 + o, top - t + 0.02],
        dark,
    )
    box(
        "cabinet",
        [cx - dx / 2 + 0.03, cy - dy / 2 + 0.03, 0.14],
        [cx + dx / 2, cy + dy / 2 - 0.03, top - t],
        body,
    )
    for k, (lx, ly) in enumerate(
        [
            (cx - dx / 2 + 0.06, cy - dy / 2 + 0.06),
            (cx - dx / 2 + 0.06, cy + dy / 2 - 0.06),
            (cx + dx / 2 - 0.04, cy - dy / 2 + 0.06),
            (cx + dx / 2 - 0.04, cy + dy / 2 - 0.06),
        ]
    ):
        leg = cylinder(f"leg{k}", 0.018, 0.0, 0.14, metal)
        leg.location = (lx, ly, 0.0)
    box("floor", [-2.0, -2.5, -0.01], [3.0, 3.5, 0.0], floor)
    box("back_wall", [cx + dx / 2 + 0.25, -2.5, 0.0], [cx + dx / 2 + 0.27, 3.5, 2.6], tiles)
    # the targets
    glaze = material("glaze", [0.75, 0.12, 0.10], rough=0.08, coat=1.0)
    cup = open_vessel("cup", 0.04, 0.04, 0.10, 0.004, glaze)
    place(cup, spec["poses"]["cup"])
    glass = material("dark_glass", [0.10, 0.20, 0.08], rough=0.04, glass=1.0)
    label = material("label", [0.15, 0.55, 0.20], rough=0.6)
    cap = material("cap", [0.9, 0.9, 0.88], rough=0.4)
    bottle = import_obj(BOTTLE_MESH, "tea_bottle", glass)
    band = cylinder("tea_bottle_label", 0.0365, 0.06, 0.13, label, fill="NOTHING")
    band.parent = bottle
    lid = cylinder("tea_bottle_cap", 0.0155, 0.188, 0.206, cap)
    lid.parent = bottle
    place(bottle, spec["poses"]["tea_bottle"])
    # unknown clutter: the cup's colour and silhouette, a can, a bowl
    mug = import_obj(
        MUG_MESH, "red_mug", material("mug_glaze", [0.72, 0.13, 0.11], rough=0.12, coat=0.8)
    )
    place(mug, spec["poses"]["red_mug"])
    can = cylinder(
        "red_can", 0.033, 0.0, 0.122, material("can", [0.78, 0.10, 0.12], rough=0.25, metal=0.9)
    )
    place(can, spec["poses"]["red_can"])
    bowl = open_vessel(
        "red_bowl",
        0.045,
        0.07,
        0.06,
        0.005,
        material("bowl", [0.74, 0.14, 0.10], rough=0.15, coat=0.6),
    )
    place(bowl, spec["poses"]["red_bowl"])
    # one soft key light (a 60 cm area light) and the world's ambient light
    li = spec["light"]
    data = bpy.data.lights.new("key", "AREA")
    data.size = 0.6
    data.energy = li["power"]
    data.color = li["color"]
    key = bpy.data.objects.new("key", data)
    bpy.context.scene.collection.objects.link(key)
    key.location = (cx - 0.35, cy - 0.3, 2.3)
    key.rotation_euler = (0.0, math.radians(-12), 0.0)
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (*li["color"], 1.0)
    bg.inputs["Strength"].default_value = li["ambient"]
    bpy.context.scene.world = world


def configure(spec: dict) -> bpy.types.Object:
    """Cycles on the CPU (2 threads), resolution, samples, denoising; the camera."""
    sc = bpy.context.scene
    sc.render.engine = "CYCLES"
    sc.cycles.device = "CPU"
    sc.cycles.samples = spec["samples"]
    sc.cycles.use_denoising = True
    sc.cycles.max_bounces = 6
    sc.render.threads_mode = "FIXED"
    sc.render.threads = 2
    sc.render.resolution_x, sc.render.resolution_y = spec["width"], spec["height"]
    sc.render.resolution_percentage = 100
    sc.render.image_settings.file_format = "PNG"
    sc.view_settings.view_transform = "Standard"
    K = np.array(spec["K"])
    cam_data = bpy.data.cameras.new("cam")
    cam_data.sensor_fit = "HORIZONTAL"
    cam_data.sensor_width = 36.0
    cam_data.lens = K[0, 0] * 36.0 / spec["width"]
    cam_data.clip_start = 0.05
    cam = bpy.data.objects.new("cam", cam_data)
    sc.collection.objects.link(cam)
    sc.camera = cam
    return cam


def blender_pose(T_world_cam: np.ndarray) -> Matrix:
    """Blender camera matrix (looks along -z, y up) of an OpenCV optical-frame pose."""
    return Matrix((T_world_cam @ np.diag([1.0, -1.0, -1.0, 1.0])).tolist())


def label_of(ob) -> int:
    """The label of a hit object: 1 cup, 2 the bottle's glass, 3 its paper label and cap."""
    name = ob.name
    if name.startswith("tea_bottle_"):
        return 3
    if ob.parent is not None:
        name = ob.parent.name
    return next((v for k, v in LABELS.items() if name.startswith(k)), 0)


def ray_cast_frame(spec: dict, T_world_cam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact depth (H, W) [m] along the optical axis and labels (H, W) by ray casting."""
    W, H = spec["width"], spec["height"]
    K = np.array(spec["K"])
    dg = bpy.context.evaluated_depsgraph_get()
    sc = bpy.context.scene
    R, origin = T_world_cam[:3, :3], Vector(T_world_cam[:3, 3].tolist())
    depth = np.zeros((H, W), np.float32)
    labels = np.zeros((H, W), np.uint8)
    cache: dict[str, int] = {}
    for v in range(H):
        for u in range(W):
            d = R @ np.array([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], 1.0])
            hit, loc, _n, _i, ob, _m = sc.ray_cast(
                dg, origin, Vector((d / np.linalg.norm(d)).tolist())
            )
            if not hit:
                continue
            depth[v, u] = float(np.dot(np.array(loc) - T_world_cam[:3, 3], R[:, 2]))
            if ob.name not in cache:
                cache[ob.name] = label_of(ob)
            labels[v, u] = cache[ob.name]
    return depth, labels


def main(spec_path: str, out_dir: str) -> None:
    spec = json.loads(Path(spec_path).read_text())
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    geo = out.parent / "geometry"
    geo.mkdir(exist_ok=True)
    build(spec)
    cam = configure(spec)
    sc = bpy.context.scene
    for i, T in enumerate(np.array(spec["cameras"])):
        for side, shift in (("left", 0.0), ("right", spec["baseline"])):
            Ts = T.copy()
            Ts[:3, 3] += shift * T[:3, 0]
            cam.matrix_world = blender_pose(Ts)
            sc.render.filepath = str(out / f"{i:06d}_{side}.png")
            bpy.ops.render.render(write_still=True)
        if not (geo / f"{i:06d}.npz").exists():
            cam.matrix_world = blender_pose(T)
            depth, labels = ray_cast_frame(spec, T)
            np.savez_compressed(geo / f"{i:06d}.npz", depth=depth, labels=labels)


if __name__ == "__main__":
    main(sys.argv[-2], sys.argv[-1])
