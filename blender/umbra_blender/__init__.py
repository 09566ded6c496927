"""Umbra for Blender: mark shadow casters and catchers, render the scene (and its smoke) with
Umbra locally or on the farm, and get the shadow layers back in the compositor.

  export.py, volumes.py  the scene -> Umbra's JSON (also headless: blender/umbra_export.py)
  runner.py              the umbra command line (render, submit, watch, fetch, info)
  job.py                 a render from Blender as steps: export, render or farm, import
  compositor.py          the result as a multilayer image and the "Umbra Shadow Layers" group
This file only registers the user interface.
"""

bl_info = {
    "name": "Umbra shadow layers",
    "author": "Umbra",
    "version": (0, 2, 0),
    "blender": (3, 4, 0),
    "location": "Render Properties > Umbra; File > Export/Import; Object Properties > Umbra",
    "description": "Render shadow layers of objects and smoke with Umbra, locally or on a farm, "
                   "and composite them",
    "category": "Render",
}

import os

try:
    import bpy
    from bpy.props import BoolProperty, EnumProperty, FloatProperty, StringProperty
    from bpy_extras.io_utils import ExportHelper, ImportHelper
except ImportError:  # imported outside Blender (packaging, linting)
    bpy = None

if bpy is not None:

    class UMBRA_OT_export(bpy.types.Operator, ExportHelper):
        """Write the scene as an Umbra scene file with its assets beside it"""
        bl_idname = "umbra.export"
        bl_label = "Export Umbra scene"
        filename_ext = ".json"
        filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

        def execute(self, context):
            from . import export
            try:
                warnings = export.export_scene(self.filepath)
            except Exception as e:
                self.report({"ERROR"}, "Umbra export failed: %s" % e)
                return {"CANCELLED"}
            for w in warnings:
                self.report({"WARNING"}, w)
            self.report({"INFO"}, "Umbra scene written to %s" % self.filepath)
            return {"FINISHED"}

    class UMBRA_PT_object(bpy.types.Panel):
        """Per-object shadow roles (objects in the collections 'Umbra Casters' and 'Umbra
        Catchers' count too, so scripts can set them)"""
        bl_label = "Umbra"
        bl_space_type = "PROPERTIES"
        bl_region_type = "WINDOW"
        bl_context = "object"

        def draw(self, context):
            o = context.object
            col = self.layout.column()
            col.prop(o, "umbra_caster")
            sub = col.column()
            sub.enabled = o.umbra_caster
            sub.prop(o, "umbra_skip_probability")
            col.prop(o, "umbra_catcher")

    class UMBRA_AP_preferences(bpy.types.AddonPreferences):
        """Where Umbra is and how to reach the farm (the CLI's own options, docs/farm.md)."""
        bl_idname = __name__
        umbra_path: StringProperty(
            name="umbra executable", subtype="FILE_PATH",
            description="Path of the umbra command (empty: $UMBRA, else umbra on PATH)")
        job_folder: StringProperty(
            name="Job folder", subtype="DIR_PATH",
            description="Where exports and frames go (empty: umbra/ beside the .blend file)")
        coordinator: StringProperty(name="Coordinator", description="HOST:PORT of the farm")
        token_file: StringProperty(name="Token file", subtype="FILE_PATH",
                                   description="File holding the coordinator's client token")
        tls_ca: StringProperty(name="TLS CA", subtype="FILE_PATH",
                               description="Speak TLS, verifying the coordinator with this CA")
        tls_cert: StringProperty(name="TLS certificate", subtype="FILE_PATH",
                                 description="Client certificate (PEM), for mutual TLS")
        tls_key: StringProperty(name="TLS key", subtype="FILE_PATH",
                                description="The client certificate's key (PEM)")
        tls_server_name: StringProperty(
            name="TLS server name",
            description="Verify the coordinator's certificate for this name instead of the host's")

        def draw(self, context):
            col = self.layout.column()
            col.prop(self, "umbra_path")
            col.prop(self, "job_folder")
            box = col.box()
            box.label(text="Farm")
            for p in ("coordinator", "token_file", "tls_ca", "tls_cert", "tls_key",
                      "tls_server_name"):
                box.prop(self, p)

    def preferences(context):
        addon = context.preferences.addons.get(__name__)
        if addon is None:
            raise RuntimeError("the Umbra add-on is not enabled")
        return addon.preferences

    class UMBRA_OT_render(bpy.types.Operator):
        """Render the scene's frames and shadow layers with Umbra, then load them into the
        compositor with the Umbra Shadow Layers node group (Esc cancels)"""
        bl_idname = "umbra.render"
        bl_label = "Render with Umbra"
        where: EnumProperty(name="Where", items=(
            ("LOCAL", "This computer", "Run umbra render here"),
            ("FARM", "Farm", "Submit to the coordinator in the add-on's preferences, follow "
                             "the job and fetch its frames")), default="LOCAL")
        animation: BoolProperty(name="Animation", default=False,
                                description="The scene's frame range (else the current frame)")
        _timer = None
        _job = None
        _steps = None

        def _start(self, context):
            from . import job
            self._job = job.RenderJob(context.scene, preferences(context),
                                      farm=self.where == "FARM", animation=self.animation)
            self._steps = self._job.steps()

        def _finish(self, context, error=None):
            j = self._job
            for w in j.warnings:
                self.report({"WARNING"}, w)
            for line in j.log:
                self.report({"INFO"}, "umbra: %s" % line)
            if error:
                self.report({"ERROR"}, "Umbra: %s" % error)
                return {"CANCELLED"}
            self.report({"INFO"}, "Umbra: %s" % j.status)
            return {"FINISHED"}

        def execute(self, context):  # blocking: headless scripts and background mode
            try:
                self._start(context)
                self._job.run_blocking()
            except Exception as e:
                return self._finish(context, e) if self._job else self._report(e)
            return self._finish(context)

        def _report(self, e):
            self.report({"ERROR"}, "Umbra: %s" % e)
            return {"CANCELLED"}

        def invoke(self, context, event):
            if bpy.app.background:
                return self.execute(context)
            try:
                self._start(context)
            except Exception as e:
                return self._report(e)
            wm = context.window_manager
            self._timer = wm.event_timer_add(0.2, window=context.window)
            wm.progress_begin(0, 100)
            wm.modal_handler_add(self)
            return {"RUNNING_MODAL"}

        def _end_modal(self, context):
            wm = context.window_manager
            wm.event_timer_remove(self._timer)
            wm.progress_end()
            context.workspace.status_text_set(None)

        def modal(self, context, event):
            if event.type == "ESC":
                self._job.cancel()
                self._end_modal(context)
                return self._finish(context, "cancelled")
            if event.type != "TIMER":
                return {"PASS_THROUGH"}
            try:
                next(self._steps)
            except StopIteration:
                self._end_modal(context)
                return self._finish(context)
            except Exception as e:
                self._end_modal(context)
                return self._finish(context, e)
            context.window_manager.progress_update(int(100 * self._job.progress))
            context.workspace.status_text_set("Umbra: %s  (Esc cancels)" % self._job.status)
            return {"RUNNING_MODAL"}

    class UMBRA_OT_import(bpy.types.Operator, ImportHelper):
        """Load an Umbra result (a frame, or with Sequence the whole NAME.####.exr run the frame
        belongs to) into the compositor with the Umbra Shadow Layers node group"""
        bl_idname = "umbra.import_result"
        bl_label = "Import Umbra result"
        filename_ext = ".exr"
        filter_glob: StringProperty(default="*.exr", options={"HIDDEN"})
        sequence: BoolProperty(name="Sequence", default=True,
                               description="Load the scene's frame range of NAME.####.exr")

        def execute(self, context):
            from . import compositor, runner
            import re
            try:
                umbra = runner.find_umbra(preferences(context).umbra_path)
                info = runner.result_info(umbra, self.filepath)
                m = re.search(r"(\d+)\.exr$", self.filepath)
                frames = (int(m.group(1)),) * 2 if m else (1, 1)
                first_file = self.filepath
                if self.sequence and m:
                    def numbered(f):
                        return self.filepath[:m.start(1)] + "%0*d.exr" % (len(m.group(1)), f)
                    first = last = frames[0]
                    while first > 0 and os.path.exists(numbered(first - 1)):
                        first -= 1
                    while os.path.exists(numbered(last + 1)):
                        last += 1
                    frames, first_file = (first, last), numbered(first)
                compositor.import_result(first_file, frames, info, context.scene)
            except Exception as e:
                self.report({"ERROR"}, "Umbra import failed: %s" % e)
                return {"CANCELLED"}
            self.report({"INFO"}, "Umbra result loaded: %d layer(s)" % sum(
                1 for n, cs in info.parts if cs and n.startswith("shadow_")))
            return {"FINISHED"}

    class UMBRA_PT_render(bpy.types.Panel):
        """Render Properties > Umbra: render here or on the farm"""
        bl_label = "Umbra"
        bl_space_type = "PROPERTIES"
        bl_region_type = "WINDOW"
        bl_context = "render"

        def draw(self, context):
            col = self.layout.column(align=True)
            for where, label, icon in (("LOCAL", "Render with Umbra", "RENDER_STILL"),
                                       ("FARM", "Render on the farm", "NETWORK_DRIVE")):
                row = col.row(align=True)
                op = row.operator(UMBRA_OT_render.bl_idname, text=label, icon=icon)
                op.where, op.animation = where, False
                op = row.operator(UMBRA_OT_render.bl_idname, text="Animation",
                                  icon="RENDER_ANIMATION")
                op.where, op.animation = where, True
            self.layout.operator(UMBRA_OT_import.bl_idname, icon="IMAGE_DATA")

    def menu_export(self, context):
        self.layout.operator(UMBRA_OT_export.bl_idname, text="Umbra scene (.json)")

    def menu_import(self, context):
        self.layout.operator(UMBRA_OT_import.bl_idname, text="Umbra result (.exr)")

    CLASSES = (UMBRA_AP_preferences, UMBRA_OT_export, UMBRA_OT_render, UMBRA_OT_import,
               UMBRA_PT_object, UMBRA_PT_render)

    def register():
        bpy.types.Object.umbra_caster = BoolProperty(
            name="Shadow caster", description="Render this object's shadow as a layer")
        bpy.types.Object.umbra_skip_probability = FloatProperty(
            name="Skip probability", default=0.5, min=0.01, max=0.99,
            description="How often a path skips the caster (0.5 suits most scenes)")
        bpy.types.Object.umbra_catcher = BoolProperty(
            name="Shadow catcher",
            description="Measure shadows on this object (default: every non-caster)")
        for c in CLASSES:
            bpy.utils.register_class(c)
        bpy.types.TOPBAR_MT_file_export.append(menu_export)
        bpy.types.TOPBAR_MT_file_import.append(menu_import)

    def unregister():
        bpy.types.TOPBAR_MT_file_import.remove(menu_import)
        bpy.types.TOPBAR_MT_file_export.remove(menu_export)
        for c in reversed(CLASSES):
            bpy.utils.unregister_class(c)
        del bpy.types.Object.umbra_caster
        del bpy.types.Object.umbra_skip_probability
        del bpy.types.Object.umbra_catcher
