"""The artist's round trip, headless (tests/blender/test_blender_round_trip.cpp), on a saved
.blend whose casters are set (tests/blender/smoke_scene.py):

  1. install the add-on's zip and enable it, as an artist would; set its preferences (the umbra
     executable, the coordinator, a job folder);
  2. "Render with Umbra" on this computer, the current frame (frame 8);
  3. "Render on the farm", the whole animation: export, submit, watch, fetch, import: the frames
     become a multilayer image sequence in the compositor with the "Umbra Shadow Layers" group
     wired to the Composite node;
  4. on frame 8, render the compositor three ways into OUT_DIR: as rendered (comp_main), the
     caster's shadow removed (comp_removed) and faded by half and tinted blue (comp_tinted), each
     as a float EXR (checked against the layers' arithmetic) and a PNG (to look at);
  5. cancel, as Esc does: a big local render once it reports progress (the umbra process must
     be gone), then a big farm job once it is being watched (printed: "cancelled job ID", for
     the test to check the coordinator's state).

  blender -b SCENE.blend --python tests/blender/farm_round_trip.py -- \
      ADDON_ZIP UMBRA COORDINATOR OUT_DIR CASTER [WxH SPP]

Run with BLENDER_USER_SCRIPTS and BLENDER_USER_CONFIG pointing into OUT_DIR, so the install does
not touch the user's Blender. Exits non-zero with a message on any failure.
"""
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene_kit as kit  # noqa: E402


def fail(msg):
    kit.fail(msg, "farm_round_trip")


def main():
    args = kit.script_args()
    zip_path, umbra, coordinator, out, caster = args[:5]
    scene = bpy.context.scene
    if len(args) >= 7:  # a bigger picture for the documentation
        w, h = args[5].split("x")
        scene.render.resolution_x, scene.render.resolution_y = int(w), int(h)
        scene.cycles.samples = int(args[6])
    os.makedirs(out, exist_ok=True)

    prefs = kit.install_addon(zip_path, umbra, coordinator)

    scene.frame_set(8)
    prefs.job_folder = os.path.join(out, "local")
    if bpy.ops.umbra.render(where="LOCAL", animation=False) != {"FINISHED"}:
        fail("the local render did not finish")
    prefs.job_folder = os.path.join(out, "farm")
    if bpy.ops.umbra.render(where="FARM", animation=True) != {"FINISHED"}:
        fail("the farm render did not finish")

    tree = scene.node_tree
    group = tree.nodes.get("Umbra Shadow Layers")
    if group is None:
        fail("no Umbra Shadow Layers node in the compositor after the import")
    image = tree.nodes["Umbra Image"].image
    if image.source != "SEQUENCE":
        fail("the farm's eight frames were not loaded as a sequence (%s)" % image.source)
    comp = next(n for n in tree.nodes if n.type == "COMPOSITE")
    if not comp.inputs["Image"].is_linked or comp.inputs["Image"].links[0].from_node != group:
        fail("the Composite node is not fed by the Umbra Shadow Layers group")
    remove, fade, tint = (group.inputs["%s %s" % (caster, c)] for c in ("Remove", "Fade", "Tint"))

    scene.frame_set(8)
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    settings = scene.render.image_settings
    for name, (r, f, t) in (("comp_main", (0, 0, (1, 1, 1, 1))),
                            ("comp_removed", (1, 0, (1, 1, 1, 1))),
                            ("comp_tinted", (0, 0.5, (0.25, 0.45, 1, 1)))):
        remove.default_value, fade.default_value, tint.default_value = r, f, t
        for fmt, ext in (("OPEN_EXR", "exr"), ("PNG", "png")):
            settings.file_format = fmt
            if fmt == "OPEN_EXR":
                settings.color_depth = "32"
            else:
                settings.color_depth = "8"
                settings.color_mode = "RGB"
            scene.render.filepath = os.path.join(out, "%s.%s" % (name, ext))
            bpy.ops.render.render(write_still=True)
    bpy.ops.wm.save_as_mainfile(filepath=os.path.join(out, "composited.blend"))

    # File > Import > Umbra result, picking a frame in the middle of the fetched run.
    picked = os.path.join(out, "farm", "Scene", "render", "Scene.0003.exr")
    if bpy.ops.umbra.import_result(filepath=picked, sequence=True) != {"FINISHED"}:
        fail("importing %s did not finish" % picked)
    src = tree.nodes["Umbra Image"]
    got = (src.image.source, src.frame_start, src.frame_duration, src.frame_offset)
    if got != ("SEQUENCE", 1, 8, 0):
        fail("the import of frame 3 is not the sequence of frames 1-8: %s" % (got,))

    # Esc: the operator's modal handler calls RenderJob.cancel(); the same steps, driven here.
    import time
    from umbra_blender import job as render_job
    scene.render.resolution_x, scene.render.resolution_y = 640, 480
    scene.cycles.samples = 1024
    prefs.job_folder = os.path.join(out, "cancel_local")
    j = render_job.RenderJob(scene, prefs, farm=False, animation=False)
    start = time.time()
    for _ in j.steps():
        if j.progress > 0:
            break
        if time.time() - start > 120:
            fail("the local render reported no progress in 120 s")
        time.sleep(0.05)
    else:
        fail("the big local render finished before it could be cancelled")
    j.cancel()
    if j.run.proc.poll() is None:
        fail("umbra render still runs after cancel")
    print("farm_round_trip: local render cancelled at %.0f%% (%s)" % (100 * j.progress, j.status))
    prefs.job_folder = os.path.join(out, "cancel_farm")
    j = render_job.RenderJob(scene, prefs, farm=True, animation=True)
    for _ in j.steps():
        if j.job_id and j.status.startswith("job"):
            break
        time.sleep(0.05)
    else:
        fail("the big farm job finished before it could be cancelled")
    j.cancel()
    print("farm_round_trip: cancelled job %s" % j.job_id)
    print("farm_round_trip: ok")


kit.run_script(main, "farm_round_trip")
