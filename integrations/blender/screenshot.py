"""A screenshot of the add-on at work, in a real Blender window (Xvfb is fine):
  blender -b --factory-startup --python-expr "import bpy; bpy.ops.wm.save_as_mainfile(filepath='/tmp/e.blend')"
  xvfb-run -s "-screen 0 1600x900x24" blender --factory-startup --enable-event-simulate \
      --python-use-system-env /tmp/e.blend --python integrations/blender/screenshot.py -- build/teach_blender.zip OUT.png
(opening a file keeps the splash screen away; event simulation clicks the sidebar's TEACH tab,
which Blender 3.4's API cannot select). Installs the zip, generates three actions, frames the
armature at mid-motion, saves the whole window and quits."""

import sys

import bpy
from mathutils import Euler

TAB_OFFSET = 165  # from the sidebar's top to the middle of the TEACH tab, at the default UI scale

zip_path, out_png = sys.argv[sys.argv.index("--") + 1:][:2]
bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
bpy.ops.preferences.addon_enable(module="teach_blender")
for name in ("Cube", "Light", "Camera"):
    if name in bpy.data.objects:
        bpy.data.objects.remove(bpy.data.objects[name])
s = bpy.context.scene.teach
for text, secs in [("walk", 2.0), ("wave hello", 1.5), ("sit down", 2.0)]:
    a = s.actions.add()
    a.text, a.seconds = text, secs
s.active = 1
bpy.context.scene.render.fps = 30
bpy.ops.teach.generate()
bpy.context.scene.frame_set(75)  # in the wave


def view3d():
    win = bpy.context.window_manager.windows[0]
    for area in win.screen.areas:
        if area.type == "VIEW_3D":
            region = next(r for r in area.regions if r.type == "WINDOW")
            return win, area, region
    raise RuntimeError("no 3D viewport")


def shoot():
    win, area, region = view3d()
    space = area.spaces.active
    space.show_region_ui = True
    space.overlay.show_bones = True
    r3d = space.region_3d
    r3d.view_perspective = "PERSP"
    r3d.view_rotation = Euler((1.25, 0, 0.6)).to_quaternion()  # a three-quarter view from the front
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.ops.view3d.view_selected()
    bpy.app.timers.register(click_tab, first_interval=1.0)


def click_tab():
    win, area, _ = view3d()
    ui = next(r for r in area.regions if r.type == "UI")
    print("screenshot: sidebar at", ui.x, ui.y, ui.width, ui.height)
    # The category tabs run down the sidebar's right edge, one every ~44 px: Item, Tool, View, TEACH.
    x, y = ui.x + ui.width - 10, ui.y + ui.height - TAB_OFFSET
    win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
    win.event_simulate(type="LEFTMOUSE", value="PRESS", x=x, y=y)
    win.event_simulate(type="LEFTMOUSE", value="RELEASE", x=x, y=y)
    win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=ui.x - 300, y=y)
    bpy.app.timers.register(save, first_interval=1.0)


def save():
    win, area, region = view3d()
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.ops.screen.screenshot(filepath=out_png)
    print("screenshot:", out_png)
    bpy.ops.wm.quit_blender()


bpy.app.timers.register(shoot, first_interval=2.0)
