"""A shot's values over time -> the scene format's keyframes (docs/scene-format.md, "Sequences").

The exporter evaluates the scene at every frame of the range and, with motion blur, at every
motion step of each frame's shutter (the times Cycles samples). Each value it writes is
recorded at those times; a value that is the same at all of them is written plain (a static
scene exports as a still does), one that changes becomes `{"keyframes": [...]}` with a keyframe
wherever the linear interpolation of its neighbours would not give it. Umbra interpolates
numbers linearly and resolves the document at the same frames and motion steps, so every
sampled time renders exactly what Blender evaluated there.
"""

import math


def shutter(scene):
    """(open, close) in frames relative to the frame, as Cycles 3.4 places it
    (BlenderSync::sync_motion): Start on Frame [0, S], Center [-S/2, S/2], End [-S, 0]; None
    without motion blur."""
    r = scene.render
    if not r.use_motion_blur or r.motion_blur_shutter <= 0:
        return None
    s = float(r.motion_blur_shutter)
    position = getattr(scene.cycles, "motion_blur_position", "CENTER") if hasattr(scene, "cycles") \
        else "CENTER"
    if position == "START":
        return (0.0, s)
    if position == "END":
        return (-s, 0.0)
    return (-s / 2, s / 2)


def object_motion_steps(obj):
    """Cycles 3.4's motion steps of an object (util.h object_motion_steps): 2^steps + 1, at most
    129; 0 when the object's motion blur is off."""
    c = getattr(obj, "cycles", None)
    if c is not None and not getattr(c, "use_motion_blur", True):
        return 0
    steps = int(getattr(c, "motion_steps", 1)) if c is not None else 1
    return min(2 ** steps + 1, 129)


def step_times(frame, open_close, steps):
    """The motion steps of `frame`: `steps` times evenly over its shutter."""
    a, b = open_close
    return [frame + a + (b - a) * k / (steps - 1) for k in range(steps)]


def split_time(t):
    """A time as Blender's frame_set wants it: (integer frame, sub-frame in [0, 1))."""
    f = math.floor(t + 1e-9)
    return int(f), max(0.0, t - f)


def _same(a, b, tol):
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return abs(a - b) <= tol * max(1.0, abs(a), abs(b))
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y, tol) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k], tol) for k in a)
    return a == b


def _lerp(a, b, t):
    if isinstance(a, bool):
        return a if t < 1 else b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return a + (b - a) * t
    if isinstance(a, list):
        return [_lerp(x, y, t) for x, y in zip(a, b)]
    if isinstance(a, dict):
        return {k: _lerp(a[k], b[k], t) for k in a}
    return a


def _shape(v):
    """The structure keyframes must share: keys, lengths, strings (numbers may differ)."""
    if isinstance(v, bool):
        return "bool"
    if isinstance(v, (int, float)):
        return "num"
    if isinstance(v, list):
        return [_shape(x) for x in v]
    if isinstance(v, dict):
        return {k: _shape(x) for k, x in v.items()}
    return v


def merge(samples, tol=1e-6):
    """`samples`: [(time, value)], times increasing, each value JSON-like. Returns (the value to
    write, None) or (the first value, a reason) when the values cannot be keyframed (their
    structure changes: another string, another length)."""
    if not samples:
        raise ValueError("no samples")
    first = samples[0][1]
    if all(v == first or _same(v, first, tol) for _, v in samples):
        return first, None
    shape = _shape(first)
    if any(_shape(v) != shape for _, v in samples):
        return first, "changes in a way keyframes cannot hold (%s)" % _describe_change(samples)
    # Greedy: from the last kept keyframe, go as far as a straight line (or a held boolean)
    # through every sample in between reproduces them.
    kept = [samples[0]]
    i = 0
    n = len(samples)
    while i < n - 1:
        j = i + 1
        while j + 1 < n and _spans(samples, i, j + 1, tol):
            j += 1
        kept.append(samples[j])
        i = j
    return {"keyframes": [{"frame": _frame(t), "value": v} for t, v in kept]}, None


def _spans(samples, i, j, tol):
    ti, vi = samples[i]
    tj, vj = samples[j]
    for k in range(i + 1, j):
        tk, vk = samples[k]
        if not _same(_lerp(vi, vj, (tk - ti) / (tj - ti)), vk, tol):
            return False
    return True


def _frame(t):
    r = round(t, 6)
    return int(r) if r == int(r) else r


def _describe_change(samples):
    a = samples[0][1]
    for t, v in samples[1:]:
        if _shape(v) != _shape(a):
            return "at frame %s" % _frame(t)
    return "?"


class Tracks:
    """Values by key over time: `record(key, t, value)`, then `value(key)` for what to write."""

    def __init__(self):
        self.samples = {}

    def record(self, key, t, value):
        s = self.samples.setdefault(key, [])
        if s and abs(s[-1][0] - t) < 1e-9:
            s[-1] = (t, value)  # the same time twice (adjacent frames' shutters touching)
            return
        s.append((t, value))

    def times(self, key):
        return [t for t, _ in self.samples.get(key, [])]

    def value(self, key, tol=1e-6):
        s = []
        for t, v in sorted(self.samples[key], key=lambda tv: tv[0]):
            if s and abs(s[-1][0] - t) < 1e-9:
                s[-1] = (t, v)  # two frames' shutters meet here: the later frame's value
            else:
                s.append((t, v))
        return merge(s, tol)
