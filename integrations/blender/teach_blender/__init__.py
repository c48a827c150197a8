"""TEACH motion generation inside Blender: a sidebar panel that turns a list of actions with
durations into an animated 22-bone SMPL armature, through the `teach` Python module (the
torch-free core; Debian's Blender runs the same system Python 3.11 the module is built for)."""

bl_info = {
    "name": "TEACH motion generation",
    "author": "teach",
    "version": (0, 2, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > TEACH",
    "description": "Generate a continuous human motion from a sequence of text actions with durations",
    "category": "Animation",
}

import json

import bpy
from mathutils import Matrix, Quaternion, Vector

try:
    import teach
    IMPORT_ERROR = ""
except ImportError as e:  # the add-on still registers, and says how to get the module
    teach = None
    IMPORT_ERROR = (f"The teach Python module is not importable ({e}): run scripts/setup.sh in the teach "
                    "checkout (it installs teach.pth for Debian's python3, which Blender uses)")

_models = {}  # model path -> teach.Model, loaded once per Blender session


def _model(path):
    key = bpy.path.abspath(path) if path else ""
    if key not in _models:
        _models[key] = teach.load(key or None)
    return _models[key]


def _vocabulary(settings):
    try:
        return _model(settings.model_path).vocabulary
    except Exception:  # an unreadable model offers no suggestions; Generate reports the error
        return []


def _search_texts(self, context, edit_text):
    texts = _vocabulary(context.scene.teach) if teach else []
    low = edit_text.lower()
    return [t for t in texts if low in t.lower()] or texts


class TEACH_PG_action(bpy.types.PropertyGroup):
    text: bpy.props.StringProperty(name="Text", default="walk", search=_search_texts,
                                   description="What the body does (the model's training texts are offered)")
    seconds: bpy.props.FloatProperty(name="Seconds", default=2.0, min=0.1, max=20.0, precision=1, step=10,
                                     description="Duration of the action")


class TEACH_PG_settings(bpy.types.PropertyGroup):
    actions: bpy.props.CollectionProperty(type=TEACH_PG_action)
    active: bpy.props.IntProperty(name="Active action", default=0)
    model_path: bpy.props.StringProperty(name="Model", subtype="FILE_PATH", default="",
                                          description="Model file (.safetensors); empty: the shipped TEACH model")
    seed: bpy.props.IntProperty(name="Seed", default=0, min=0)
    slerp: bpy.props.IntProperty(name="Slerp", default=8, min=0, max=120,
                                 description="Slerp window at each transition, in frames (0: none)")
    next_text: bpy.props.StringProperty(name="Next action", default="wave hello", search=_search_texts,
                                        description="The action Append adds to the selected armature's motion")
    next_seconds: bpy.props.FloatProperty(name="Seconds", default=2.0, min=0.1, max=20.0, precision=1, step=10)
    align: bpy.props.EnumProperty(name="Alignment", default="full", items=[
        ("full", "Full", "Continue each action from the previous one's end position and heading"),
        ("translation", "Translation", "Continue from the previous end position only"),
        ("none", "None", "Each action as the model generated it"),
    ])


class TEACH_UL_actions(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        row.prop(item, "text", text="", emboss=False)
        row.prop(item, "seconds", text="")


class TEACH_OT_action_add(bpy.types.Operator):
    """Add an action after the selected one"""
    bl_idname = "teach.action_add"
    bl_label = "Add action"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        s = context.scene.teach
        a = s.actions.add()
        a.text, a.seconds = "walk", 2.0
        s.actions.move(len(s.actions) - 1, min(s.active + 1, len(s.actions) - 1))
        s.active = min(s.active + 1, len(s.actions) - 1)
        return {"FINISHED"}


class TEACH_OT_action_remove(bpy.types.Operator):
    """Remove the selected action"""
    bl_idname = "teach.action_remove"
    bl_label = "Remove action"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        s = context.scene.teach
        if 0 <= s.active < len(s.actions):
            s.actions.remove(s.active)
            s.active = max(0, min(s.active, len(s.actions) - 1))
        return {"FINISHED"}


class TEACH_OT_action_move(bpy.types.Operator):
    """Move the selected action up or down"""
    bl_idname = "teach.action_move"
    bl_label = "Move action"
    bl_options = {"REGISTER", "UNDO"}
    direction: bpy.props.IntProperty(default=-1)

    def execute(self, context):
        s = context.scene.teach
        to = s.active + self.direction
        if 0 <= s.active < len(s.actions) and 0 <= to < len(s.actions):
            s.actions.move(s.active, to)
            s.active = to
        return {"FINISHED"}


def _rest_heads():
    """Rest joint positions, the body stood up in Blender's (and teach's) Z-up world."""
    C = Matrix(teach.Y_UP_TO_Z_UP.tolist())
    heads = []
    for j, parent in enumerate(teach.PARENTS):
        offset = C @ Vector(teach.REST_OFFSETS[j].tolist())
        heads.append(offset if parent < 0 else heads[parent] + offset)
    return heads


def _build_armature(context, name):
    """A new armature object with the 22 SMPL bones, each pointing at its first child."""
    data = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, data)
    context.scene.collection.objects.link(obj)
    context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    heads = _rest_heads()
    children = {}
    for j, p in enumerate(teach.PARENTS):
        children.setdefault(p, []).append(j)
    bones = []
    for j, joint in enumerate(teach.JOINT_NAMES):
        b = data.edit_bones.new(joint)
        b.head = heads[j]
        kids = children.get(j, [])
        up = Vector((0, 0, 1)) if teach.PARENTS[j] < 0 else (heads[j] - heads[teach.PARENTS[j]]).normalized()
        if kids:  # toward the child that continues the chain (the spine, not a hip or collar)
            tail = heads[max(kids, key=lambda k: (heads[k] - heads[j]).normalized().dot(up))]
            if (tail - heads[j]).length < 0.02:  # a child at the same place: keep a visible bone
                tail = heads[j] + Vector((0, 0, 0.05))
        else:  # hands, feet, head: continue the parent's direction
            d = heads[j] - heads[teach.PARENTS[j]]
            tail = heads[j] + d.normalized() * 0.08
        b.tail = tail
        b.roll = 0
        if teach.PARENTS[j] >= 0:
            b.parent = bones[teach.PARENTS[j]]
        bones.append(b)
    bpy.ops.object.mode_set(mode="OBJECT")
    return obj


def _motion_samples(motion, fps):
    """Frame positions (in the motion's 30 fps frames) of each scene frame at `fps`."""
    n = int((motion.frames - 1) * fps / motion.fps + 1e-9) + 1
    return [i * motion.fps / fps for i in range(n)]


def _interpolated(motion, u):
    """Local rotations (quaternions) and the pelvis position at fractional frame u."""
    i0 = min(int(u), motion.frames - 1)
    i1 = min(i0 + 1, motion.frames - 1)
    a = u - i0
    rots = []
    for j in range(22):
        q0 = Matrix(motion.rotations[i0, j].tolist()).to_quaternion()
        if a < 1e-9:
            rots.append(q0)
            continue
        q1 = Matrix(motion.rotations[i1, j].tolist()).to_quaternion()
        rots.append(q0.slerp(q1, a))
    p0, p1 = Vector(motion.joints[i0, 0].tolist()), Vector(motion.joints[i1, 0].tolist())
    return rots, p0.lerp(p1, a)


def _key(action, path, group, keys):
    """The F-curves of each component of the property at `path` (made if missing), keyed at
    every (frame, value); keys the curves hold from the first of these frames on are replaced."""
    first = keys[0][0]
    for c in range(len(keys[0][1])):
        fc = action.fcurves.find(path, index=c) or action.fcurves.new(path, index=c, action_group=group)
        for k in [k for k in fc.keyframe_points if k.co[0] >= first - 1e-6][::-1]:
            fc.keyframe_points.remove(k)
        n = len(fc.keyframe_points)
        fc.keyframe_points.add(len(keys))
        for i, (f, value) in enumerate(keys):
            fc.keyframe_points[n + i].co = (f, value[c])
            fc.keyframe_points[n + i].interpolation = "BEZIER"
        fc.update()


def _key_motion(obj, action, motion, scene, first=0):
    """Keys the motion on `action` at the scene's frame rate from scene sample `first` on;
    returns the last scene frame."""
    fps = scene.render.fps / scene.render.fps_base
    C = Matrix(teach.Y_UP_TO_Z_UP.tolist())
    Ct = C.transposed()
    rest = {b.name: b.matrix_local.to_3x3() for b in obj.data.bones}
    head0 = obj.data.bones[teach.JOINT_NAMES[0]].head_local.copy()
    samples = _motion_samples(motion, fps)
    start = scene.frame_start
    keys = {j: [] for j in range(22)}  # per bone: (frame, quaternion)
    loc = []
    prev = [None] * 22
    for i, u in enumerate(samples):
        if i < max(first - 1, 0):  # the sample before `first` only sets the quaternions' hemisphere
            continue
        rots, pelvis = _interpolated(motion, u)
        frame = start + i
        for j, joint in enumerate(teach.JOINT_NAMES):
            B = rest[joint]
            R = rots[j].to_matrix()
            # teach: G_j = G_parent R_j in SMPL's Y-up body frame, stood up by G_root. Blender:
            # pose = pose_parent (rest_parent^-1 rest_j) basis_j; hence basis = B^T C R C^T B
            # (the root: B^T G_root C^T B).
            M = B.transposed() @ ((R @ Ct) if j == 0 else (C @ R @ Ct)) @ B
            q = M.to_quaternion()
            if prev[j] is not None and prev[j].dot(q) < 0:  # keep interpolation on the short arc
                q.negate()
            prev[j] = q
            if i >= first:
                keys[j].append((frame, q))
        if i >= first:
            loc.append((frame, rest[teach.JOINT_NAMES[0]].transposed() @ (pelvis - head0)))
    if not loc:
        return start + len(samples) - 1
    for j, joint in enumerate(teach.JOINT_NAMES):
        obj.pose.bones[joint].rotation_mode = "QUATERNION"
        _key(action, f'pose.bones["{joint}"].rotation_quaternion', joint, keys[j])
    _key(action, f'pose.bones["{teach.JOINT_NAMES[0]}"].location', teach.JOINT_NAMES[0], loc)
    return start + len(samples) - 1


def _animate(obj, motion, scene, name):
    """A new Action on `obj` at the scene's frame rate; the old one is dropped if unused."""
    action = bpy.data.actions.new(name)
    last = _key_motion(obj, action, motion, scene)
    if obj.animation_data is None:
        obj.animation_data_create()
    old = obj.animation_data.action
    obj.animation_data.action = action
    if old is not None and old.users == 0:
        bpy.data.actions.remove(old)
    return scene.frame_start, last


def _place_markers(obj, scene, motion):
    """Timeline markers with the action texts at their first frames; a previous run's go."""
    fps = scene.render.fps / scene.render.fps_base
    for name, frame in json.loads(obj.get("teach_markers", "[]")):
        for m in list(scene.timeline_markers):
            if m.name == name and m.frame == frame:
                scene.timeline_markers.remove(m)
                break
    placed, first = [], 0
    for text, n in zip(motion.texts, motion.lengths):
        frame = scene.frame_start + round(first * fps / motion.fps)
        scene.timeline_markers.new(text[:63], frame=frame)
        placed.append((text[:63], frame))
        first += n
    obj["teach_markers"] = json.dumps(placed)


class TEACH_OT_generate(bpy.types.Operator):
    """Generate the motion of the action list on an armature named after the prompt"""
    bl_idname = "teach.generate"
    bl_label = "Generate"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        if teach is None:
            self.report({"ERROR"}, IMPORT_ERROR)
            return {"CANCELLED"}
        s = context.scene.teach
        actions = [(a.text, a.seconds) for a in s.actions]
        if not actions:
            self.report({"ERROR"}, "TEACH: add at least one action")
            return {"CANCELLED"}
        try:
            model = _model(s.model_path)
            motion = model.generate(actions, seed=s.seed, slerp=s.slerp, align=s.align)
        except teach.TeachError as e:
            self.report({"ERROR"}, f"TEACH: {e}")
            return {"CANCELLED"}
        name = " + ".join(t for t, _ in actions)[:63]
        obj = bpy.data.objects.get(name)
        if obj is None or obj.type != "ARMATURE" or "teach_prompt" not in obj:
            if context.object and context.object.mode != "OBJECT":
                bpy.ops.object.mode_set(mode="OBJECT")
            obj = _build_armature(context, name)
        first, last = _animate(obj, motion, context.scene, name)
        _place_markers(obj, context.scene, motion)
        obj["teach_prompt"] = json.dumps({"actions": actions, "seed": s.seed, "slerp": s.slerp, "align": s.align,
                                          "model": model.path})
        context.scene.frame_start, context.scene.frame_end = first, last
        context.view_layer.objects.active = obj
        obj.select_set(True)
        self.report({"INFO"}, f"TEACH: {motion.frames} frames of {len(actions)} actions on '{name}'")
        return {"FINISHED"}


class TEACH_OT_append(bpy.types.Operator):
    """Append the next action to the selected TEACH armature's motion: its Action keeps the keys
    of every frame that does not change and gets the new ones"""
    bl_idname = "teach.append"
    bl_label = "Append action"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        if teach is None:
            self.report({"ERROR"}, IMPORT_ERROR)
            return {"CANCELLED"}
        obj = context.object
        if obj is None or obj.type != "ARMATURE" or "teach_prompt" not in obj or obj.animation_data is None \
                or obj.animation_data.action is None:
            self.report({"ERROR"}, "TEACH: select an armature made by Generate first")
            return {"CANCELLED"}
        s = context.scene.teach
        prompt = json.loads(obj["teach_prompt"])
        old = [tuple(a) for a in prompt["actions"]]
        new = (s.next_text, s.next_seconds)
        try:
            model = _model(prompt["model"])
            # A session of the old actions returns the frames that the next one cannot change
            # (docs/GENERATION.md, "Sessions"); the Action keeps their keys.
            session = model.session(seed=prompt["seed"], slerp=prompt["slerp"], align=prompt["align"])
            for a in old:
                session.append(a)
            kept = session.frames
            session.append(new)
            session.finish()
            motion = session.motion
        except teach.TeachError as e:
            self.report({"ERROR"}, f"TEACH: {e}")
            return {"CANCELLED"}
        scene = context.scene
        fps = scene.render.fps / scene.render.fps_base
        # Scene samples that interpolate only kept frames keep their keys.
        first = sum(1 for u in _motion_samples(motion, fps) if u <= kept - 1)
        last = _key_motion(obj, obj.animation_data.action, motion, scene, first)
        _place_markers(obj, scene, motion)
        prompt["actions"] = old + [new]
        obj["teach_prompt"] = json.dumps(prompt)
        a = s.actions.add()
        a.text, a.seconds = new
        scene.frame_end = last
        self.report({"INFO"}, f"TEACH: appended '{new[0]}': {motion.frames} frames, keys from frame "
                              f"{scene.frame_start + first} on")
        return {"FINISHED"}


class TEACH_PT_panel(bpy.types.Panel):
    bl_label = "TEACH"
    bl_idname = "TEACH_PT_panel"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "TEACH"

    def draw(self, context):
        layout = self.layout
        if teach is None:
            layout.label(text="teach module missing: run scripts/setup.sh", icon="ERROR")
            return
        s = context.scene.teach
        row = layout.row()
        row.template_list("TEACH_UL_actions", "", s, "actions", s, "active", rows=4)
        col = row.column(align=True)
        col.operator("teach.action_add", icon="ADD", text="")
        col.operator("teach.action_remove", icon="REMOVE", text="")
        col.separator()
        col.operator("teach.action_move", icon="TRIA_UP", text="").direction = -1
        col.operator("teach.action_move", icon="TRIA_DOWN", text="").direction = 1
        if 0 <= s.active < len(s.actions):
            box = layout.box()
            box.prop(s.actions[s.active], "text")
            box.prop(s.actions[s.active], "seconds")
        layout.prop(s, "model_path")
        row = layout.row(align=True)
        row.prop(s, "seed")
        row.prop(s, "slerp")
        layout.prop(s, "align")
        total = sum(a.seconds for a in s.actions)
        layout.label(text=f"{len(s.actions)} actions, {total:.1f} s")
        layout.operator("teach.generate", icon="ARMATURE_DATA")
        box = layout.box()
        box.label(text="Next action (on the selected armature)")
        row = box.row(align=True)
        row.prop(s, "next_text", text="")
        row.prop(s, "next_seconds", text="")
        box.operator("teach.append", icon="ADD")


CLASSES = (TEACH_PG_action, TEACH_PG_settings, TEACH_UL_actions, TEACH_OT_action_add, TEACH_OT_action_remove,
           TEACH_OT_action_move, TEACH_OT_generate, TEACH_OT_append, TEACH_PT_panel)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.Scene.teach = bpy.props.PointerProperty(type=TEACH_PG_settings)
    if IMPORT_ERROR:
        print("TEACH add-on:", IMPORT_ERROR)


def unregister():
    del bpy.types.Scene.teach
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
