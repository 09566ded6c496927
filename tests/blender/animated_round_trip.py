"""The animated shot (tests/blender/animated_shot.py) through the installed add-on, headless
(tests/blender/test_blender_animation.cpp): "Render with Umbra" and "Render on the farm", each
for the whole animation, into OUT_DIR/local and OUT_DIR/farm; the farm's frames come back into
the compositor as a 12-frame image sequence wired through the "Umbra Shadow Layers" group.

  blender -b shot.blend --python tests/blender/animated_round_trip.py -- \\
      ADDON_ZIP UMBRA COORDINATOR OUT_DIR SPP

Run with BLENDER_USER_SCRIPTS and BLENDER_USER_CONFIG pointing into OUT_DIR. Prints
"animated_round_trip: ok" at the end; exits non-zero with a message on any failure.
"""
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene_kit as kit  # noqa: E402


def fail(msg):
    kit.fail(msg, "animated_round_trip")


def main():
    zip_path, umbra, coordinator, out, spp = kit.script_args()[:5]
    scene = bpy.context.scene
    scene.cycles.samples = int(spp)
    prefs = kit.install_addon(zip_path, umbra, coordinator)
    for where in ("LOCAL", "FARM"):
        prefs.job_folder = os.path.join(out, where.lower())
        if bpy.ops.umbra.render(where=where, animation=True) != {"FINISHED"}:
            fail("the %s render of the animation did not finish" % where.lower())
    tree = scene.node_tree
    image = tree.nodes["Umbra Image"]
    got = (image.image.source, image.frame_start, image.frame_duration)
    if got != ("SEQUENCE", 1, 12):
        fail("the farm's frames are not a 12-frame sequence in the compositor: %s" % (got,))
    group = tree.nodes.get("Umbra Shadow Layers")
    comp = next(n for n in tree.nodes if n.type == "COMPOSITE")
    if group is None or comp.inputs["Image"].links[0].from_node != group:
        fail("the Composite node is not fed by the Umbra Shadow Layers group")
    if "slider Remove" not in group.inputs:
        fail("the group has no control for the caster 'slider': %s" % list(group.inputs.keys()))
    print("animated_round_trip: ok")


kit.run_script(main, "animated_round_trip")
