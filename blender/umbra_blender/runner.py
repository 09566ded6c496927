"""Runs the `umbra` command line for the add-on: a local render, or a farm job (submit, watch,
fetch), and reads a result's layers with `umbra info --json`. No bpy here: the operators in
__init__.py poll a `Run` from a timer (so Blender stays responsive and Esc cancels), and headless
scripts call `Run.wait()`.

Every command is the CLI a pipeline would type (docs/farm.md), so what the add-on does can be
repeated by hand from the command it logs.
"""

import json
import os
import queue
import re
import shutil
import signal
import subprocess
import threading

# The CLI's progress lines when stderr is not a terminal (cli/progress.cpp):
# "render: 40% (...)", "frame 3: 40% (...)", "JOB_ID: 40% (12/30 tasks, 3.1s)".
PROGRESS = re.compile(r"^(?:frame (\d+)|[^:]+): (\d+)% \((\d+)/(\d+) ")


class UmbraError(RuntimeError):
    """A command failed; the message is its last error line (the CLI's are short and clear)."""


def find_umbra(configured=""):
    """The umbra executable: the configured path, else $UMBRA, else `umbra` on PATH."""
    for c in (configured, os.environ.get("UMBRA", "")):
        if c:
            c = os.path.abspath(os.path.expanduser(c))
            if os.path.isfile(c) and os.access(c, os.X_OK):
                return c
            raise UmbraError("the umbra executable %s does not exist or cannot be run" % c)
    found = shutil.which("umbra")
    if not found:
        raise UmbraError("no umbra executable: set its path in the add-on's preferences "
                         "(Edit > Preferences > Add-ons > Umbra) or put it on PATH")
    return found


class FarmSettings:
    """Where the coordinator is and how to speak to it (the CLI's own options)."""

    def __init__(self, coordinator="", token_file="", tls_ca="", tls_cert="", tls_key="",
                 tls_server_name=""):
        self.coordinator = coordinator
        self.token_file = token_file
        self.tls_ca = tls_ca
        self.tls_cert = tls_cert
        self.tls_key = tls_key
        self.tls_server_name = tls_server_name

    def args(self):
        if not self.coordinator:
            raise UmbraError("no coordinator address (HOST:PORT) in the add-on's preferences")
        out = ["--coordinator", self.coordinator]
        for flag, value in (("--token-file", self.token_file), ("--tls-ca", self.tls_ca),
                            ("--tls-cert", self.tls_cert), ("--tls-key", self.tls_key),
                            ("--tls-server-name", self.tls_server_name)):
            if value:
                out += [flag, os.path.expanduser(value) if flag != "--tls-server-name" else value]
        return out


class Run:
    """One command in the background: its progress (0..1) and the lines it printed."""

    def __init__(self, argv, frames=1):
        self.argv = argv
        self.frames = max(1, frames)
        self.progress = 0.0
        self.lines = []
        self.stdout = []
        self._frame_index = {}
        self._queue = queue.Queue()
        try:
            self.proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                         text=True, errors="replace")
        except OSError as e:
            raise UmbraError("cannot run %s: %s" % (argv[0], e.strerror))
        self._readers = [
            threading.Thread(target=self._read, args=(stream, sink), daemon=True)
            for stream, sink in ((self.proc.stderr, self.lines), (self.proc.stdout, self.stdout))]
        for t in self._readers:
            t.start()

    def _read(self, stream, sink):
        for line in stream:
            self._queue.put((sink, line.rstrip("\n")))
        self._queue.put((sink, None))

    def poll(self):
        """Takes in what was printed; returns None while running, else the exit code."""
        while True:
            try:
                sink, line = self._queue.get_nowait()
            except queue.Empty:
                break
            if line is None:
                continue
            sink.append(line)
            m = PROGRESS.match(line)
            if m and sink is self.lines:
                done = int(m.group(3)) / max(1, int(m.group(4)))
                if m.group(1):  # a sequence: the frame's place in it, then the frame's part
                    i = self._frame_index.setdefault(m.group(1), len(self._frame_index))
                    self.progress = min(1.0, (i + done) / self.frames)
                else:
                    self.progress = done
        return self.proc.poll()

    def wait(self):
        code = self.proc.wait()
        for t in self._readers:
            t.join(timeout=5)
        self.poll()
        return code

    def cancel(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()

    def error(self):
        """The command's message: its last line that says "error", else its last line."""
        for line in reversed(self.lines):
            if "error" in line:
                return line
        return self.lines[-1] if self.lines else "%s exited with %s" % (
            os.path.basename(self.argv[0]), self.proc.returncode)


def output_pattern(out_dir, name):
    """Umbra's output pattern for a sequence: NAME.####.exr (Blender's image sequences read the
    number before the extension)."""
    return os.path.join(out_dir, "%s.####.exr" % name)


def frame_file(pattern, frame):
    return pattern.replace("####", "%04d" % frame)


def render_local(umbra, scene_json, pattern, frames, threads=0):
    argv = [umbra, "render", scene_json, "-o", pattern, "--frames", "%d-%d" % frames]
    if threads:
        argv += ["--threads", str(threads)]
    return Run(argv, frames[1] - frames[0] + 1)


def submit(umbra, farm, scene_json, output_name, frames, priority=0):
    """Uploads what the coordinator lacks and queues the job; the job id is the first line the
    command prints (`Run.stdout[0]`)."""
    argv = [umbra, "submit", scene_json, "-o", output_name, "--frames", "%d-%d" % frames]
    if priority:
        argv += ["--priority", str(priority)]
    return Run(argv + farm.args())


def watch(umbra, farm, job_id):
    return Run([umbra, "watch", job_id] + farm.args())


def cancel_job(umbra, farm, job_id):
    Run([umbra, "cancel", job_id] + farm.args()).wait()


def fetch(umbra, farm, job_id, out_dir):
    return Run([umbra, "fetch", job_id, out_dir] + farm.args())


class ResultInfo:
    """What the add-on needs of a result: its size and its parts as (part name, [casters]) in
    file order (the main image has no casters)."""

    def __init__(self, width, height, parts):
        self.width, self.height, self.parts = width, height, parts


def result_info(umbra, exr):
    """From `umbra info --json`, so the add-on never parses EXR bytes itself."""
    r = Run([umbra, "info", "--json", exr])
    if r.wait() != 0:
        raise UmbraError(r.error())
    doc = json.loads("\n".join(r.stdout))
    parts = []
    for part in doc["parts"]:
        casters = part.get("casters", "")
        parts.append((part["name"], [c for c in casters.split(",") if c]))
    first = doc["parts"][0]
    return ResultInfo(int(first["width"]), int(first["height"]), parts)
