r"""Renders corpus scenes with Blender Cycles from our .glb and compares them
with `rayshade render` of the same scene (issue 13, docs/export.md "Checked
in Blender and three.js").

For each scene and each light target (`--lights-for viewers`, imported with
Blender's "Unitless" lighting mode; `--lights-for blender`, imported with
its default "Standard" mode):

* `rayshade convert` writes the .glb;
* Blender imports it, renders it with Cycles through the exported camera,
  view transform Raw, at a small size; the world is set up from the
  scene's extras as docs/export.md describes, with the background black;
* `rayshade render` renders the scene with a black background at the same
  size;
* on the pixels that are not background in either image, the ratio of the
  mean luminances (Blender / rayshade) and their correlation are measured.

A scene passes when the ratio is within 0.7–1.43 and the correlation is at
least 0.7; each target must pass on at least 80 % of the scenes. Standard
output is one line per scene and target, then the verdicts (Blender's own
logs go to standard error); exit status 0 when both targets pass, 1
otherwise. `tests/gltf_looks.rs` runs it with the venv's python (which has
bpy); by hand:

    tests/tmp/venv/bin/python tests/clients/blender_compare.py \
        --rayshade target/release/rayshade [--scenes spd/teapot ...]

`tests/clients/docs_images.sh` runs it for docs/export.md (the side-by-side
images in docs/images/ and the table).
"""

import argparse
import contextlib
import json
import math
import os
import subprocess
import sys
import time

import bpy
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
CORPUS = os.path.join(REPO, "..", "shared", "corpus")

# The scenes rendered: every corpus scene. ashtray and stripe name their
# image with -DIMAGEFILE, as the reference renders did.
SCENES = [
    "rayshade4-examples/ashtray",
    "rayshade4-examples/balls",
    "rayshade4-examples/blob",
    "rayshade4-examples/boxball",
    "rayshade4-examples/coin",
    "rayshade4-examples/csg",
    "rayshade4-examples/glass",
    "rayshade4-examples/mtv",
    "rayshade4-examples/planet",
    "rayshade4-examples/pool",
    "rayshade4-examples/solids",
    "rayshade4-examples/stripe",
    "spd/balls",
    "spd/gears",
    "spd/jacks",
    "spd/lattice",
    "spd/mount",
    "spd/nurbtst",
    "spd/rings",
    "spd/sample",
    "spd/shells",
    "spd/sombrero",
    "spd/teapot",
    "spd/tetra",
    "spd/tree",
]

# The two light targets and the Blender import mode each is meant for.
TARGETS = {"viewers": "COMPAT", "blender": "SPEC"}

DENOISE = os.environ.get("DENOISE", "1") == "1"
RATIO_RANGE = (0.7, 1.43)
MIN_CORRELATION = 0.7
MIN_PASSING = 0.8


def cpp_args(scene):
    if os.path.basename(scene) in ("ashtray", "stripe"):
        image = os.path.join(CORPUS, "rayshade4-examples/reference/textures/testimage.mtv")
        return ["--define", "IMAGEFILE=" + os.path.abspath(image)]
    return []


def image_size(glb_json, size):
    """(width, height) with the larger side `size`, at the camera's aspect."""
    cams = glb_json.get("cameras", [])
    aspect = cams[0]["perspective"].get("aspectRatio", 1.0) if cams else 1.0
    if aspect >= 1:
        return size, max(1, round(size / aspect))
    return max(1, round(size * aspect)), size


def glb_json(path):
    with open(path, "rb") as f:
        data = f.read()
    length = int.from_bytes(data[12:16], "little")
    return json.loads(data[20 : 20 + length])


def rayshade_render(rayshade, scene, out, width, height, background="0 0 0"):
    """The scene with `background …` added, rendered at width × height, its
    first frame, 3 × 3 samples per pixel (Cycles antialiases too)."""
    path = os.path.join(CORPUS, scene + ".ray")
    with open(path, "rb") as f:
        text = f.read() + f"\nbackground {background}\n".encode()
    subprocess.run(
        [rayshade, "render", "-q", "--png16", "-N", "1", "-S", "3"]
        + ["-R", str(width), str(height), "-O", out]
        + cpp_args(scene)
        + ["-"],
        input=text,
        cwd=os.path.dirname(path),
        check=True,
        stdout=subprocess.DEVNULL,
    )


def convert(rayshade, scene, out, target):
    path = os.path.join(CORPUS, scene + ".ray")
    subprocess.run(
        [rayshade, "convert", "-q", "--lights-for", target] + cpp_args(scene) + [path, out],
        cwd=os.path.dirname(path),
        check=True,
        stdout=subprocess.DEVNULL,
    )


def set_world(scene_extras, black_background):
    """The world from the scene's extras (docs/export.md, "Background and
    ambient in Blender"): camera and glossy rays see the background, diffuse
    rays the environment that stands for rayshade's ambient."""
    rs = scene_extras
    background = [0.0, 0.0, 0.0] if black_background else list(rs["background"])
    environment = list(rs["environment"])
    world = bpy.data.worlds.new("rayshade")
    bpy.context.scene.world = world
    world.use_nodes = True
    nodes, links = world.node_tree.nodes, world.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputWorld")
    seen = nodes.new("ShaderNodeBackground")
    seen.inputs["Color"].default_value = background + [1.0]
    lighting = nodes.new("ShaderNodeBackground")
    lighting.inputs["Color"].default_value = environment + [1.0]
    path = nodes.new("ShaderNodeLightPath")
    mix = nodes.new("ShaderNodeMixShader")
    links.new(path.outputs["Is Diffuse Ray"], mix.inputs["Fac"])
    links.new(seen.outputs["Background"], mix.inputs[1])
    links.new(lighting.outputs["Background"], mix.inputs[2])
    links.new(mix.outputs["Shader"], out.inputs["Surface"])


def blender_render(glb, out, mode, width, height, samples):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=glb, export_import_convert_lighting_mode=mode)
    scene = bpy.context.scene
    cams = [o for o in scene.objects if o.type == "CAMERA"]
    if not cams:
        raise RuntimeError(f"{glb}: no camera imported")
    scene.camera = cams[0]
    # rayshade's pixel (x, y) is centred on screen position (x, y) from the
    # top left corner (LANGUAGE.md's eye rays, EXACT.md §2.5), Cycles'
    # on (x + ½, y + ½): the image is shifted by half a pixel, which at
    # this size decorrelates fine detail. Shift Blender's view to the same
    # pixel grid (shift is in units of the larger image side).
    cams[0].data.shift_x = -0.5 / max(width, height)
    cams[0].data.shift_y = 0.5 / max(width, height)
    lights = [o for o in scene.objects if o.type == "LIGHT"]
    if not lights:
        raise RuntimeError(f"{glb}: no light imported")
    # rayshade's lights are points: no soft shadows.
    for o in lights:
        if o.data.type in ("POINT", "SPOT"):
            o.data.shadow_soft_size = 0.0
    set_world(scene["rayshade"], black_background=True)
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_adaptive_sampling = False
    # rayshade has no caustics: light reaches a point straight from the
    # light or not at all (shadow rays); at a few samples caustic paths
    # are only noise.
    scene.cycles.caustics_reflective = False
    scene.cycles.caustics_refractive = False
    scene.cycles.use_denoising = DENOISE
    if DENOISE:
        scene.cycles.denoiser = "OPENIMAGEDENOISE"
    scene.render.resolution_x = width
    scene.render.resolution_y = height
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True
    scene.view_settings.view_transform = "Raw"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    scene.render.image_settings.color_depth = "16"
    scene.render.filepath = out
    bpy.ops.render.render(write_still=True)


def pixels(path):
    """(height, width, 4) floats as stored in the PNG, top row first."""
    img = bpy.data.images.load(path, check_existing=False)
    img.colorspace_settings.name = "Non-Color"
    w, h = img.size
    a = np.array(img.pixels[:], dtype=np.float64).reshape(h, w, 4)[::-1]
    bpy.data.images.remove(img)
    return a


def luminance(rgb):
    return 0.2126 * rgb[..., 0] + 0.7152 * rgb[..., 1] + 0.0722 * rgb[..., 2]


def compare(ours_png, ours_white_png, blender_png):
    ours = pixels(ours_png)
    ours_white = pixels(ours_white_png)
    theirs = pixels(blender_png)
    if ours.shape != theirs.shape:
        raise RuntimeError(f"sizes differ: {ours.shape} and {theirs.shape}")
    y_ours = luminance(ours[..., :3])
    y_theirs = luminance(theirs[..., :3])
    # Not background: what Blender's alpha covers, where rayshade's render
    # shows an object too (it does not change with the background colour,
    # but for what mirrors and glass show of it). The finite square a plane
    # becomes (RS901) covers less than rayshade's plane up to the horizon:
    # that band is background in Blender's render.
    changed = np.abs(ours_white[..., :3] - ours[..., :3]).max(axis=2)
    mask = (theirs[..., 3] >= 0.5) & (changed < 0.999)
    if mask.sum() < 10:
        return float("nan"), float("nan"), int(mask.sum())
    a, b = y_ours[mask], y_theirs[mask]
    ratio = b.mean() / a.mean() if a.mean() > 0 else float("inf")
    if a.std() == 0 or b.std() == 0:
        corr = 1.0 if a.std() == b.std() else 0.0
    else:
        corr = float(np.corrcoef(a, b)[0, 1])
    return float(ratio), corr, int(mask.sum())


def side_by_side(ours_png, blender_pngs, out_png, scale):
    """rayshade | Blender for each target, each scaled up `scale`× (nearest),
    linear values stored as they are (the images are as the comparison
    sees them: no view transform)."""
    panels = [pixels(ours_png)[..., :3]]
    for path in blender_pngs:
        theirs = pixels(path)
        panels.append(theirs[..., :3] * theirs[..., 3:4])
    h = panels[0].shape[0]
    gap = np.ones((h, 2, 3))
    row = [panels[0]]
    for p in panels[1:]:
        row += [gap, p]
    both = np.concatenate(row, axis=1)
    both = np.repeat(np.repeat(both, scale, axis=0), scale, axis=1)
    hh, ww = both.shape[:2]
    img = bpy.data.images.new("side", ww, hh, alpha=False)
    img.colorspace_settings.name = "Non-Color"
    rgba = np.concatenate([both, np.ones((hh, ww, 1))], axis=2)[::-1]
    img.pixels[:] = rgba.ravel().tolist()
    img.filepath_raw = out_png
    img.file_format = "PNG"
    img.save()
    bpy.data.images.remove(img)


def write_tables(results, tsv, markdown):
    """The per-scene figures: a TSV (scene, target, ratio, correlation, ok)
    and, for docs/export.md, a Markdown table with both targets side by
    side."""
    if tsv:
        with open(tsv, "w") as f:
            f.write("scene\ttarget\tratio\tcorrelation\tok\n")
            for target, rows in results.items():
                for scene, ratio, corr, ok in rows:
                    f.write(f"{scene}\t{target}\t{ratio:.3f}\t{corr:.3f}\t{int(ok)}\n")
    if markdown:
        by_scene = {}
        for target, rows in results.items():
            for scene, ratio, corr, ok in rows:
                by_scene.setdefault(scene, {})[target] = (ratio, corr, ok)
        lines = [
            "| scene | viewers: ratio | correlation | | blender: ratio | correlation | |",
            "|---|---:|---:|---|---:|---:|---|",
        ]
        mark = lambda ok: "ok" if ok else "**no**"
        for scene, t in by_scene.items():
            v, b = t["viewers"], t["blender"]
            lines.append(
                f"| {scene} | {v[0]:.2f} | {v[1]:.2f} | {mark(v[2])} "
                f"| {b[0]:.2f} | {b[1]:.2f} | {mark(b[2])} |"
            )
        for target, rows in results.items():
            good = sum(1 for r in rows if r[3])
            lines.append(f"")
            lines.append(f"`--lights-for {target}`: {good} of {len(rows)} scenes within the criterion.")
        with open(markdown, "w") as f:
            f.write("\n".join(lines) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rayshade", required=True, help="the rayshade binary")
    ap.add_argument("--out", default=os.path.join(REPO, "tests/tmp/blender"))
    ap.add_argument("--size", type=int, default=96, help="larger image side")
    ap.add_argument("--samples", type=int, default=16, help="Cycles samples per pixel")
    ap.add_argument("--scenes", nargs="*", default=SCENES)
    ap.add_argument("--table", help="write the per-scene figures here (TSV)")
    ap.add_argument("--markdown", help="write them here as a Markdown table")
    ap.add_argument("--images", help="write side-by-side PNGs (rayshade | Blender) here")
    args = ap.parse_args()
    rayshade = os.path.abspath(args.rayshade)
    # The conversions run in each scene's folder: every path absolute.
    args.out = os.path.abspath(args.out)
    if args.images:
        args.images = os.path.abspath(args.images)
    os.makedirs(args.out, exist_ok=True)
    results = {t: [] for t in TARGETS}
    for scene in args.scenes:
        stem = scene.replace("/", "_")
        started = time.time()
        glbs = {}
        for target in TARGETS:
            glbs[target] = os.path.join(args.out, f"{stem}.{target}.glb")
            convert(rayshade, scene, glbs[target], target)
        width, height = image_size(glb_json(glbs["viewers"]), args.size)
        ours = os.path.join(args.out, f"{stem}.rayshade.png")
        rayshade_render(rayshade, scene, ours, width, height)
        ours_white = os.path.join(args.out, f"{stem}.rayshade-white.png")
        rayshade_render(rayshade, scene, ours_white, width, height, "1 1 1")
        for target, mode in TARGETS.items():
            theirs = os.path.join(args.out, f"{stem}.{target}.blender.png")
            with quiet():
                blender_render(glbs[target], theirs, mode, width, height, args.samples)
            ratio, corr, count = compare(ours, ours_white, theirs)
            ok = RATIO_RANGE[0] <= ratio <= RATIO_RANGE[1] and corr >= MIN_CORRELATION
            results[target].append((scene, ratio, corr, ok))
            print(
                f"{scene:32} {target:8} luminance ratio {ratio:6.3f}  correlation {corr:6.3f}"
                f"  pixels {count:6}  {'ok' if ok else 'FAIL'}",
                flush=True,
            )
        if args.images:
            os.makedirs(args.images, exist_ok=True)
            rendered = [os.path.join(args.out, f"{stem}.{t}.blender.png") for t in TARGETS]
            side_by_side(ours, rendered, os.path.join(args.images, f"{stem}.png"), 1)
        print(f"  ({time.time() - started:.1f} s)", flush=True)
    write_tables(results, args.table, args.markdown)
    passed = failed = 0
    for target, rows in results.items():
        good = sum(1 for r in rows if r[3])
        share = good / len(rows) if rows else 0.0
        ok = share >= MIN_PASSING
        print(
            f"--lights-for {target}: {good} of {len(rows)} scenes within the criterion"
            f" ({100 * share:.0f} %, at least {100 * MIN_PASSING:.0f} % needed): {'ok' if ok else 'FAIL'}"
        )
        passed += ok
        failed += not ok
    print(f"{passed} passed, {failed} failed")
    sys.exit(0 if failed == 0 else 1)


@contextlib.contextmanager
def quiet():
    """Blender's importer and renderer log to the process's standard
    output: send it to standard error while they run, so that standard
    output is the table."""
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


if __name__ == "__main__":
    main()
