//! The 3MF writer (3MF Core 1.3): a zip (the `zip` crate) holding the
//! package's content types, its relationship and one model (XML through
//! `quick-xml`) with the scene's closed solids.
//!
//! * Each shared mesh is one `object` in its own coordinates, its closed
//!   shells only, with one vertex per distinct position (3MF meshes are
//!   indexed, and a closed primitive's seams are bit-identical).
//! * A named object's instance is one `object` of `components` (its
//!   meshes, placed relative to the instance) written once for all the
//!   instances alike, and one build `item` per instance with its world
//!   transform; a mesh node outside named objects is a build item of its
//!   mesh's object. A mirroring map (negative determinant), which 3MF
//!   transforms must not hold, is baked into an object of its own with
//!   the winding turned back.
//! * Colours: a `basematerials` group with one `base` per surface used,
//!   its diffuse colour as `displaycolor` (rayshade writes its colours to
//!   the image as they are, so they are display values); each object's
//!   `pid`/`pindex` is its first surface's, a triangle of another surface
//!   says its own. Textures are not carried over.
//! * Units: the model's `unit` (`--unit`, millimetres by default): one
//!   scene unit is one of them, nothing is scaled.

use std::collections::HashMap;
use std::io::{self, Cursor, Write};
use std::path::Path;

use quick_xml::events::{BytesDecl, BytesText, Event};
use quick_xml::Writer;

use super::Solids;
use crate::converters::obj::back::{distinct, key3};
use crate::converters::{Backend, ConvertOptions, Format, OutputFile};
use crate::diagnostic::Diagnostics;
use crate::proc::mesh::Mesh;
use crate::proc::scene_mesh::MeshScene;
use crate::scene::transform::Affine;
use crate::scene::Scene;

pub struct ThreeMfWriter;

const CORE: &str = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02";

const CONTENT_TYPES: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">
 <Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>
 <Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>
</Types>
"#;

const RELS: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">
 <Relationship Target="/3D/3dmodel.model" Id="rel0" Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>
</Relationships>
"#;

/// The id of the one `basematerials` group.
const MATERIALS_ID: u32 = 1;

/// A mesh object to write: which solid of which mesh, and the map baked
/// into it (for a mirrored node; `None`: the mesh's own coordinates).
struct MeshObject {
    mesh: u32,
    part: usize,
    baked: Option<Affine>,
    name: String,
}

/// The model's objects and build items, before any XML.
#[derive(Default)]
struct Plan {
    meshes: Vec<MeshObject>,
    /// Objects of components: name and (mesh object, transform) each.
    groups: Vec<(String, Vec<(usize, Affine)>)>,
    /// Build items: the object (meshes first, then groups) and transform.
    items: Vec<(usize, Affine)>,
}

/// The bits of a map, to find instances placed alike.
fn bits(a: &Affine) -> [u64; 12] {
    let mut b = [0u64; 12];
    for i in 0..3 {
        for j in 0..3 {
            b[3 * i + j] = (a.m[i][j] + 0.0).to_bits();
        }
        b[9 + i] = (a.t[i] + 0.0).to_bits();
    }
    b
}

/// A named instance: its node, world map and components (mesh object,
/// map in the instance's coordinates).
type Instance = (u32, Affine, Vec<(usize, Affine)>);

/// Which objects and items the mesh scene's solids become.
fn plan(ms: &MeshScene, solids: &Solids) -> Plan {
    let owner = ms.named_owners();
    let mut plan = Plan::default();
    let mut mesh_object: HashMap<(u32, usize), usize> = HashMap::new();
    // Per named instance: its world map and its components, in the
    // instance's coordinates (the locals below it, alike for every
    // instance of the object, bit for bit).
    let mut instances: Vec<Instance> = Vec::new();
    let mut instance_of: HashMap<u32, usize> = HashMap::new();
    let mut relative: Vec<Affine> = vec![Affine::IDENTITY; ms.nodes.len()];
    let mut parent = vec![0u32; ms.nodes.len()];
    for (p, n) in ms.nodes.iter().enumerate() {
        for &c in &n.children {
            parent[c as usize] = p as u32;
        }
    }
    ms.walk(|id, node, world| {
        let rel = match owner[id as usize] {
            Some(o) if o == id => Affine::IDENTITY,
            // The parent's map, already walked.
            Some(_) => node.local.then(&relative[parent[id as usize] as usize]),
            None => *world,
        };
        relative[id as usize] = rel;
        if owner[id as usize] == Some(id) {
            instance_of.insert(id, instances.len());
            instances.push((id, *world, Vec::new()));
        }
        let Some(mi) = node.mesh else { return };
        let parts = solids.mesh_parts(node.mesh);
        for part in 0..parts.len() {
            let name = match parts.len() {
                1 => ms.meshes[mi as usize].name.clone(),
                _ => format!("{}_{}", ms.meshes[mi as usize].name, part + 1),
            };
            if world.determinant() < 0.0 || rel.determinant() < 0.0 {
                plan.meshes.push(MeshObject {
                    mesh: mi,
                    part,
                    baked: Some(*world),
                    name,
                });
                plan.items.push((plan.meshes.len() - 1, Affine::IDENTITY));
                continue;
            }
            let object = *mesh_object.entry((mi, part)).or_insert_with(|| {
                plan.meshes.push(MeshObject {
                    mesh: mi,
                    part,
                    baked: None,
                    name,
                });
                plan.meshes.len() - 1
            });
            match owner[id as usize] {
                Some(o) => instances[instance_of[&o]].2.push((object, rel)),
                None => plan.items.push((object, *world)),
            }
        }
    });
    let mut group_of: HashMap<Vec<(usize, [u64; 12])>, usize> = HashMap::new();
    let groups_start = plan.meshes.len();
    for (id, world, components) in instances {
        if components.is_empty() {
            continue;
        }
        let key: Vec<(usize, [u64; 12])> = components.iter().map(|(o, a)| (*o, bits(a))).collect();
        let name = ms.nodes[id as usize].name.clone().unwrap_or_default();
        let group = *group_of.entry(key).or_insert_with(|| {
            plan.groups.push((name, components));
            plan.groups.len() - 1
        });
        plan.items.push((groups_start + group, world));
    }
    plan
}

/// A 3MF `transform`: the row-vector matrix's 3×3 part, then the
/// translation (3MF's own convention, as [`Affine`]'s).
fn transform(a: &Affine) -> String {
    let m = &a.m;
    let v = [
        m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2], a.t[0],
        a.t[1], a.t[2],
    ];
    v.map(|x| (x + 0.0).to_string()).join(" ")
}

/// `#RRGGBB` of a colour.
fn display_color(c: crate::scene::Color) -> String {
    let byte = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    format!("#{:02X}{:02X}{:02X}", byte(c.r), byte(c.g), byte(c.b))
}

/// The vertices and triangles of a mesh object: one vertex per distinct
/// position of the kept triangles, triangles whose corners meet left out.
fn indexed(
    mesh: &Mesh,
    kept: &[u32],
    baked: Option<&Affine>,
) -> (Vec<glam::DVec3>, Vec<([u32; 3], u32)>) {
    let flip = baked.is_some_and(|b| b.determinant() < 0.0);
    let place = |p| baked.map_or(p, |b: &Affine| b.point(p));
    let corners: Vec<glam::DVec3> = kept
        .iter()
        .flat_map(|&t| mesh.triangles[t as usize].map(|i| place(mesh.positions[i as usize])))
        .collect();
    let (index_of, reps) = distinct(corners.iter().map(|&p| key3(p)));
    let positions = reps.iter().map(|&r| corners[r as usize]).collect();
    let triangles = kept
        .iter()
        .enumerate()
        .filter_map(|(k, &t)| {
            let [a, b, c] = [0, 1, 2].map(|j| index_of[3 * k + j]);
            let material = mesh.sources[mesh.tri_source[t as usize] as usize].material;
            let tri = if flip { [a, c, b] } else { [a, b, c] };
            (a != b && b != c && a != c).then_some((tri, material))
        })
        .collect();
    (positions, triangles)
}

type Xml = Writer<Vec<u8>>;

fn write_mesh_object(
    w: &mut Xml,
    id: usize,
    object: &MeshObject,
    ms: &MeshScene,
    solids: &Solids,
    pindex: &[u32],
) -> io::Result<()> {
    let mesh = &ms.meshes[object.mesh as usize].mesh;
    let (positions, triangles) = indexed(
        mesh,
        &solids.parts[object.mesh as usize][object.part],
        object.baked.as_ref(),
    );
    let first = triangles.first().map_or(0, |t| t.1);
    let (id, pid, own) = (
        id.to_string(),
        MATERIALS_ID.to_string(),
        pindex[first as usize].to_string(),
    );
    w.create_element("object")
        .with_attributes([
            ("id", id.as_str()),
            ("type", "model"),
            ("name", object.name.as_str()),
            ("pid", pid.as_str()),
            ("pindex", own.as_str()),
        ])
        .write_inner_content(|w| {
            w.create_element("mesh").write_inner_content(|w| {
                w.create_element("vertices").write_inner_content(|w| {
                    for p in &positions {
                        let [x, y, z] = [p.x, p.y, p.z].map(|c| (c + 0.0).to_string());
                        w.create_element("vertex")
                            .with_attributes([
                                ("x", x.as_str()),
                                ("y", y.as_str()),
                                ("z", z.as_str()),
                            ])
                            .write_empty()?;
                    }
                    Ok(())
                })?;
                w.create_element("triangles").write_inner_content(|w| {
                    for (t, material) in &triangles {
                        let [a, b, c] = t.map(|i| i.to_string());
                        let e = w.create_element("triangle").with_attributes([
                            ("v1", a.as_str()),
                            ("v2", b.as_str()),
                            ("v3", c.as_str()),
                        ]);
                        if *material == first {
                            e.write_empty()?;
                        } else {
                            let p1 = pindex[*material as usize].to_string();
                            e.with_attributes([("pid", pid.as_str()), ("p1", p1.as_str())])
                                .write_empty()?;
                        }
                    }
                    Ok(())
                })?;
                Ok(())
            })?;
            Ok(())
        })?;
    Ok(())
}

/// The 3MF id of the `index`-th object (meshes, then groups): the base
/// materials are [`MATERIALS_ID`], the objects follow from 2.
fn object_id(index: usize) -> usize {
    index + 2
}

/// The model's XML.
fn model(
    scene: &Scene,
    ms: &MeshScene,
    solids: &Solids,
    options: &ConvertOptions,
) -> io::Result<Vec<u8>> {
    let plan = plan(ms, solids);
    // The materials the written triangles use, numbered in order.
    let mut used = vec![false; ms.materials.len()];
    for object in &plan.meshes {
        let mesh = &ms.meshes[object.mesh as usize].mesh;
        for &t in &solids.parts[object.mesh as usize][object.part] {
            used[mesh.sources[mesh.tri_source[t as usize] as usize].material as usize] = true;
        }
    }
    // One base per surface: the materials of a surface differ only in
    // their textures, which 3MF does not carry.
    let mut pindex = vec![0u32; ms.materials.len()];
    let mut bases: Vec<usize> = Vec::new();
    let mut base_of: HashMap<crate::scene::SurfaceId, u32> = HashMap::new();
    for (i, mref) in ms.materials.iter().enumerate().filter(|(i, _)| used[*i]) {
        pindex[i] = *base_of.entry(mref.surface).or_insert_with(|| {
            bases.push(i);
            bases.len() as u32 - 1
        });
    }
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 1);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let application = format!("rayshade {} convert", env!("CARGO_PKG_VERSION"));
    w.create_element("model")
        .with_attributes([
            ("unit", options.unit.name()),
            ("xml:lang", "en-US"),
            ("xmlns", CORE),
        ])
        .write_inner_content(|w| {
            w.create_element("metadata")
                .with_attribute(("name", "Application"))
                .write_text_content(BytesText::new(&application))?;
            w.create_element("resources").write_inner_content(|w| {
                let id = MATERIALS_ID.to_string();
                w.create_element("basematerials")
                    .with_attribute(("id", id.as_str()))
                    .write_inner_content(|w| {
                        for &i in &bases {
                            let mref = &ms.materials[i];
                            let s = scene.surface(mref.surface);
                            let name = match (&s.name, mref.surface.0) {
                                (Some(n), _) => n.to_string(),
                                (None, 0) => "default".into(),
                                (None, _) => format!("surface_{i}"),
                            };
                            let color = display_color(s.diffuse);
                            w.create_element("base")
                                .with_attributes([
                                    ("name", name.as_str()),
                                    ("displaycolor", color.as_str()),
                                ])
                                .write_empty()?;
                        }
                        Ok(())
                    })?;
                for (k, object) in plan.meshes.iter().enumerate() {
                    write_mesh_object(w, object_id(k), object, ms, solids, &pindex)?;
                }
                for (g, (name, components)) in plan.groups.iter().enumerate() {
                    let id = object_id(plan.meshes.len() + g).to_string();
                    w.create_element("object")
                        .with_attributes([
                            ("id", id.as_str()),
                            ("type", "model"),
                            ("name", name.as_str()),
                        ])
                        .write_inner_content(|w| {
                            w.create_element("components").write_inner_content(|w| {
                                for (object, a) in components {
                                    let (id, t) = (object_id(*object).to_string(), transform(a));
                                    w.create_element("component")
                                        .with_attributes([
                                            ("objectid", id.as_str()),
                                            ("transform", t.as_str()),
                                        ])
                                        .write_empty()?;
                                }
                                Ok(())
                            })?;
                            Ok(())
                        })?;
                }
                Ok(())
            })?;
            w.create_element("build").write_inner_content(|w| {
                for (object, a) in &plan.items {
                    let (id, t) = (object_id(*object).to_string(), transform(a));
                    w.create_element("item")
                        .with_attributes([("objectid", id.as_str()), ("transform", t.as_str())])
                        .write_empty()?;
                }
                Ok(())
            })?;
            Ok(())
        })?;
    Ok(w.into_inner())
}

/// The package: content types, relationships, model.
fn package(model: &[u8]) -> zip::result::ZipResult<Vec<u8>> {
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    for (name, bytes) in [
        ("[Content_Types].xml", CONTENT_TYPES.as_bytes()),
        ("_rels/.rels", RELS.as_bytes()),
        ("3D/3dmodel.model", model),
    ] {
        zip.start_file(name, options)?;
        zip.write_all(bytes)?;
    }
    Ok(zip.finish()?.into_inner())
}

impl Backend for ThreeMfWriter {
    fn format(&self) -> Format {
        Format::ThreeMf
    }

    fn write(
        &self,
        scene: &Scene,
        ms: &MeshScene,
        options: &ConvertOptions,
        target: &Path,
        diags: &mut Diagnostics,
    ) -> Result<Vec<OutputFile>, String> {
        let solids = Solids::of(scene, ms, "3MF", diags);
        if diags.has_errors() {
            return Ok(Vec::new());
        }
        let cannot =
            |e: &dyn std::fmt::Display| format!("cannot write `{}`: {e}", target.display());
        let xml = model(scene, ms, &solids, options).map_err(|e| cannot(&e))?;
        let bytes = package(&xml).map_err(|e| cannot(&e))?;
        Ok(vec![OutputFile {
            path: target.to_path_buf(),
            bytes,
        }])
    }
}
