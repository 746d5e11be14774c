//! Import (issue 6, readers): OBJ, glTF and NFF into the scene model, the
//! `.ray` written from it, and the round trip back to meshes.

use std::path::{Path, PathBuf};

use rayshade::converters::import::{read_mesh, ImportOptions};
use rayshade::converters::ray::{write_scene, WriteOptions};
use rayshade::converters::{convert, convert_scene, ConvertOptions, Format, TextureFormat, Up};
use rayshade::diagnostic::{Diagnostics, Severity};
use rayshade::load::{load_scene, LoadOptions};
use rayshade::scene::{NodeKind, Scene};

use crate::common::{corpus, fresh_dir};

/// Positions and face sizes of an OBJ file (our own reader: every file
/// here was written by our writer or is an SPD file).
fn obj_geometry(path: &Path) -> (Vec<[f64; 3]>, Vec<usize>) {
    let text = std::fs::read_to_string(path).expect("read obj");
    let mut v = Vec::new();
    let mut faces = Vec::new();
    for line in text.lines() {
        let mut t = line.split_whitespace();
        match t.next() {
            Some("v") => {
                let n: Vec<f64> = t.take(3).map(|x| x.parse().expect("number")).collect();
                v.push([n[0], n[1], n[2]]);
            }
            Some("f") => faces.push(t.count()),
            _ => {}
        }
    }
    (v, faces)
}

/// Every point of `got` is within `rel` × size of a point of `want`.
fn assert_points_within(want: &[[f64; 3]], got: &[[f64; 3]], rel: f64, what: &str) {
    let mut size = 0.0f64;
    for p in want {
        size = size.max(p[0].abs()).max(p[1].abs()).max(p[2].abs());
    }
    let tol = rel * size.max(1e-300);
    let mut sorted: Vec<[f64; 3]> = want.to_vec();
    sorted.sort_by(|a, b| a[0].total_cmp(&b[0]));
    for p in got {
        let lo = sorted.partition_point(|q| q[0] < p[0] - tol);
        let found = sorted[lo..]
            .iter()
            .take_while(|q| q[0] <= p[0] + tol)
            .any(|q| (q[1] - p[1]).abs() <= tol && (q[2] - p[2]).abs() <= tol);
        assert!(
            found,
            "{what}: point {p:?} is not within {tol} of the input"
        );
    }
}

fn errors_and_warnings(d: &Diagnostics) -> Vec<String> {
    d.iter()
        .filter(|d| d.severity >= Severity::Warning)
        .map(|d| format!("{} {}", d.code.code, d.message))
        .collect()
}

/// Imports a mesh file (`up`: its up axis, `None` the format's).
pub(crate) fn import(path: &Path, up: Option<Up>) -> (Scene, Diagnostics) {
    let format = Format::from_path(path).expect("a known extension");
    let o = ImportOptions {
        up,
        ..ImportOptions::default()
    };
    let i = read_mesh(path, format, &o).expect("readable");
    (i.scene, i.diagnostics)
}

/// Writes the scene as `.ray` into `dir`, checks it reads back clean.
fn write_ray_checked(scene: &Scene, dir: &Path, name: &str) -> PathBuf {
    let text = write_scene(scene, &WriteOptions::default());
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write .ray");
    let loaded = load_scene(&path, &LoadOptions::default()).expect("read back");
    let bad = errors_and_warnings(&loaded.diagnostics);
    assert!(bad.is_empty(), "{name} does not check clean: {bad:?}");
    path
}

fn to_obj(input: &Path, output: &Path) {
    let options = ConvertOptions {
        up: Up::Z,
        ..ConvertOptions::default()
    };
    let o = convert(input, output, &options, &LoadOptions::default());
    let errors: Vec<_> = o
        .diagnostics
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .map(|d| d.message.clone())
        .collect();
    assert!(o.stats.is_some(), "{}: {errors:?}", input.display());
}

#[test]
fn spd_obj_files_import_write_clean_ray_and_export_back() {
    let dir = fresh_dir("import-spd");
    for name in ["teapot", "gears", "mount", "tetra"] {
        let input = corpus().join(format!("spd/{name}.obj"));
        let (scene, diags) = import(&input, None);
        // SPD files name materials but no library: one warning, no more.
        let bad = errors_and_warnings(&diags);
        assert!(bad.len() <= 1, "{name}: {bad:?}");
        let ray = write_ray_checked(&scene, &dir, &format!("{name}.ray"));
        let out = dir.join(format!("{name}.obj"));
        to_obj(&ray, &out);
        let (want, faces) = obj_geometry(&input);
        let (got, tris) = obj_geometry(&out);
        assert_points_within(&want, &got, 1e-6, name);
        // Every face of n corners becomes n − 2 triangles.
        let expected: usize = faces.iter().map(|n| n - 2).sum();
        assert_eq!(tris.len(), expected, "{name}: triangle count");
        assert!(tris.iter().all(|&n| n == 3));
        // Large meshes are in a grid for the original rayshade.
        let text = std::fs::read_to_string(&ray).expect("read .ray");
        assert!(text.contains("grid "), "{name}: no grid");
    }
}

#[test]
fn gltf_round_trip_keeps_instances_hierarchy_camera_and_lights() {
    let dir = fresh_dir("import-gltf");
    let src = crate::common::root().join("tests/in/export/instances.ray");
    let reference_obj = dir.join("reference.obj");
    to_obj(&src, &reference_obj);
    let (want, want_faces) = obj_geometry(&reference_obj);
    let original = load_scene(&src, &LoadOptions::default()).expect("read");
    for ext in ["gltf", "glb"] {
        let gltf = dir.join(format!("instances.{ext}"));
        let o = convert(
            &src,
            &gltf,
            &ConvertOptions::default(),
            &LoadOptions::default(),
        );
        assert!(o.stats.is_some());
        let (scene, diags) = import(&gltf, None);
        assert!(
            errors_and_warnings(&diags).is_empty(),
            "{:?}",
            errors_and_warnings(&diags)
        );
        // A mesh used by several nodes is one named object, instanced.
        let instances = scene
            .nodes
            .iter()
            .filter(|n| matches!(n.kind, NodeKind::Instance { .. }))
            .count();
        assert!(
            instances > scene.objects.len(),
            "{instances} instances of {} objects",
            scene.objects.len()
        );
        // The default light the writer adds to a scene without lights is
        // not read back: the scene has none again.
        assert_eq!(scene.lights.len(), original.scene.lights.len());
        assert!(scene.camera.eye.is_set());
        let eye = scene.camera.eye.value;
        let want_eye = original.scene.camera.eye.value;
        assert!(
            (eye - want_eye).length() < 1e-4 * want_eye.length().max(1.0),
            "{eye} vs {want_eye}"
        );
        let ray = write_ray_checked(&scene, &dir, &format!("from-{ext}.ray"));
        let back = dir.join(format!("from-{ext}.obj"));
        to_obj(&ray, &back);
        let (got, faces) = obj_geometry(&back);
        // glTF stores f32 positions.
        assert_points_within(&want, &got, 1e-6, ext);
        assert_points_within(&got, &want, 1e-6, ext);
        assert_eq!(faces.len(), want_faces.len(), "{ext}: face count");
    }
}

#[test]
fn gltf_to_glb_and_obj_through_the_exporter() {
    let dir = fresh_dir("import-mesh-mesh");
    let gltf = dir.join("gears.glb");
    let o = convert(
        &corpus().join("spd/gears.obj"),
        &gltf,
        &ConvertOptions::default(),
        &LoadOptions::default(),
    );
    let stats = o.stats.expect("gears.obj → .glb");
    let again = dir.join("again.glb");
    let o2 = convert(
        &gltf,
        &again,
        &ConvertOptions::default(),
        &LoadOptions::default(),
    );
    let stats2 = o2.stats.expect(".glb → .glb");
    assert_eq!(stats.triangles, stats2.triangles);
}

#[test]
fn nff_reads_the_spd_primitives() {
    let dir = fresh_dir("import-nff");
    let nff = dir.join("scene.nff");
    std::fs::write(
        &nff,
        "# a test scene\nv\nfrom 0 -10 2\nat 0 0 0\nup 0 0 1\nangle 40\nhither 1\nresolution 320 240\n\
         b 0.1 0.2 0.3\nl 5 5 5\nl -5 5 5 1 0.5 0.5\n\
         f 1 0 0 0.7 0.3 20 0 1\ns 0 0 0 1\nc 0 0 0 0.5 0 0 2 0.5\nc 0 0 0 0.5 0 0 2 0.1\n\
         f 0 1 0 0.8 0 1 0.5 1.5\np 4\n-1 -1 0\n1 -1 0\n1 1 0\n-1 1 0\npp 3\n0 0 1 0 0 1\n1 0 1 0 0 1\n0 1 1 0 0 1\n",
    )
    .expect("write");
    let (scene, diags) = import(&nff, None);
    assert!(
        errors_and_warnings(&diags).is_empty(),
        "{:?}",
        errors_and_warnings(&diags)
    );
    let counts = scene.primitive_counts();
    for (kind, n) in [
        ("sphere", 1),
        ("cylinder", 1),
        ("cone", 1),
        ("poly", 1),
        ("triangle", 1),
    ] {
        assert!(counts.contains(&(kind, n)), "{kind}: {counts:?}");
    }
    assert_eq!(scene.lights.len(), 2);
    assert_eq!(scene.options.screen.value.x, 320);
    assert_eq!(scene.camera.fov.value.horizontal, 40.0);
    let s = &scene.surfaces[1];
    assert_eq!(
        (s.diffuse.r, s.specular.r, s.specpow, s.reflect),
        (0.7, 0.3, 20.0, 0.3)
    );
    assert_eq!(
        (scene.surfaces[2].transp, scene.surfaces[2].index),
        (0.5, 1.5)
    );
    write_ray_checked(&scene, &dir, "scene.ray");
}

/// (code, line, column) of every diagnostic at or above warnings.
fn located(scene: &Scene, d: &Diagnostics) -> Vec<(String, u32, u32)> {
    d.iter()
        .filter(|d| d.severity >= Severity::Warning)
        .filter_map(|d| {
            let l = d.labels.first()?;
            let p = scene.source.map.position(l.span);
            Some((d.code.code.to_string(), p.line, p.column))
        })
        .collect()
}

#[test]
fn bad_meshes_give_located_diagnostics_and_keep_the_rest() {
    let dir = fresh_dir("import-bad");
    let obj = dir.join("bad.obj");
    std::fs::write(
        &obj,
        "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 x 0\nv 0 1 0\nv 1 1 0\n\
         f 1 2 4\nf 1 2 9\nf 1 2\nf 1 2 3\nf -4 -2 -1\nusemtl nowhere\nf 2 5 4\n",
    )
    .expect("write");
    let (scene, diags) = import(&obj, None);
    let got = located(&scene, &diags);
    for want in [
        ("RS953", 1, 8),  // the MTL cannot be read
        ("RS950", 4, 5),  // `x` is not a number
        ("RS951", 8, 7),  // index 9 of 5 vertices
        ("RS952", 9, 1),  // two vertices
        ("RS951", 10, 1), // uses the unreadable vertex 3
        ("RS954", 12, 8), // a material no library defines
    ] {
        assert!(
            got.contains(&(want.0.to_string(), want.1, want.2)),
            "{want:?} not in {got:?}"
        );
    }
    // The good faces come through: 1 2 4, -4 -2 -1 (= 2 4 5), 2 5 4.
    assert_eq!(scene.primitive_counts(), vec![("triangle", 3)]);
    // Nothing is fatal: the rest converts.
    let out = dir.join("bad.glb");
    let o = convert(
        &obj,
        &out,
        &ConvertOptions::default(),
        &LoadOptions::default(),
    );
    assert!(o.stats.is_some());
    // A texture that does not exist, in a library that does.
    std::fs::write(
        dir.join("m.mtl"),
        "newmtl red\nKd 1 0 0\nmap_Kd nothere.png\n",
    )
    .expect("write");
    let obj2 = dir.join("tex.obj");
    std::fs::write(
        &obj2,
        "mtllib m.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .expect("write");
    let (scene2, diags2) = import(&obj2, None);
    let got2 = located(&scene2, &diags2);
    assert_eq!(got2.len(), 1, "{got2:?}");
    assert_eq!(got2[0].0, "RS955");
    let p = scene2
        .source
        .map
        .position(diags2.iter().next().expect("one").labels[0].span);
    assert!(
        p.name.ends_with("m.mtl") && p.line == 3 && p.column == 8,
        "{p:?}"
    );
    assert_eq!(scene2.surfaces[1].diffuse.r, 1.0);
}

#[test]
fn polygons_are_kept_planar_or_triangulated_never_fanned() {
    let dir = fresh_dir("import-poly");
    let obj = dir.join("poly.obj");
    // A planar concave L (kept as poly), a non-planar quad (triangulated),
    // a concave polygon with normals (triangulated with the CDT: a fan from
    // vertex 1 would cover the notch).
    std::fs::write(
        &obj,
        "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nf 1 2 3 4 5 6\n\
         v 0 0 1\nv 1 0 1\nv 1 1 2\nv 0 1 1\nf 7 8 9 10\n\
         vn 0 0 1\nf 4//1 5//1 6//1 1//1 2//1 3//1\n",
    )
    .expect("write");
    let (scene, _) = import(&obj, None);
    let polys = scene.primitive_counts();
    assert!(polys.contains(&("poly", 1)), "{polys:?}");
    let tris: Vec<_> = scene
        .nodes
        .iter()
        .filter_map(|n| match &n.kind {
            NodeKind::Triangle(t) => Some(t.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(tris.len(), 2 + 4);
    // No Phong triangle covers the notch around (1.5, 1.5).
    let notch = glam::DVec3::new(1.5, 1.5, 0.0);
    for t in tris.iter().filter(|t| t.has_normals()) {
        let [a, b, c] = t.points();
        let inside = [(a, b), (b, c), (c, a)]
            .iter()
            .all(|(p, q)| (*q - *p).cross(notch - *p).z >= 0.0);
        assert!(!inside, "a triangle covers the notch: {t:?}");
    }
}

#[test]
fn convert_refuses_writing_nff_and_reads_y_up_obj_on_request() {
    let dir = fresh_dir("import-cli");
    let obj = dir.join("y.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect("write");
    let (scene, _) = import(&obj, Some(Up::Y));
    match &scene.nodes[0].kind {
        NodeKind::Triangle(t) => assert_eq!(t.points()[2], glam::DVec3::new(0.0, 0.0, 1.0)),
        k => panic!("{k:?}"),
    }
    let o = convert(
        &obj,
        &dir.join("out.nff"),
        &ConvertOptions::default(),
        &LoadOptions::default(),
    );
    assert!(o.stats.is_none());
    let mut d = rayshade::diagnostic::Diagnostics::new();
    assert!(convert_scene(
        scene,
        &dir.join("t.ray"),
        Format::Ray,
        &ConvertOptions::default(),
        &mut d
    )
    .is_some());
}

/// A unit cube around the origin, faces counter-clockwise seen from
/// outside, after `header` (an `s` statement).
fn cube_obj(header: &str) -> String {
    let mut s = String::new();
    for z in [-1, 1] {
        for y in [-1, 1] {
            for x in [-1, 1] {
                s.push_str(&format!("v {x} {y} {z}\n"));
            }
        }
    }
    s.push_str(header);
    // Vertex k is (x, y, z) with bit 0 → x, bit 1 → y, bit 2 → z.
    s.push_str("f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n");
    s
}

fn phong_triangles(scene: &Scene) -> Vec<rayshade::scene::geometry::Triangle> {
    scene
        .nodes
        .iter()
        .filter_map(|n| match &n.kind {
            NodeKind::Triangle(t) if t.has_normals() => Some(t.clone()),
            _ => None,
        })
        .collect()
}

/// The vertex normal a triangle has at point `p`.
fn normal_at(t: &rayshade::scene::geometry::Triangle, p: glam::DVec3) -> Option<glam::DVec3> {
    let normals = t.normals()?;
    t.points()
        .iter()
        .position(|&q| q == p)
        .map(|i| normals[i].normalize())
}

#[test]
fn smoothing_groups_average_vertex_normals_and_off_stays_flat() {
    let dir = fresh_dir("import-smooth");
    let smooth = dir.join("smooth.obj");
    let flat = dir.join("flat.obj");
    std::fs::write(&smooth, cube_obj("s 1\n")).expect("write");
    std::fs::write(&flat, cube_obj("s off\n")).expect("write");
    let (scene, diags) = import(&smooth, None);
    assert!(errors_and_warnings(&diags).is_empty(), "{diags:?}");
    // Six quads in a smoothing group: twelve Phong triangles, no poly.
    let tris = phong_triangles(&scene);
    assert_eq!(tris.len(), 12);
    assert!(!scene.primitive_counts().iter().any(|(k, _)| *k == "poly"));
    // Said once for the mesh, as information, at the first polygon.
    let said: Vec<_> = diags.iter().filter(|d| d.code.code == "RS958").collect();
    assert_eq!(said.len(), 1);
    assert_eq!(said[0].severity, Severity::Info);
    assert!(
        said[0]
            .message
            .starts_with("6 polygons outside any group written as 12 triangles"),
        "{}",
        said[0].message
    );
    let at = scene.source.map.position(said[0].labels[0].span);
    assert_eq!((at.line, at.column), (10, 1));
    // Three faces meet at every corner at right angles: the angle-weighted
    // normal points straight out of the corner, however the quads were
    // split into triangles (one corner of a quad is in two triangles,
    // another in one; an unweighted average over triangles would tilt).
    for t in &tris {
        for (p, n) in t.points().iter().zip(t.normals().expect("phong")) {
            let want = p.normalize();
            assert!(
                (n.normalize() - want).length() < 1e-12,
                "normal {n:?} at {p:?}"
            );
        }
    }
    let (scene, _) = import(&flat, None);
    assert!(phong_triangles(&scene).is_empty());
    assert!(scene.primitive_counts().contains(&("poly", 6)));
    // `s 0` is `s off`; a bad group number is reported and changes nothing.
    let zero = dir.join("zero.obj");
    std::fs::write(&zero, cube_obj("s 1\ns 0\ns smooth\n")).expect("write");
    let (scene, diags) = import(&zero, None);
    assert!(phong_triangles(&scene).is_empty());
    let got = located(&scene, &diags);
    assert_eq!(got, vec![("RS950".to_string(), 11, 3)], "{got:?}");

    // The smooth cube renders, differently from the flat one: shading
    // varies across each face (more distinct colours).
    let render = |obj: &Path| -> Vec<u8> {
        let out = obj.with_extension("ppm");
        let r = crate::common::run_in(
            &dir,
            &[
                "render",
                "-q",
                "-R",
                "40",
                "40",
                "-O",
                out.to_str().expect("utf-8"),
                obj.to_str().expect("utf-8"),
            ],
        );
        assert_eq!(r.status, 0, "{}", r.stderr);
        let bytes = std::fs::read(&out).expect("ppm written");
        assert!(bytes.starts_with(b"P6\n40 40\n255\n"));
        bytes[13..].to_vec()
    };
    let colours = |px: &[u8]| {
        let mut set: Vec<&[u8]> = px.chunks(3).collect();
        set.sort();
        set.dedup();
        set.len()
    };
    let (s, f) = (render(&smooth), render(&flat));
    assert_ne!(s, f);
    assert!(
        colours(&s) > colours(&f),
        "{} vs {}",
        colours(&s),
        colours(&f)
    );

    // The .ray written keeps the normals exactly.
    let ray = write_ray_checked(&import(&smooth, None).0, &dir, "smooth.ray");
    let back = load_scene(&ray, &LoadOptions::default()).expect("read back");
    let mut a = tris
        .iter()
        .map(|t| format!("{:?}", (t.points(), t.normals())))
        .collect::<Vec<_>>();
    let mut b = phong_triangles(&back.scene)
        .iter()
        .map(|t| format!("{:?}", (t.points(), t.normals())))
        .collect::<Vec<_>>();
    a.sort();
    b.sort();
    assert_eq!(a, b);
}

#[test]
fn smoothing_groups_meeting_at_an_edge_keep_a_crease() {
    let dir = fresh_dir("import-crease");
    // Two squares folded at a right angle along the edge x = 0, y = 0..1:
    // one in the plane z = 0 (normal +z), one in x = 0 (normal +x).
    let geometry = "v -1 0 0\nv 0 0 0\nv 0 1 0\nv -1 1 0\nv 0 0 -1\nv 0 1 -1\n";
    let faces = |a: &str, b: &str| format!("{geometry}{a}\nf 1 2 3 4\n{b}\nf 2 5 6 3\n");
    let edge = [
        glam::DVec3::new(0.0, 0.0, 0.0),
        glam::DVec3::new(0.0, 1.0, 0.0),
    ];
    let normals_on_edge = |text: String| {
        let obj = dir.join("fold.obj");
        std::fs::write(&obj, text).expect("write");
        let (scene, diags) = import(&obj, None);
        assert!(errors_and_warnings(&diags).is_empty(), "{diags:?}");
        let mut out = Vec::new();
        for t in phong_triangles(&scene) {
            for p in edge {
                if let Some(n) = normal_at(&t, p) {
                    out.push(n);
                }
            }
        }
        out
    };
    // One group: one normal along the edge, halfway between the faces.
    let half = glam::DVec3::new(1.0, 0.0, 1.0).normalize();
    let same = normals_on_edge(faces("s 1", "s 1"));
    assert!(!same.is_empty());
    assert!(
        same.iter().all(|n| (*n - half).length() < 1e-12),
        "{same:?}"
    );
    // Two groups: each face keeps its own normal along the edge.
    let two = normals_on_edge(faces("s 1", "s 2"));
    assert!(two.iter().any(|n| (*n - glam::DVec3::Z).length() < 1e-12));
    assert!(two.iter().any(|n| (*n - glam::DVec3::X).length() < 1e-12));
    assert!(two
        .iter()
        .all(|n| (*n - glam::DVec3::Z).length() < 1e-12 || (*n - glam::DVec3::X).length() < 1e-12));
    // A face with its own `vn` keeps them inside a smoothing group.
    let own = format!("{geometry}vn 0 0.6 0.8\ns 1\nf 1//1 2//1 3//1 4//1\nf 2 5 6 3\n");
    let obj = dir.join("own.obj");
    std::fs::write(&obj, own).expect("write");
    let (scene, _) = import(&obj, None);
    let want = glam::DVec3::new(0.0, 0.6, 0.8);
    let tris = phong_triangles(&scene);
    assert_eq!(tris.len(), 4);
    let kept = tris
        .iter()
        .filter(|t| t.normals().expect("phong").iter().all(|n| *n == want))
        .count();
    assert_eq!(kept, 2);
}

#[test]
fn faces_before_their_vertices_are_resolved_at_the_end() {
    let dir = fresh_dir("import-forward");
    let obj = dir.join("forward.obj");
    // The second face names vertices 4 to 6 before they are defined; the
    // third names a vertex the file never defines.
    std::fs::write(
        &obj,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nusemtl late\nf 4 5 6\nf 1 2 7\n\
         v 0 0 1\nv 1 0 1\nv 0 1 1\n",
    )
    .expect("write");
    let (scene, diags) = import(&obj, None);
    assert_eq!(scene.primitive_counts(), vec![("triangle", 2)]);
    // The late face keeps the material it was read with.
    let late = scene
        .nodes
        .iter()
        .find(|n| matches!(&n.kind, NodeKind::Triangle(t) if t.points()[0].z == 1.0))
        .expect("the forward face is built");
    let surface = late.surface.surface().expect("a surface");
    assert_eq!(
        scene.surfaces[surface.0 as usize].name.as_deref(),
        Some("late")
    );
    let got = located(&scene, &diags);
    assert!(got.contains(&("RS951".to_string(), 7, 7)), "{got:?}");
    let note: Vec<_> = diags
        .iter()
        .filter(|d| d.code.code == "RS951" && d.severity == Severity::Info)
        .collect();
    assert_eq!(note.len(), 1);
    assert!(
        note[0].message.starts_with("2 faces refer to"),
        "{}",
        note[0].message
    );
    let p = scene.source.map.position(note[0].labels[0].span);
    assert_eq!((p.line, p.column), (6, 1));
}

/// A one-triangle glTF document: positions (36 bytes) then u16 indices (6
/// bytes, padded to 8) in buffer 0, whose source is `uri` (`""`: the
/// `.glb` binary chunk). Line 6 holds `indices` and `mode`, line 16 the
/// buffer.
fn triangle_gltf(uri: &str, indices: u32, mode: u32, byte_length: usize) -> String {
    format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}},
                              "indices": {indices}, "mode": {mode}}}]}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
     "min": [0,0,0], "max": [1,1,0]}},
    {{"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}}
  ],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 36}},
    {{"buffer": 0, "byteOffset": 36, "byteLength": 6}}
  ],
  "buffers": [{{{uri}"byteLength": {byte_length}}}]
}}
"#
    )
}

fn triangle_data() -> Vec<u8> {
    let mut b = Vec::new();
    for v in [0f32, 0., 0., 1., 0., 0., 0., 1., 0.] {
        b.extend(v.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0] {
        b.extend(i.to_le_bytes());
    }
    b
}

/// A `.glb` of `json` and `bin` (each padded to 4 bytes).
fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut body = Vec::new();
    body.extend((j.len() as u32).to_le_bytes());
    body.extend(0x4E4F_534Au32.to_le_bytes());
    body.extend(&j);
    body.extend((bin.len() as u32).to_le_bytes());
    body.extend(0x004E_4942u32.to_le_bytes());
    body.extend(bin);
    let mut out = b"glTF".to_vec();
    out.extend(2u32.to_le_bytes());
    out.extend((12 + body.len() as u32).to_le_bytes());
    out.extend(body);
    out
}

/// A broken file: name, bytes, the wanted line and column (0 0: no
/// problem), a word of the message.
type Case = (&'static str, Vec<u8>, (u32, u32), &'static str);

#[test]
fn gltf_problems_point_at_their_json_value_in_both_forms() {
    let dir = fresh_dir("import-gltf-bad");
    let data = triangle_data();
    let embedded = format!(
        "\"uri\": \"data:application/octet-stream;base64,{}\", ",
        rayshade::converters::gltf::back::base64(&data)
    );
    // (file, contents, wanted (code, line, column), a word of the message)
    let syntax = triangle_gltf(&embedded, 1, 4, 44).replace(
        "\"count\": 3, \"type\": \"VEC3\"",
        "\"count\": 3 \"type\": \"VEC3\"",
    );
    let cases: Vec<Case> = vec![
        (
            "ok.gltf",
            triangle_gltf(&embedded, 1, 4, 44).into_bytes(),
            (0, 0),
            "",
        ),
        (
            "ok.glb",
            glb(&triangle_gltf("", 1, 4, 44), &data),
            (0, 0),
            "",
        ),
        // `indices` names accessor 7 of 2.
        (
            "index.gltf",
            triangle_gltf(&embedded, 7, 4, 44).into_bytes(),
            (6, 42),
            "indices",
        ),
        (
            "index.glb",
            glb(&triangle_gltf("", 7, 4, 44), &data),
            (6, 42),
            "indices",
        ),
        // Mode 9 does not exist.
        (
            "mode.gltf",
            triangle_gltf(&embedded, 1, 9, 44).into_bytes(),
            (6, 53),
            "mode",
        ),
        // A buffer file that is not there: at its `uri`.
        (
            "nobuf.gltf",
            triangle_gltf("\"uri\": \"nothere.bin\", ", 1, 4, 44).into_bytes(),
            (16, 23),
            "nothere.bin",
        ),
        // A missing comma: serde_json's place.
        ("syntax.gltf", syntax.clone().into_bytes(), (8, 57), "JSON"),
        ("syntax.glb", glb(&syntax, &data), (8, 57), "JSON"),
        // The binary chunk is 4 bytes short of the buffer: at its
        // byteLength, with the chunk's file offsets.
        (
            "short.glb",
            glb(&triangle_gltf("", 1, 4, 48), &data),
            (16, 30),
            "file bytes",
        ),
    ];
    for (name, bytes, (line, column), word) in cases {
        let path = dir.join(name);
        std::fs::write(&path, &bytes).expect("write");
        let (scene, diags) = import(&path, None);
        if line == 0 {
            assert!(
                errors_and_warnings(&diags).is_empty(),
                "{name}: {:?}",
                errors_and_warnings(&diags)
            );
            assert_eq!(scene.primitive_counts(), vec![("triangle", 1)], "{name}");
            continue;
        }
        let got = located(&scene, &diags);
        assert!(
            got.contains(&("RS957".to_string(), line, column)),
            "{name}: want RS957 at {line}:{column}, got {got:?}"
        );
        let d = diags
            .iter()
            .find(|d| d.code.code == "RS957")
            .expect("RS957");
        assert!(d.message.contains(word), "{name}: {}", d.message);
        let p = scene.source.map.position(d.labels[0].span);
        assert!(p.name.ends_with(name), "{name}: {p:?}");
        if name.ends_with(".glb") {
            assert!(
                d.notes
                    .iter()
                    .any(|n| n.message.contains("JSON chunk (file bytes 20–")),
                "{name}: {:?}",
                d.notes
            );
        }
    }
}

/// A 2×2 PNG: red, green (top row), blue, white (bottom row).
fn quadrant_png() -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut e = png::Encoder::new(&mut out, 2, 2);
        e.set_color(png::ColorType::Rgb);
        e.set_depth(png::BitDepth::Eight);
        let mut w = e.write_header().expect("png header");
        w.write_image_data(&[255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255])
            .expect("png data");
    }
    out
}

/// Checks `ray` (run in `cwd`) cleanly, renders it at 64×64 and checks
/// the quadrant texture is seen upright: red left of green above blue,
/// white right of blue.
fn assert_quadrants_upright(cwd: &Path, ray: &str, what: &str) {
    let r = crate::common::run_in(cwd, &["check", ray]);
    assert_eq!(r.status, 0, "{what}: check: {}", r.stderr);
    assert!(
        r.stderr.contains("0 errors, 0 warnings"),
        "{what}: {}",
        r.stderr
    );
    assert_rendered_quadrants_upright(cwd, ray, what);
}

/// [`assert_quadrants_upright`] without the check (`check` reads `.ray`
/// scenes only).
fn assert_rendered_quadrants_upright(cwd: &Path, ray: &str, what: &str) {
    let out = format!("{ray}.png");
    let r = crate::common::run_in(cwd, &["render", "-q", "-R", "64", "64", "-O", &out, ray]);
    assert_eq!(r.status, 0, "{what}: render: {}", r.stderr);
    let (w, _, px) = rayshade::render::output::read_png_rgb8(&cwd.join(&out)).expect("png");
    // Centroids (x, y, count) of red, green, blue and white pixels.
    let mut sums = [(0.0f64, 0.0f64, 0usize); 4];
    for (i, p) in px.chunks(3).enumerate() {
        let [r, g, b] = [p[0], p[1], p[2]].map(f64::from);
        let dominant = |a: f64, o1: f64, o2: f64| a > 60.0 && a > 2.0 * o1 && a > 2.0 * o2;
        let class = if dominant(r, g, b) {
            0
        } else if dominant(g, r, b) {
            1
        } else if dominant(b, r, g) {
            2
        } else if r.min(g).min(b) > 100.0 && r.max(g).max(b) - r.min(g).min(b) < 40.0 {
            3
        } else {
            continue;
        };
        let s = &mut sums[class];
        s.0 += (i % w) as f64;
        s.1 += (i / w) as f64;
        s.2 += 1;
    }
    for (k, s) in sums.iter().enumerate() {
        assert!(s.2 >= 20, "{what}: colour {k} on {} pixels: {sums:?}", s.2);
    }
    let c: Vec<(f64, f64)> = sums
        .iter()
        .map(|s| (s.0 / s.2 as f64, s.1 / s.2 as f64))
        .collect();
    let (red, green, blue, white) = (c[0], c[1], c[2], c[3]);
    assert!(
        red.0 < green.0 && blue.0 < white.0,
        "{what}: left/right {c:?}"
    );
    assert!(
        red.1 < blue.1 && green.1 < white.1,
        "{what}: top/bottom {c:?}"
    );
}

/// Checks `path` is an mtv file of the quadrant picture: `2 2`, then the
/// top row red, green, as the original rayshade reads it (row 0 first).
fn assert_quadrant_mtv(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(bytes.len(), 4 + 2 * 2 * 3, "{}", path.display());
    assert_eq!(&bytes[..4], b"2 2\n", "{}", path.display());
    assert_eq!(&bytes[4..10], &[255, 0, 0, 0, 255, 0], "first row");
    assert_eq!(&bytes[10..], &[0, 0, 255, 255, 255, 255], "second row");
}

#[test]
fn mtl_texture_maps_become_image_textures_that_render_upright() {
    for format in [TextureFormat::Mtv, TextureFormat::Png] {
        mtl_texture_maps_render_upright_as(format);
    }
}

fn mtl_texture_maps_render_upright_as(format: TextureFormat) {
    let dir = fresh_dir(&format!("import-mtl-texture-{format:?}"));
    let ext = match format {
        TextureFormat::Mtv => "mtv",
        TextureFormat::Png => "png",
    };
    std::fs::write(dir.join("tex.png"), quadrant_png()).expect("write");
    std::fs::write(dir.join("my tex.png"), quadrant_png()).expect("write");
    std::fs::write(dir.join("photo.jpg"), [0xff, 0xd8, 0xff, 0xe0, 0, 0]).expect("write");
    // A quad facing −Y (the framing camera's side), v up along +Z.
    let quad = "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
                usemtl tex\nf 1/1 2/2 3/3 4/4\n";
    std::fs::write(dir.join("quad.obj"), format!("mtllib quad.mtl\n{quad}")).expect("write");
    std::fs::write(
        dir.join("quad.mtl"),
        "newmtl tex\nKd 1 1 1\nmap_Kd tex.png\nmap_Bump tex.png\nmap_Ks photo.jpg\n",
    )
    .expect("write");
    // A name rayshade cannot write, with an option it has no use for.
    std::fs::write(dir.join("spaced.obj"), format!("mtllib spaced.mtl\n{quad}")).expect("write");
    std::fs::write(
        dir.join("spaced.mtl"),
        "newmtl tex\nKd 1 1 1\nmap_Kd -clamp on -s 1 1 my tex.png\n",
    )
    .expect("write");
    std::fs::create_dir_all(dir.join("out")).expect("mkdir");
    let options = ConvertOptions {
        texture_format: format,
        ..ConvertOptions::default()
    };
    let convert_to = |input: &str, output: &str| {
        let o = convert(
            &dir.join(input),
            &dir.join(output),
            &options,
            &LoadOptions::default(),
        );
        assert!(o.stats.is_some(), "{input} → {output}");
        let text = std::fs::read_to_string(dir.join(output)).expect("read .ray");
        (o.diagnostics, text)
    };
    // Beside the OBJ: the texture by its own name (as an mtv file made
    // from it, for the original rayshade).
    let (diags, text) = convert_to("quad.obj", "quad.ray");
    assert!(
        text.contains(&format!(
            "texture image tex.{ext} component diffuse scale 1 -1 1 translate 0 1 0"
        )),
        "{text}"
    );
    let infos: Vec<String> = diags
        .iter()
        .filter(|d| d.code.code == "RS956")
        .map(|d| d.message.clone())
        .collect();
    assert!(infos.iter().any(|m| m.contains("map_Bump")), "{infos:?}");
    // map_Ks is a JPEG now read, but this one is six bytes: it cannot be
    // decoded, and the material keeps its colours.
    assert!(
        diags
            .iter()
            .any(|d| d.message.contains("photo.jpg") && d.message.contains("cannot be decoded")),
        "{:?}",
        diags.iter().map(|d| &d.message).collect::<Vec<_>>()
    );
    assert!(
        !diags.iter().any(|d| d.code.code == "RS960"),
        "an exact picture needs no note"
    );
    assert_eq!(
        std::fs::read(dir.join("tex.png")).expect("png"),
        quadrant_png()
    );
    if format == TextureFormat::Mtv {
        assert_quadrant_mtv(&dir.join("tex.mtv"));
    }
    assert_quadrants_upright(&dir, "quad.ray", "beside");
    // Elsewhere: by its path from there (the mtv file is written there);
    // checked from another folder.
    let (_, text) = convert_to("quad.obj", "out/quad.ray");
    match format {
        TextureFormat::Png => assert!(text.contains("texture image ../tex.png"), "{text}"),
        TextureFormat::Mtv => {
            assert!(text.contains("texture image tex.mtv"), "{text}");
            assert_quadrant_mtv(&dir.join("out/tex.mtv"));
        }
    }
    assert_quadrants_upright(&dir.join("out"), "quad.ray", "in out/");
    assert_quadrants_upright(
        &crate::common::root(),
        &format!("{}/out/quad.ray", dir.display()),
        "from the root",
    );
    // `my tex.png` is copied beside the .ray as `my_tex.png` (or `.mtv`).
    let (diags, text) = convert_to("spaced.obj", "out/spaced.ray");
    assert!(
        text.contains(&format!("texture image my_tex.{ext}")),
        "{text}"
    );
    assert!(dir.join(format!("out/my_tex.{ext}")).is_file());
    let infos: Vec<String> = diags.iter().map(|d| d.message.clone()).collect();
    assert!(infos.iter().any(|m| m.contains("`-clamp`")), "{infos:?}");
    assert!(infos.iter().any(|m| m.contains("copied")), "{infos:?}");
    assert_quadrants_upright(&dir.join("out"), "spaced.ray", "copied");
    // Faces without uvs keep the surface untextured, and say so.
    std::fs::write(
        dir.join("nouv.obj"),
        "mtllib quad.mtl\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nusemtl tex\nf 1 2 3\n",
    )
    .expect("write");
    let (scene, diags) = import(&dir.join("nouv.obj"), None);
    assert_eq!(scene.primitive_counts(), vec![("triangle", 1)]);
    assert!(
        diags
            .iter()
            .any(|d| d.message.contains("no texture coordinates")),
        "{:?}",
        errors_and_warnings(&diags)
    );
}

#[test]
fn textures_with_alpha_become_mtv_with_a_note_and_one_file_per_image() {
    let dir = fresh_dir("import-mtl-texture-alpha");
    let mut rgba = Vec::new();
    {
        let mut e = png::Encoder::new(&mut rgba, 2, 1);
        e.set_color(png::ColorType::Rgba);
        e.set_depth(png::BitDepth::Eight);
        let mut w = e.write_header().expect("png header");
        w.write_image_data(&[10, 20, 30, 255, 40, 50, 60, 0])
            .expect("png data");
    }
    std::fs::write(dir.join("a.png"), &rgba).expect("write");
    std::fs::write(dir.join("bad.png"), &rgba[..rgba.len() - 20]).expect("write");
    let quad = "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nvt 0 0\nvt 1 0\nvt 1 1\n\
                usemtl one\nf 1/1 2/2 3/3\nusemtl two\nf 3/3 2/2 1/1\nusemtl bad\nf 1/1 3/3 2/2\n";
    std::fs::write(dir.join("m.obj"), format!("mtllib m.mtl\n{quad}")).expect("write");
    std::fs::write(
        dir.join("m.mtl"),
        "newmtl one\nmap_Kd a.png\nnewmtl two\nmap_Ka a.png\nnewmtl bad\nmap_Kd bad.png\n",
    )
    .expect("write");
    let o = convert(
        &dir.join("m.obj"),
        &dir.join("m.ray"),
        &ConvertOptions::default(),
        &LoadOptions::default(),
    );
    let stats = o.stats.expect("converted");
    // Two materials, one image: one mtv file, one note.
    assert_eq!(stats.files, vec![dir.join("m.ray"), dir.join("a.mtv")]);
    assert_eq!(
        std::fs::read(dir.join("a.mtv")).expect("mtv"),
        b"2 1\n\x0a\x14\x1e\x28\x32\x3c"
    );
    let notes: Vec<_> = o
        .diagnostics
        .iter()
        .filter(|d| d.code.code == "RS960")
        .collect();
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(
        notes[0].message.contains("1 pixel that was not opaque"),
        "{}",
        notes[0].message
    );
    let p = o
        .source
        .as_ref()
        .expect("source")
        .map
        .position(notes[0].labels[0].span);
    assert!(p.name.ends_with("m.mtl") && p.line == 2, "{p:?}");
    // A damaged PNG is named and left out; the rest comes through.
    let bad: Vec<_> = o
        .diagnostics
        .iter()
        .filter(|d| d.code.code == "RS955")
        .collect();
    assert!(
        bad.len() == 1 && bad[0].message.contains("bad.png"),
        "{bad:?}"
    );
    let text = std::fs::read_to_string(dir.join("m.ray")).expect("ray");
    assert_eq!(text.matches("texture image a.mtv").count(), 2, "{text}");
    let r = crate::common::run_in(&dir, &["check", "m.ray"]);
    assert_eq!(r.status, 0, "{}", r.stderr);
    assert!(r.stderr.contains("0 errors, 0 warnings"), "{}", r.stderr);
}

#[test]
fn gltf_base_color_textures_render_and_embedded_images_are_written_beside() {
    for format in [TextureFormat::Mtv, TextureFormat::Png] {
        gltf_base_color_textures_render_as(format);
    }
}

fn gltf_base_color_textures_render_as(format: TextureFormat) {
    let dir = fresh_dir(&format!("import-gltf-texture-{format:?}"));
    let ext = match format {
        TextureFormat::Mtv => "mtv",
        TextureFormat::Png => "png",
    };
    let options = ConvertOptions {
        texture_format: format,
        ..ConvertOptions::default()
    };
    let image = quadrant_png();
    // A quad in glTF's XY plane facing +Z (after the Y-up turn: facing
    // −Y), uvs with v down the image as glTF has them.
    let mut data = Vec::new();
    for v in [-1f32, -1., 0., 1., -1., 0., 1., 1., 0., -1., 1., 0.] {
        data.extend(v.to_le_bytes());
    }
    for v in [0f32, 1., 1., 1., 1., 0., 0., 0.] {
        data.extend(v.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        data.extend(i.to_le_bytes());
    }
    let image_at = data.len();
    data.extend(&image);
    while data.len() % 4 != 0 {
        data.push(0);
    }
    let json = |uri: &str| {
        format!(
            r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
"meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "TEXCOORD_0": 1}}, "indices": 2, "material": 0}}]}}],
"materials": [{{"name": "quad", "pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0,
                 "extensions": {{"KHR_texture_transform": {{"scale": [1, 1]}}}}}}, "metallicFactor": 0}},
               "normalTexture": {{"index": 0}}}}],
"textures": [{{"source": 0}}],
"images": [{{"name": "colours", "bufferView": 3, "mimeType": "image/png"}}],
"accessors": [
  {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1,-1,0], "max": [1,1,0]}},
  {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"}},
  {{"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}}],
"bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 32}},
  {{"buffer": 0, "byteOffset": 80, "byteLength": 12}}, {{"buffer": 0, "byteOffset": {image_at}, "byteLength": {}}}],
"buffers": [{{{uri}"byteLength": {}}}]}}"#,
            image.len(),
            data.len()
        )
    };
    let embedded = format!(
        "\"uri\": \"data:application/octet-stream;base64,{}\", ",
        rayshade::converters::gltf::back::base64(&data)
    );
    std::fs::write(dir.join("quad.gltf"), json(&embedded)).expect("write");
    std::fs::write(dir.join("quad.glb"), glb(&json(""), &data)).expect("write");
    for input in ["quad.gltf", "quad.glb"] {
        let ray = format!("{input}.ray");
        let o = convert(
            &dir.join(input),
            &dir.join(&ray),
            &options,
            &LoadOptions::default(),
        );
        let stats = o.stats.expect("converted");
        assert!(
            errors_and_warnings(&o.diagnostics).is_empty(),
            "{:?}",
            errors_and_warnings(&o.diagnostics)
        );
        assert!(
            o.diagnostics
                .iter()
                .any(|d| d.code.code == "RS956" && d.message.contains("normal maps")),
            "{input}"
        );
        assert!(
            o.diagnostics
                .iter()
                .any(|d| d.code.code == "RS956" && d.message.contains("KHR_texture_transform")),
            "{input}"
        );
        // The embedded PNG is written beside the .ray, as it was or as mtv.
        let written = dir.join(format!("quad_colours.{ext}"));
        assert!(stats.files.contains(&written), "{:?}", stats.files);
        match format {
            TextureFormat::Png => assert_eq!(std::fs::read(&written).expect("image"), image),
            TextureFormat::Mtv => assert_quadrant_mtv(&written),
        }
        let text = std::fs::read_to_string(dir.join(&ray)).expect("read");
        assert!(
            text.contains(&format!(
                "texture image quad_colours.{ext} component diffuse"
            )),
            "{text}"
        );
        assert_quadrants_upright(&dir, &ray, input);
    }
    // An image file beside the glTF file: named by its path from the .ray.
    let external = |uri: &str| {
        json(&embedded).replace(
            r#"{"name": "colours", "bufferView": 3, "mimeType": "image/png"}"#,
            &format!(r#"{{"uri": "{uri}"}}"#),
        )
    };
    std::fs::write(dir.join("quad_colours.png"), &image).expect("write");
    std::fs::write(dir.join("ext.gltf"), external("quad_colours.png")).expect("write");
    std::fs::create_dir_all(dir.join("out")).expect("mkdir");
    let o = convert(
        &dir.join("ext.gltf"),
        &dir.join("out/ext.ray"),
        &options,
        &LoadOptions::default(),
    );
    assert!(o.stats.is_some());
    let text = std::fs::read_to_string(dir.join("out/ext.ray")).expect("read");
    match format {
        TextureFormat::Png => {
            assert!(text.contains("texture image ../quad_colours.png"), "{text}")
        }
        TextureFormat::Mtv => {
            assert!(text.contains("texture image quad_colours.mtv"), "{text}");
            assert_quadrant_mtv(&dir.join("out/quad_colours.mtv"));
        }
    }
    assert_eq!(
        std::fs::read(dir.join("quad_colours.png")).expect("png"),
        image
    );
    assert_quadrants_upright(&dir.join("out"), "ext.ray", "external image");
    // A missing image: RS955 at its uri, the geometry still comes through.
    let missing = dir.join("missing.gltf");
    std::fs::write(&missing, external("nothere.png")).expect("write");
    let (scene, diags) = import(&missing, None);
    let got = located(&scene, &diags);
    assert!(got.contains(&("RS955".to_string(), 7, 20)), "{got:?}");
    assert_eq!(scene.primitive_counts(), vec![("triangleuv", 2)]);
    // Reading alone (no .ray to write beside, as `render quad.glb`): the
    // scene keeps the embedded image's bytes, and its texture names them.
    let (scene, diags) = import(&dir.join("quad.glb"), None);
    assert!(
        !diags.iter().any(|d| d.message.contains("embedded image")),
        "{:?}",
        errors_and_warnings(&diags)
    );
    assert_eq!(scene.embedded_files.0.len(), 1);
    let key = scene.embedded_files.0.keys().next().expect("one image");
    assert!(
        key.to_string_lossy().ends_with("quad.glb#images[0]"),
        "{key:?}"
    );
    assert_rendered_quadrants_upright(&dir, "quad.glb", "embedded, rendered from the .glb");
}

/// A 64×64 JPEG of the quadrant picture (red, green / blue, white), each
/// quadrant flat, so that its middle decodes to nearly the colour.
fn quadrant_jpeg() -> Vec<u8> {
    let mut rgb = Vec::with_capacity(64 * 64 * 3);
    for y in 0..64 {
        for x in 0..64 {
            rgb.extend_from_slice(match (x < 32, y < 32) {
                (true, true) => &[255, 0, 0],
                (false, true) => &[0, 255, 0],
                (true, false) => &[0, 0, 255],
                (false, false) => &[255, 255, 255],
            });
        }
    }
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 95)
        .encode(&rgb, 64, 64, image::ExtendedColorType::Rgb8)
        .expect("encode a JPEG");
    out
}

/// JPEG textures (issue 14 §4): an MTL `map_Kd` JPEG is converted to an
/// mtv file for the original (or kept as it is with `--texture-format
/// png`), renders upright either way, and rendering the OBJ itself gives
/// the same picture as rendering its `.ray`; a `.ray` names a JPEG in
/// `texture image` and `check` reads its size and channels.
#[test]
fn jpeg_textures_are_decoded_from_mtl_and_ray_scenes() {
    let dir = fresh_dir("import-jpeg-texture");
    std::fs::write(dir.join("tex.jpg"), quadrant_jpeg()).expect("write");
    let quad = "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
                usemtl tex\nf 1/1 2/2 3/3 4/4\n";
    std::fs::write(dir.join("quad.obj"), format!("mtllib quad.mtl\n{quad}")).expect("write");
    std::fs::write(
        dir.join("quad.mtl"),
        "newmtl tex\nKd 1 1 1\nmap_Kd tex.jpg\n",
    )
    .expect("write");
    for (format, ray, image) in [
        (TextureFormat::Mtv, "quad_mtv.ray", "tex.mtv"),
        (TextureFormat::Png, "quad_native.ray", "tex.jpg"),
    ] {
        let options = ConvertOptions {
            texture_format: format,
            ..ConvertOptions::default()
        };
        let o = convert(
            &dir.join("quad.obj"),
            &dir.join(ray),
            &options,
            &LoadOptions::default(),
        );
        assert!(o.stats.is_some(), "{ray}: {:?}", o.diagnostics);
        assert!(
            !o.diagnostics
                .iter()
                .any(|d| d.message.contains("tex.jpg") || d.message.contains("texture")),
            "{ray}: {:?}",
            o.diagnostics.iter().map(|d| &d.message).collect::<Vec<_>>()
        );
        let text = std::fs::read_to_string(dir.join(ray)).expect("read .ray");
        assert!(
            text.contains(&format!("texture image {image} component diffuse")),
            "{text}"
        );
        assert_quadrants_upright(&dir, ray, &format!("{format:?}"));
    }
    let mtv = std::fs::read(dir.join("tex.mtv")).expect("the mtv made from the JPEG");
    assert!(mtv.starts_with(b"64 64\n") && mtv.len() == 6 + 64 * 64 * 3);
    // The OBJ rendered directly decodes the JPEG itself: the same picture
    // as the .ray with the mtv made from it, and with the JPEG.
    let render = |scene: &str| {
        let out = format!("{scene}.direct.png");
        let r = crate::common::run_in(&dir, &["render", "-q", "-R", "48", "48", "-O", &out, scene]);
        assert_eq!(r.status, 0, "{scene}: {}", r.stderr);
        rayshade::render::output::read_png_rgb8(&dir.join(out))
            .expect("png")
            .2
    };
    let direct = render("quad.obj");
    assert!(
        direct == render("quad_mtv.ray"),
        "OBJ and its .ray (mtv) differ"
    );
    assert!(
        direct == render("quad_native.ray"),
        "OBJ and its .ray (JPEG) differ"
    );
    // A grey JPEG is one channel: `component reflect` takes it, as a grey
    // PNG; a colour JPEG is refused there, as a colour PNG is.
    let mut grey = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut grey, 90)
        .encode(&[128u8; 16 * 16], 16, 16, image::ExtendedColorType::L8)
        .expect("encode");
    std::fs::write(dir.join("grey.jpg"), grey).expect("write");
    for (image, ok) in [("grey.jpg", true), ("tex.jpg", false)] {
        std::fs::write(
            dir.join("c.ray"),
            format!("sphere 1 0 0 0 texture image {image} component reflect\n"),
        )
        .expect("write");
        let r = crate::common::run_in(&dir, &["check", "c.ray"]);
        assert_eq!(r.stderr.contains("RS061"), !ok, "{image}: {}", r.stderr);
    }
}

/// `render model.glb` uses the images the file embeds (issue 14 §4): the
/// export of glass.ray (its checker baked into an embedded PNG) renders
/// the same, pixel for pixel, as the `.ray` converted from that `.glb`,
/// which writes the image beside it; nothing is said to be dropped.
#[test]
fn a_glb_renders_with_its_embedded_images() {
    let dir = fresh_dir("import-glb-embedded-render");
    let glass = corpus().join("rayshade4-examples/glass.ray");
    let o = convert(
        &glass,
        &dir.join("glass.glb"),
        &ConvertOptions::default(),
        &LoadOptions::default(),
    );
    assert!(o.stats.is_some(), "{:?}", o.diagnostics);
    std::fs::create_dir_all(dir.join("back")).expect("mkdir");
    let o = convert(
        &dir.join("glass.glb"),
        &dir.join("back/glass.ray"),
        &ConvertOptions::default(),
        &LoadOptions::default(),
    );
    assert!(o.stats.is_some(), "{:?}", o.diagnostics);
    let render = |cwd: &Path, scene: &str, out: &str| {
        let r = crate::common::run_in(cwd, &["render", "-R", "40", "40", "-O", out, scene]);
        assert_eq!(r.status, 0, "{scene}: {}", r.stderr);
        (
            r.stderr,
            rayshade::render::output::read_png_rgb8(&cwd.join(out))
                .expect("png")
                .2,
        )
    };
    let (said, from_glb) = render(&dir, "glass.glb", "glb.png");
    assert!(!said.contains("embedded image"), "{said}");
    let (_, from_ray) = render(&dir.join("back"), "glass.ray", "ray.png");
    assert!(
        from_glb == from_ray,
        "the .glb and its .ray render differently"
    );
    // The checker is in the picture: more than a handful of colours.
    let colours: std::collections::HashSet<&[u8]> = from_glb.chunks(3).collect();
    assert!(colours.len() > 50, "{} colours", colours.len());
}
