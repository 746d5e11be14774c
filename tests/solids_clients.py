"""Closed exports as real clients see them: trimesh, manifold3d, lib3mf.

Run by tests/solids.rs in the venv that .ci/run makes (tests/tmp/venv):

    python tests/solids_clients.py MANIFEST.json

The manifest is a list of checks, each
    {"file": PATH, "volume": V or null, "meshes": [NAME...] or null,
     "as_loaded": true or false}
and for each one this loads the file with trimesh (process=False: nothing
merged or repaired) and requires of the solid:
  * trimesh: watertight and winding-consistent, once its triangles are
    welded by exact position (the glTF criterion: a box has three normals
    per corner, so three vertices; an OBJ face list is split by trimesh at
    each `usemtl`). With "as_loaded", each geometry must be watertight as
    trimesh loaded it, unwelded (an OBJ, whose faces share `v` positions,
    or a smooth glTF primitive);
  * manifold3d: status NoError, and the volume within 2 % of "volume".
"meshes": null checks the whole file as one solid; a list of glTF mesh
names checks each node using one of those meshes on its own (the CSG
results of a corpus scene beside its open planes).
A `.stl` is loaded by trimesh as it is (triangle soup, welded by exact
position for the checks). A `.3mf` is read by lib3mf (the 3MF
Consortium's library) in strict mode, which must give no warning; its
build items (components followed, transforms applied) become the trimesh
scene that is checked (trimesh's own 3MF loader needs networkx, which the
venv does not have). For a 3MF the check may also give "objects" (build
items), "unit" (the model's, as 3MF names it) and "colors" (the
displaycolor of each base material, `#RRGGBB`, in order).
Prints one JSON line per solid; exits 1 when any fails.
"""

import json
import re
import sys

import manifold3d
import numpy as np
import trimesh

VOLUME_TOLERANCE = 0.02


def transform_of(t):
    """A lib3mf transform as a 4×4 column-vector matrix (trimesh's)."""
    m = np.eye(4)
    for row in range(4):
        for col in range(3):
            m[col][row] = t.Fields[row][col]
    return m


def lib3mf_meshes(obj, to_world, out):
    """(vertices, faces) of an object's meshes in world coordinates."""
    if obj.IsMeshObject():
        v = np.array([p.Coordinates[0:3] for p in obj.GetVertices()], dtype=float)
        f = np.array([t.Indices[0:3] for t in obj.GetTriangleIndices()], dtype=np.int64)
        out.append((trimesh.transform_points(v, to_world), f))
    elif obj.IsComponentsObject():
        for i in range(obj.GetComponentCount()):
            c = obj.GetComponent(i)
            lib3mf_meshes(c.GetObjectResource(), to_world @ transform_of(c.GetTransform()), out)


UNITS = {0: "micron", 1: "millimeter", 2: "centimeter", 3: "inch", 4: "foot", 5: "meter"}


def load_3mf(path):
    """The 3MF's build as a trimesh scene, and what lib3mf says of it."""
    import lib3mf

    wrapper = lib3mf.get_wrapper()
    model = wrapper.CreateModel()
    reader = model.QueryReader("3mf")
    reader.SetStrictModeActive(True)
    reader.ReadFromFile(path)
    warnings = [reader.GetWarning(i)[1] for i in range(reader.GetWarningCount())]
    meshes, items = [], model.GetBuildItems()
    count = 0
    while items.MoveNext():
        item = items.GetCurrent()
        count += 1
        lib3mf_meshes(item.GetObjectResource(), transform_of(item.GetObjectTransform()), meshes)
    colors, groups = [], model.GetBaseMaterialGroups()
    while groups.MoveNext():
        group = groups.GetCurrentBaseMaterialGroup()
        for pid in group.GetAllPropertyIDs():
            c = group.GetDisplayColor(pid)
            colors.append(f"#{c.Red:02X}{c.Green:02X}{c.Blue:02X}")
    scene = trimesh.Scene()
    for k, (v, f) in enumerate(meshes):
        scene.add_geometry(trimesh.Trimesh(v, f, process=False), geom_name=f"item_{k}")
    unit = UNITS.get(int(model.GetUnit()), str(model.GetUnit()))
    return scene, {"warnings": warnings, "objects": count, "unit": unit, "colors": colors}


def package_problems(check, facts):
    """What lib3mf's reading of a 3MF says against the check."""
    problems = [f"lib3mf warning: {w}" for w in facts["warnings"]]
    for key in ["objects", "unit", "colors"]:
        if check.get(key) is not None and check[key] != facts[key]:
            problems.append(f"lib3mf {key}: {facts[key]}, expected {check[key]}")
    return problems


def load(path):
    if path.endswith(".stl"):
        return trimesh.load(path, process=False, force="scene")
    if path.endswith(".obj"):
        # maintain_order: the vertices as the file indexes them (by default
        # trimesh splits a vertex per distinct v/vt/vn triple).
        return trimesh.load(path, process=False, force="scene", maintain_order=True)
    return trimesh.load(path, process=False, force="scene", merge_primitives=True)


def welded(vertices, faces):
    """The triangles over one vertex per distinct position."""
    unique, inverse = np.unique(vertices, axis=0, return_inverse=True)
    return trimesh.Trimesh(unique, inverse.reshape(-1)[faces], process=False)


def check_solid(label, mesh, volume):
    problems = []
    if len(mesh.faces) == 0:
        problems.append("no triangles")
    if not mesh.is_watertight:
        problems.append("trimesh: not watertight")
    if not mesh.is_winding_consistent:
        problems.append("trimesh: winding not consistent")
    solid = manifold3d.Manifold(
        manifold3d.Mesh(
            np.asarray(mesh.vertices, dtype=np.float32),
            np.asarray(mesh.faces, dtype=np.uint32),
        )
    )
    status = str(solid.status())
    if solid.status() != manifold3d.Error.NoError:
        problems.append(f"manifold3d: {status}")
    got = solid.volume()
    if volume is not None and abs(got - volume) > VOLUME_TOLERANCE * abs(volume):
        problems.append(f"manifold3d volume {got:.6g}, expected {volume:.6g} (±2 %)")
    return {"solid": label, "triangles": len(mesh.faces), "status": status,
            "volume": got, "expected": volume, "problems": problems}


def node_meshes(scene, names):
    """(label, world-space triangles) of each node using a named mesh."""
    wanted = [re.compile(re.escape(n) + r"(_\d+)?") for n in names]
    for node in scene.graph.nodes_geometry:
        transform, key = scene.graph[node]
        if any(w.fullmatch(key) for w in wanted):
            g = scene.geometry[key]
            yield f"node {node} (mesh {key})", trimesh.transform_points(g.vertices, transform), g.faces


def run(check):
    results = []
    if check["file"].endswith(".3mf"):
        scene, facts = load_3mf(check["file"])
        results.append({"solid": "package", "facts": facts,
                        "problems": package_problems(check, facts)})
    else:
        scene = load(check["file"])
    if check.get("as_loaded"):
        for key, g in scene.geometry.items():
            if not (g.is_watertight and g.is_winding_consistent):
                results.append({"solid": f"{key} as loaded", "problems": [
                    "trimesh: not watertight and winding-consistent as loaded, unwelded"]})
    if check.get("meshes") is None:
        whole = scene.to_mesh()
        results.append(check_solid("whole file", welded(whole.vertices, whole.faces),
                                   check.get("volume")))
    else:
        found = 0
        for label, vertices, faces in node_meshes(scene, check["meshes"]):
            found += 1
            results.append(check_solid(label, welded(vertices, faces), None))
        if found == 0:
            results.append({"solid": "meshes " + ", ".join(check["meshes"]),
                            "problems": ["no node uses these meshes"]})
    for r in results:
        r["file"] = check["file"]
    return results


def main():
    with open(sys.argv[1]) as f:
        checks = json.load(f)
    failed = False
    for check in checks:
        try:
            results = run(check)
        except Exception as e:  # a file trimesh cannot read fails the test
            results = [{"file": check["file"], "solid": "load", "problems": [repr(e)]}]
        for r in results:
            failed |= bool(r["problems"])
            print(json.dumps(r))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
