"""The add-on without the teach module (ctest blender.addon, second run): it still registers, and
Generate reports in one line how to install the module."""
import sys

import bpy

sys.modules["teach"] = None  # `import teach` now raises ImportError, as on a machine without it
zip_path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
bpy.ops.preferences.addon_enable(module="teach_blender")
try:
    bpy.ops.teach.generate()
    raise AssertionError("Generate ran without the teach module")
except RuntimeError as e:
    message = str(e).strip()
    assert "run scripts/setup.sh" in message and "\n" not in message, message
    print("blender.addon: without the module:", message)
