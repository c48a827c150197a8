# Imports teach's BVH and/or GLB exports into Blender (Debian's blender 3.4, headless) with its
# stock importers and prints what Blender sees, as one line on stdout:
#   TEACH_BLENDER_JSON {"bvh": {...}, "glb": {...}}
# each with "frame_start"/"frame_end" (the imported action's frame range), "frames",
# "bones" (armature bone names), "fps" (the scene's after import), "positions":
# {"<blender frame>": {"<bone>": [x, y, z], ...}} (bone heads in Blender's world after
# scene.frame_set), and for the GLB "meshes" (mesh objects: name, vertices, skinned) and
# "empties" (names of the other imported objects: the action markers).
# Blender's world is Z-up: with the importers' default axes a Y-up point (x, y, z) lands at
# (x, -z, y), i.e. back in teach's Z-up world.
#
# Usage: blender -b --factory-startup --python-exit-code 1 --python tests/ref/blender_check.py --
#          [--bvh FILE --bvh-frames 1,46,90 [--bvh-scale 0.01]]
#          [--glb FILE --glb-frames 0,45,89 --fps 30]
# --bvh-scale is the importer's global_scale (0.01 for a BVH in centimetres); --fps sets the
# scene rate before the GLB import (its key times become frames time * fps).
#
# Two Debian traps are worked around here, changing no system file:
# - the BVH importer opens files with mode 'rU', which Python 3.11 rejects: its module's `open`
#   is wrapped so that 'rU' becomes 'r';
# - the glTF importer uses numpy.bool, removed in Debian's numpy 1.24: it is set to bool.
import argparse
import builtins
import json
import sys

import bpy


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    ap = argparse.ArgumentParser(prog="blender_check.py")
    ap.add_argument("--bvh")
    ap.add_argument("--bvh-frames", default="1")
    ap.add_argument("--bvh-scale", type=float, default=1.0)
    ap.add_argument("--glb")
    ap.add_argument("--glb-frames", default="0")
    ap.add_argument("--fps", type=int, default=30)
    a = ap.parse_args(argv)
    if not a.bvh and not a.glb:
        ap.error("nothing to import: give --bvh and/or --glb")
    return a


def frames_of(text):
    return [int(f) for f in text.split(",") if f.strip()]


def clear_scene():
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj, do_unlink=True)
    for action in list(bpy.data.actions):
        bpy.data.actions.remove(action)


def only_armature():
    arms = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
    if len(arms) != 1:
        raise RuntimeError("expected one armature after import, found %d" % len(arms))
    return arms[0]


def action_of(arm):
    ad = arm.animation_data
    if ad is None:
        raise RuntimeError("the imported armature has no animation data")
    if ad.action is None:
        # The glTF importer may leave its animations stashed on NLA tracks only.
        for track in ad.nla_tracks:
            for strip in track.strips:
                if strip.action is not None:
                    ad.action = strip.action
                    break
            if ad.action is not None:
                break
    if ad.action is None:
        raise RuntimeError("the imported armature has no action")
    return ad.action


def describe(arm, frames):
    scene = bpy.context.scene
    action = action_of(arm)
    start, end = action.frame_range
    out = {
        "frame_start": round(start),
        "frame_end": round(end),
        "frames": round(end) - round(start) + 1,
        "bones": [b.name for b in arm.data.bones],
        "fps": scene.render.fps / scene.render.fps_base,
        "positions": {},
    }
    for f in frames:
        scene.frame_set(f)
        bpy.context.view_layer.update()
        out["positions"][str(f)] = {
            pb.name: list(arm.matrix_world @ pb.head) for pb in arm.pose.bones
        }
    return out


def import_bvh(path, frames, scale):
    import io_anim_bvh.import_bvh as import_bvh_module

    def open_without_U(file, mode="r", *args, **kwargs):
        return builtins.open(file, "r" if mode == "rU" else mode, *args, **kwargs)

    import_bvh_module.open = open_without_U
    clear_scene()
    result = bpy.ops.import_anim.bvh(filepath=path, global_scale=scale, update_scene_fps=True,
                                     update_scene_duration=True)
    if "FINISHED" not in result:
        raise RuntimeError("BVH import failed: %s" % result)
    return describe(only_armature(), frames)


def import_glb(path, frames, fps):
    import numpy
    if not hasattr(numpy, "bool"):
        numpy.bool = bool
    clear_scene()
    scene = bpy.context.scene
    scene.render.fps = fps
    scene.render.fps_base = 1.0
    result = bpy.ops.import_scene.gltf(filepath=path)
    if "FINISHED" not in result:
        raise RuntimeError("glTF import failed: %s" % result)
    arm = only_armature()
    out = describe(arm, frames)
    out["meshes"] = [
        {"name": o.name, "vertices": len(o.data.vertices),
         "skinned": any(m.type == "ARMATURE" and m.object == arm for m in o.modifiers)}
        for o in scene.objects if o.type == "MESH"
    ]
    out["empties"] = sorted(o.name for o in scene.objects if o.type == "EMPTY")
    return out


def main():
    a = parse_args()
    report = {}
    if a.bvh:
        report["bvh"] = import_bvh(a.bvh, frames_of(a.bvh_frames), a.bvh_scale)
    if a.glb:
        report["glb"] = import_glb(a.glb, frames_of(a.glb_frames), a.fps)
    print("TEACH_BLENDER_JSON " + json.dumps(report), flush=True)


main()
