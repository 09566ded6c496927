"""Brings an Umbra result into Blender's compositor: the frames as a multilayer image (a
sequence when there are several) and the node group "Umbra Shadow Layers", wired to the
Composite and Viewer nodes.

The group has, per caster c, three controls: Remove (0 or 1), Fade (0..1, how much of the
shadow is taken out when Remove is off) and Tint (the colour the kept shadow is put back in;
white = as rendered). With a = Remove + (1 - Remove) * Fade, caster c's weight is the colour
k_c = 1 - (1 - a) * Tint, and the output is

    Image = I + sum over layers L of S_L * product of k_c over the casters c of L

I the main image and S_L a shadow layer (the light the caster set L removes together). At the
corners this is exactly docs/compositing.md's rule (removing a set C of casters adds the layers
of every subset of C) and in between it is multilinear, so a fade of a caster fades its mutual
shadows with the others in proportion. "Shadow ratio" is I / (I + sum of every S_L): 1 where
nothing is shadowed, a matte for grading the shadowed area (0 where the whole image is black).
"""

import os

import bpy

GROUP_NAME = "Umbra Shadow Layers"
IMAGE_NODE = "Umbra Image"
GROUP_NODE = "Umbra Shadow Layers"


def control_names(caster):
    return ("%s Remove" % caster, "%s Fade" % caster, "%s Tint" % caster)


def _math(nodes, op, a=None, b=None):
    n = nodes.new("CompositorNodeMath")
    n.operation = op
    n.use_clamp = False
    if a is not None:
        n.inputs[0].default_value = a
    if b is not None:
        n.inputs[1].default_value = b
    return n


def _mix(nodes, blend):
    n = nodes.new("CompositorNodeMixRGB")
    n.blend_type = blend
    n.use_clamp = False
    n.inputs[0].default_value = 1.0
    return n


def build_group(layer_parts):
    """The node group for these layers: [(part name, [casters])], the main image excluded.
    Rebuilt from scratch, so a re-import with other layers gets the right sockets."""
    old = bpy.data.node_groups.get(GROUP_NAME)
    if old is not None:
        bpy.data.node_groups.remove(old)
    g = bpy.data.node_groups.new(GROUP_NAME, "CompositorNodeTree")
    casters = sorted({c for _, cs in layer_parts for c in cs})
    g.inputs.new("NodeSocketColor", "Image")
    for part, _ in layer_parts:
        g.inputs.new("NodeSocketColor", part).default_value = (0, 0, 0, 1)
    for c in casters:
        remove, fade, tint = control_names(c)
        for name in (remove, fade):
            s = g.inputs.new("NodeSocketFloatFactor", name)
            s.min_value, s.max_value, s.default_value = 0.0, 1.0, 0.0
        g.inputs.new("NodeSocketColor", tint).default_value = (1, 1, 1, 1)
    g.outputs.new("NodeSocketColor", "Image")
    g.outputs.new("NodeSocketColor", "Shadow ratio")

    nodes, links = g.nodes, g.links
    gin = nodes.new("NodeGroupInput")
    gout = nodes.new("NodeGroupOutput")
    gin.location, gout.location = (-900, 0), (900, 0)

    # k_c = 1 - (1 - a) * Tint, a = Remove + (1 - Remove) * Fade.
    weight = {}
    for i, c in enumerate(casters):
        remove, fade, tint = control_names(c)
        not_removed = _math(nodes, "SUBTRACT", a=1.0)
        links.new(gin.outputs[remove], not_removed.inputs[1])
        faded = _math(nodes, "MULTIPLY")
        links.new(not_removed.outputs[0], faded.inputs[0])
        links.new(gin.outputs[fade], faded.inputs[1])
        amount = _math(nodes, "ADD")
        links.new(faded.outputs[0], amount.inputs[0])
        links.new(gin.outputs[remove], amount.inputs[1])
        kept = _math(nodes, "SUBTRACT", a=1.0)
        links.new(amount.outputs[0], kept.inputs[1])
        kept_tinted = _mix(nodes, "MULTIPLY")
        links.new(gin.outputs[tint], kept_tinted.inputs[1])
        links.new(kept.outputs[0], kept_tinted.inputs[2])
        k = _mix(nodes, "SUBTRACT")
        k.inputs[1].default_value = (1, 1, 1, 1)
        links.new(kept_tinted.outputs[0], k.inputs[2])
        for j, n in enumerate((not_removed, faded, amount, kept, kept_tinted, k)):
            n.location = (-700 + 110 * j, -300 - 220 * i)
        weight[c] = k

    image = gin.outputs["Image"]
    total = None  # sum of every S_L, for the ratio
    for i, (part, cs) in enumerate(layer_parts):
        w = None
        for c in cs:
            if w is None:
                w = weight[c].outputs[0]
                continue
            m = _mix(nodes, "MULTIPLY")
            links.new(w, m.inputs[1])
            links.new(weight[c].outputs[0], m.inputs[2])
            w = m.outputs[0]
        scaled = _mix(nodes, "MULTIPLY")
        links.new(gin.outputs[part], scaled.inputs[1])
        links.new(w, scaled.inputs[2])
        added = _mix(nodes, "ADD")  # keeps the first input's alpha: the main image's
        links.new(image, added.inputs[1])
        links.new(scaled.outputs[0], added.inputs[2])
        image = added.outputs[0]
        if total is None:
            total = gin.outputs[part]
        else:
            t = _mix(nodes, "ADD")
            links.new(total, t.inputs[1])
            links.new(gin.outputs[part], t.inputs[2])
            total = t.outputs[0]
        scaled.location, added.location = (300, 300 - 200 * i), (480, 300 - 200 * i)
    links.new(image, gout.inputs["Image"])

    unshadowed = _mix(nodes, "ADD")
    links.new(gin.outputs["Image"], unshadowed.inputs[1])
    if total is not None:
        links.new(total, unshadowed.inputs[2])
    else:
        unshadowed.inputs[2].default_value = (0, 0, 0, 1)
    ratio = _mix(nodes, "DIVIDE")  # Blender's divide leaves the numerator where the divisor is 0
    links.new(gin.outputs["Image"], ratio.inputs[1])
    links.new(unshadowed.outputs[0], ratio.inputs[2])
    links.new(ratio.outputs[0], gout.inputs["Shadow ratio"])
    unshadowed.location, ratio.location = (600, 500), (750, 500)
    return g


def load_frames(first_exr, frames):
    """The result as a Blender image: one file, or a sequence NAME.####.exr over `frames`."""
    path = os.path.abspath(first_exr)
    img = None
    for existing in bpy.data.images:
        if os.path.abspath(bpy.path.abspath(existing.filepath)) == path:
            img = existing
            img.reload()
            break
    if img is None:
        img = bpy.data.images.load(path)
    img.source = "SEQUENCE" if frames[1] > frames[0] else "FILE"
    return img


def import_result(first_exr, frames, info, scene=None):
    """Loads the result and wires Image -> Umbra Shadow Layers -> Composite (and Viewer), and
    sets the render size to the result's. `info`: runner.result_info() of the first frame (a
    layer another frame pruned reads as black there). Returns the group node, whose inputs are
    the controls."""
    scene = scene or bpy.context.scene
    img = load_frames(first_exr, frames)
    layer_parts = [(n, cs) for n, cs in info.parts if cs and n.startswith("shadow_")]
    group = build_group(layer_parts)

    scene.use_nodes = True
    tree = scene.node_tree
    nodes, links = tree.nodes, tree.links
    # Umbra rendered the frame: muting Render Layers keeps Blender from rendering the 3D scene
    # again when the composite is rendered (F12 only composites). Unmute to mix in a Blender pass.
    for n in nodes:
        if n.type == "R_LAYERS":
            n.mute = True
    src = nodes.get(IMAGE_NODE) or nodes.new("CompositorNodeImage")
    src.name = src.label = IMAGE_NODE
    src.image = img
    if img.source == "SEQUENCE":
        src.frame_duration = frames[1] - frames[0] + 1
        src.frame_start = frames[0]
        src.frame_offset = frames[0] - 1  # files are numbered by scene frame
        src.use_auto_refresh = True
    src.location = (-500, 200)
    gnode = nodes.get(GROUP_NODE) or nodes.new("CompositorNodeGroup")
    gnode.name = gnode.label = GROUP_NODE
    gnode.node_tree = group
    gnode.location = (-150, 200)
    outputs = {o.name: o for o in src.outputs}
    main = outputs.get("Combined") or outputs.get("Image")
    if main is None:
        raise RuntimeError("%s has no main image (Combined) Blender can read" % first_exr)
    links.new(main, gnode.inputs["Image"])
    for part, _ in layer_parts:
        if part in outputs:
            links.new(outputs[part], gnode.inputs[part])
    comp = next((n for n in nodes if n.type == "COMPOSITE"), None) or nodes.new(
        "CompositorNodeComposite")
    comp.location = (200, 250)
    links.new(gnode.outputs["Image"], comp.inputs["Image"])
    viewer = next((n for n in nodes if n.type == "VIEWER"), None) or nodes.new(
        "CompositorNodeViewer")
    viewer.location = (200, 50)
    links.new(gnode.outputs["Image"], viewer.inputs["Image"])
    r = scene.render
    if (r.resolution_x * r.resolution_percentage // 100,
            r.resolution_y * r.resolution_percentage // 100) != (info.width, info.height):
        r.resolution_x, r.resolution_y, r.resolution_percentage = info.width, info.height, 100
    return gnode
