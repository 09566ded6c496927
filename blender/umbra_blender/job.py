"""A render from Blender, as steps: export the scene, render it (locally, or submit it to the
farm, watch it and fetch the frames), import the result into the compositor. `RenderJob.steps()`
is a generator that yields while a command runs, so the operator can drive it from a timer
(Blender stays responsive; Esc cancels) and a headless script can drive it in a loop.

Where things go, for a .blend at DIR/shot.blend and its scene "Scene":
    DIR/umbra/Scene/scene.json, DIR/umbra/Scene/assets/   the export (kept: it is the job)
    DIR/umbra/Scene/render/Scene.####.exr (+ .png)        the frames, local or fetched
On the farm the output is shot/Scene.####.exr below the coordinator's --output-root.
An unsaved file uses Blender's temporary folder instead of DIR.
"""

import os
import time

import bpy

from . import compositor, export, runner


def safe_name(name):
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name) or "scene"


class RenderJob:
    def __init__(self, scene, prefs, farm=False, animation=True):
        self.scene = scene
        self.prefs = prefs
        self.farm = farm
        self.frames = ((scene.frame_start, scene.frame_end) if animation
                       else (scene.frame_current, scene.frame_current))
        blend = bpy.data.filepath
        base = os.path.dirname(blend) if blend else bpy.app.tempdir
        self.blend_name = safe_name(os.path.splitext(os.path.basename(blend))[0] or "untitled")
        self.scene_name = safe_name(scene.name)
        folder = bpy.path.abspath(prefs.job_folder) if prefs.job_folder else ""
        self.dir = os.path.join(folder or os.path.join(base, "umbra"), self.scene_name)
        self.scene_json = os.path.join(self.dir, "scene.json")
        self.render_dir = os.path.join(self.dir, "render")
        self.pattern = runner.output_pattern(self.render_dir, self.scene_name)
        self.status = "starting"
        self.progress = 0.0
        self.warnings = []
        self.run = None
        self.job_id = None
        self.group = None
        self.umbra = runner.find_umbra(prefs.umbra_path)
        self.settings = runner.FarmSettings(
            prefs.coordinator, prefs.token_file, prefs.tls_ca, prefs.tls_cert, prefs.tls_key,
            prefs.tls_server_name) if farm else None
        self.cancelled = False
        self.log = []  # the commands run, for the Info editor

    def _wait(self, run, what, weight=(0.0, 1.0)):
        self.run = run
        self.log.append(" ".join(run.argv))
        while run.poll() is None:
            if self.cancelled:
                run.cancel()
                raise runner.UmbraError("cancelled")
            self.progress = weight[0] + (weight[1] - weight[0]) * run.progress
            self.status = "%s %d%%" % (what, int(100 * run.progress))
            yield
        if run.proc.returncode != 0:
            raise runner.UmbraError(run.error())

    def steps(self):
        self.status = "exporting"
        yield
        self.warnings = export.export_scene(self.scene_json, self.frames, self.scene)
        os.makedirs(self.render_dir, exist_ok=True)
        if not self.farm:
            yield from self._wait(runner.render_local(self.umbra, self.scene_json, self.pattern,
                                                      self.frames), "rendering")
        else:
            out = "%s/%s.####.exr" % (self.blend_name, self.scene_name)
            submit = runner.submit(self.umbra, self.settings, self.scene_json, out, self.frames)
            yield from self._wait(submit, "submitting", (0.0, 0.0))
            if not submit.stdout or not submit.stdout[0].strip():
                raise runner.UmbraError("umbra submit printed no job id")
            self.job_id = submit.stdout[0].strip()
            self.log.append("submitted job %s" % self.job_id)
            yield from self._wait(runner.watch(self.umbra, self.settings, self.job_id),
                                  "job %s" % self.job_id, (0.0, 0.95))
            yield from self._wait(runner.fetch(self.umbra, self.settings, self.job_id,
                                               self.render_dir), "fetching", (0.95, 1.0))
        self.status = "importing"
        yield
        first = runner.frame_file(self.pattern, self.frames[0])
        info = runner.result_info(self.umbra, first)
        self.group = compositor.import_result(first, self.frames, info, self.scene)
        self.progress = 1.0
        self.status = "done: %d frame(s) in %s" % (self.frames[1] - self.frames[0] + 1,
                                                  self.render_dir)

    def cancel(self):
        """Stops the command in hand; a farm job is cancelled on the coordinator too."""
        self.cancelled = True
        if self.run is not None:
            self.run.cancel()
        if self.farm and self.job_id:
            runner.cancel_job(self.umbra, self.settings, self.job_id)

    def run_blocking(self):
        """Headless: every step to the end (raises UmbraError on failure)."""
        for _ in self.steps():
            time.sleep(0.05)
        return self
