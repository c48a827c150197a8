"""Headless Blender test of the TEACH add-on (ctest: blender.addon):
  blender -b --factory-startup --python-exit-code 1 --python test_addon.py -- ADDON_ZIP OUT_DIR
Installs and enables the zip, generates 3 actions at 30 fps and at 24 fps (resampled), compares
bone world positions with the teach module's joints, checks markers, frame range, regenerating
and undo, saves a .blend and reopens it."""

import os
import sys

import bpy
import numpy as np

zip_path, out_dir = sys.argv[sys.argv.index("--") + 1:][:2]
bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
bpy.ops.preferences.addon_enable(module="teach_blender")
import teach  # noqa: E402  (the module the add-on itself imports)

ACTIONS = [("walk", 2.0), ("wave hello", 1.5), ("sit down", 2.0)]
scene = bpy.context.scene
s = scene.teach
for text, secs in ACTIONS:
    a = s.actions.add()
    a.text, a.seconds = text, secs
s.seed, s.slerp, s.align = 4, 8, "full"
NAME = "walk + wave hello + sit down"
expected = teach.load().generate(ACTIONS, seed=4, slerp=8, align="full")
assert expected.frames == 165


def check(fps, frames_to_check):
    scene.render.fps, scene.render.fps_base = fps, 1.0
    assert bpy.ops.teach.generate() == {"FINISHED"}
    arm = bpy.data.objects[NAME]
    assert arm.type == "ARMATURE" and len(arm.data.bones) == 22
    n = int((expected.frames - 1) * fps / 30 + 1e-9) + 1
    assert (scene.frame_start, scene.frame_end) == (1, n), (scene.frame_start, scene.frame_end, n)
    worst = 0.0
    for f in frames_to_check:
        u = (f - 1) * 30 / fps
        assert abs(u - round(u)) < 1e-9, "compare only at frames that fall on the motion's frames"
        scene.frame_set(f)
        for j, joint in enumerate(teach.JOINT_NAMES):
            p = arm.matrix_world @ arm.pose.bones[joint].head
            worst = max(worst, float(np.abs(np.array(p) - expected.joints[round(u), j]).max()))
    assert worst <= 1e-4, f"{fps} fps: bone heads differ from the module's joints by {worst} m"
    markers = sorted((m.frame, m.name) for m in scene.timeline_markers)
    starts = [1 + round(x * fps / 30) for x in (0, 60, 105)]
    assert markers == list(zip(starts, [t for t, _ in ACTIONS])), markers
    print(f"blender.addon: {fps} fps, {n} frames, max |bone - joint| = {worst:.2e} m over frames {frames_to_check}")
    return arm


arm = check(30, [1, 40, 61, 120, 165])
first_action = arm.animation_data.action
check(24, [1, 41, 61, 97, 129])  # every 4th scene frame is a motion frame at 24 fps
arm = bpy.data.objects[NAME]
assert [o.name for o in bpy.data.objects if o.type == "ARMATURE"] == [NAME], "Generate again reuses the armature"
try:
    first_action.name
    raise AssertionError("the replaced action is still there")
except ReferenceError:  # removed from bpy.data
    pass
assert len(bpy.data.actions) == 1 and len(scene.timeline_markers) == 3

# Undo takes Generate back (the previous action and frame range return).
bpy.ops.ed.undo_push(message="before seed 9")
s.seed = 9
bpy.ops.ed.undo_push(message="seed 9")
before = np.array(bpy.data.objects[NAME].animation_data.action.fcurves[0].keyframe_points[10].co)
bpy.ops.teach.generate()
after = np.array(bpy.data.objects[NAME].animation_data.action.fcurves[0].keyframe_points[10].co)
assert not np.allclose(before, after)
bpy.ops.ed.undo()
undone = np.array(bpy.data.objects[NAME].animation_data.action.fcurves[0].keyframe_points[10].co)
assert np.allclose(undone, before), (before, undone)
print("blender.addon: undo restores the previous motion")

# A bad action is reported as the operator's error (undo reloaded the data: fetch it again).
s = bpy.context.scene.teach
assert len(s.actions) == 3
s.actions[1].text = "   "
try:
    bpy.ops.teach.generate()
    raise AssertionError("an empty action text was accepted")
except RuntimeError as e:  # bpy.ops raises what the operator reported as an error
    assert "TEACH: generate: action 2 has an empty text" in str(e), e
    print("blender.addon: bad action reported:", str(e).strip().splitlines()[-1])

blend = os.path.join(out_dir, "teach_addon.blend")
bpy.ops.wm.save_as_mainfile(filepath=blend)
bpy.ops.wm.open_mainfile(filepath=blend)
assert NAME in bpy.data.objects and bpy.data.objects[NAME].animation_data.action

# Append action: the Action grows; the keys of frames the next action cannot change stay.
scene = bpy.context.scene
s = scene.teach
s.actions[1].text = "wave hello"
scene.render.fps, scene.render.fps_base = 30, 1.0
assert bpy.ops.teach.generate() == {"FINISHED"}
arm = bpy.data.objects[NAME]
bpy.context.view_layer.objects.active = arm
action = arm.animation_data.action
fc = action.fcurves[0]
before = [tuple(k.co) for k in fc.keyframe_points]
s.next_text, s.next_seconds = "jump", 1.0
assert bpy.ops.teach.append() == {"FINISHED"}
assert arm.animation_data.action == action and len(bpy.data.actions) == 1, "Append keeps the Action"
after = [tuple(k.co) for k in action.fcurves[0].keyframe_points]
grown = teach.load().generate(ACTIONS + [("jump", 1.0)], seed=4, slerp=8, align="full")
assert len(after) == grown.frames == 195, (len(after), grown.frames)
session = teach.load().session(seed=4, slerp=8, align="full")
for a in ACTIONS:
    session.append(a)
kept = session.frames
assert after[:kept - 1] == before[:kept - 1], "the keys of the kept frames changed"
worst = 0.0
for f in [1, 100, kept, 170, 195]:
    scene.frame_set(f)
    for j, joint in enumerate(teach.JOINT_NAMES):
        p = arm.matrix_world @ arm.pose.bones[joint].head
        worst = max(worst, float(np.abs(np.array(p) - grown.joints[f - 1, j]).max()))
assert worst <= 1e-4, f"after Append, bone heads differ from generate() by {worst} m"
assert scene.frame_end == 195 and len(s.actions) == 4
assert sorted(m.name for m in scene.timeline_markers) == sorted([t for t, _ in ACTIONS] + ["jump"])
print(f"blender.addon: Append kept the keys of {kept - 1} frames, {len(after)} frames now, "
      f"max |bone - joint| = {worst:.2e} m")
print("blender.addon: ok, saved", blend)
