//! The Wavefront OBJ + MTL writer. OBJ has no instancing, so instances are
//! expanded: every mesh is written once per node that uses it, in world
//! coordinates (turned to +Y up unless `--up z`), and the `.obj` is
//! streamed to its file as it is made (a scene of 7,381 instanced spheres
//! is gigabytes of text), with a warning (RS920) when the expansion makes
//! it large.
//!
//! * One `o` per object: each instance of a named object (named after it,
//!   numbered), and each mesh node outside named objects (named after what
//!   it is: `sphere_3`, `World_primitives_1`), so that Blender and other
//!   importers make objects, not one blob.
//! * Positions are shared: a `v` per distinct position of a mesh, so that
//!   seams and poles, which the tessellators make bit-identical, are one
//!   vertex and a closed primitive is a closed mesh in the file; normals
//!   (`vn`) and uvs (`vt`) are indexed separately, each distinct value
//!   once, and `vt` only for meshes with a baked texture (nothing else
//!   reads them).
//! * `usemtl` per rayshade surface; materials in a `.mtl` file beside the
//!   `.obj` with rayshade's own numbers (Kd, Ka, Ks, Ns, d, Ni).

use std::collections::HashMap;
use std::io::{self, Write};
use std::path::Path;

use glam::{DVec2, DVec3};

use crate::converters::{
    ConvertOptions, Expansion, Format, OutputFile, Progress, StreamingBackend, Up,
};
use crate::diagnostic::{codes, Diagnostic, Diagnostics, Locator};
use crate::proc::mesh::{normal_xform, Mesh};
use crate::proc::scene_mesh::{MaterialRef, MeshScene};
use crate::scene::transform::Affine;
use crate::scene::Scene;

pub struct ObjWriter;

/// A name safe for OBJ/MTL/STL statements (no white space): the one name
/// cleaning, `src/names.rs`.
pub(crate) fn clean(name: &str) -> String {
    crate::names::clean_name(name, crate::names::NameTarget::Statement)
}

/// The bits of a vector, with −0.0 read as 0.0 (the same point or
/// direction).
pub(crate) fn key3(v: DVec3) -> [u64; 3] {
    [v.x + 0.0, v.y + 0.0, v.z + 0.0].map(f64::to_bits)
}

fn key2(v: DVec2) -> [u64; 2] {
    [v.x + 0.0, v.y + 0.0].map(f64::to_bits)
}

/// Each element's index among the distinct values (first-seen order), and
/// the element each distinct value is first found at.
pub(crate) fn distinct<K: std::hash::Hash + Eq>(
    keys: impl Iterator<Item = K>,
) -> (Vec<u32>, Vec<u32>) {
    let mut first: HashMap<K, u32> = HashMap::new();
    let mut of = Vec::new();
    let mut reps = Vec::new();
    for (i, k) in keys.enumerate() {
        let next = reps.len() as u32;
        let d = *first.entry(k).or_insert(next);
        if d == next {
            reps.push(i as u32);
        }
        of.push(d);
    }
    (of, reps)
}

/// How a mesh is written, the same for every node that uses it: its
/// distinct positions, normals and (when used) uvs.
struct Layout {
    position_of: Vec<u32>,
    positions: Vec<u32>,
    normal_of: Vec<u32>,
    normals: Vec<u32>,
    /// `None` when no triangle of the mesh has a baked texture.
    uv: Option<(Vec<u32>, Vec<u32>)>,
}

impl Layout {
    fn of(m: &Mesh, materials: &[MaterialRef]) -> Layout {
        let (position_of, positions) = distinct(m.positions.iter().map(|&p| key3(p)));
        let (normal_of, normals) = distinct(m.normals.iter().map(|&n| key3(n)));
        let textured = m
            .sources
            .iter()
            .any(|s| materials[s.material as usize].baked.is_some());
        let uv = textured.then(|| distinct(m.uvs.iter().map(|&t| key2(t))));
        Layout {
            position_of,
            positions,
            normal_of,
            normals,
            uv,
        }
    }
}

/// The byte counter of [`crate::safe_write`], named here for the STL
/// writer, which streams through it as this one does.
pub(crate) use crate::safe_write::Counting;

/// What writing the `.obj` found out.
struct ObjSummary {
    /// Per material: whether some face uses it.
    used: Vec<bool>,
    bytes: u64,
    /// Bytes of the nodes that repeat a mesh already written.
    repeated_bytes: u64,
    /// Nodes that repeat a mesh, and the meshes they repeat.
    repeats: usize,
    repeated_meshes: usize,
}

/// The map from rayshade's coordinates to the file's.
pub(crate) fn up_map(up: Up) -> Affine {
    match up {
        // (x, y, z) → (x, z, −y): rayshade's +Z becomes +Y.
        Up::Y => Affine {
            m: [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]],
            t: [0.0; 3],
        },
        Up::Z => Affine::IDENTITY,
    }
}

/// The header line saying which axis is up, our own convention
/// (docs/export.md, "OBJ"): `rayshade convert` reading the file back turns
/// it back by default.
pub fn up_comment(up: Up) -> &'static str {
    match up {
        Up::Y => {
            "# rayshade up: y (the scene's +Z is this file's +Y; rayshade convert turns it back)"
        }
        Up::Z => "# rayshade up: z (the scene's +Z is this file's +Z)",
    }
}

/// The comment line holding a surface's exact values, in rayshade's own
/// words (`# rayshade: ambient … noshadow`), which the reader prefers to
/// the MTL statements; `diffuse` is left out when a baked `map_Kd` holds
/// it.
fn surface_comment(s: &crate::scene::Surface, baked: bool) -> String {
    let c = |c: crate::scene::Color| format!("{} {} {}", c.r, c.g, c.b);
    let mut line = format!("# rayshade: ambient {}", c(s.ambient));
    if !baked {
        line += &format!(" diffuse {}", c(s.diffuse));
    }
    line += &format!(
        " specular {} specpow {} reflect {} transp {} body {} index {} extinct {}",
        c(s.specular),
        s.specpow,
        s.reflect,
        s.transp,
        c(s.body),
        s.index,
        s.extinct
    );
    if s.translucency > 0.0 {
        line += &format!(
            " translu {} {} {}",
            s.translucency,
            c(s.translu_color),
            s.translu_exponent
        );
    }
    if s.noshadow {
        line += " noshadow";
    }
    line
}

/// Writes the `.obj` text of the mesh scene to `out`.
fn write_obj(
    ms: &MeshScene,
    up: Up,
    mtl_name: &str,
    progress: &Progress,
    out: &mut dyn Write,
) -> io::Result<ObjSummary> {
    // Buffered here, so that the many small writes of the text are not
    // calls through `dyn Write`.
    let mut out = io::BufWriter::with_capacity(1 << 16, Counting { out, bytes: 0 });
    let up_axis = up;
    let up = up_map(up);
    writeln!(
        out,
        "# rayshade {} convert: {} triangles, instances expanded",
        env!("CARGO_PKG_VERSION"),
        ms.expanded_triangles()
    )?;
    writeln!(out, "{}", up_comment(up_axis))?;
    writeln!(out, "mtllib {mtl_name}")?;
    let owner = ms.named_owners();
    let mut layouts: HashMap<u32, Layout> = HashMap::new();
    let mut copies = vec![0u32; ms.meshes.len()];
    let mut summary = ObjSummary {
        used: vec![false; ms.materials.len()],
        bytes: 0,
        repeated_bytes: 0,
        repeats: 0,
        repeated_meshes: 0,
    };
    // Next free index of each kind (OBJ counts from 1).
    let (mut nv, mut nt, mut nn) = (1usize, 1usize, 1usize);
    let mut objects = 0usize;
    let mut current_object: Option<Option<u32>> = None;
    let mut result = Ok(());
    ms.walk(|id, node, world| {
        if result.is_err() {
            return;
        }
        let Some(mi) = node.mesh else { return };
        let m = &ms.meshes[mi as usize].mesh;
        if m.triangles.is_empty() {
            return;
        }
        let layout = layouts
            .entry(mi)
            .or_insert_with(|| Layout::of(m, &ms.materials));
        let start = written(&out);
        // A named instance is one object; any other mesh node is its own.
        let object = owner[id as usize];
        if object.is_none() || current_object != Some(object) {
            current_object = Some(object);
            objects += 1;
            let name = match object {
                Some(o) => ms.nodes[o as usize].name.as_deref().unwrap_or("object"),
                None => node.label.as_str(),
            };
            if let Err(e) = writeln!(out, "o {}_{objects}", clean(name)) {
                result = Err(e);
                return;
            }
        }
        let w = world.then(&up);
        let inv = w.inverse().unwrap_or(Affine::IDENTITY);
        let flip = w.determinant() < 0.0;
        result = write_mesh(
            &mut out,
            m,
            layout,
            &w,
            &inv,
            flip,
            (nv, nt, nn),
            &mut summary.used,
        );
        nv += layout.positions.len();
        nn += layout.normals.len();
        nt += layout.uv.as_ref().map_or(0, |(_, reps)| reps.len());
        progress.advance(m.triangles.len() as u64);
        copies[mi as usize] += 1;
        if copies[mi as usize] > 1 {
            summary.repeats += 1;
            summary.repeated_bytes += written(&out) - start;
        }
    });
    result?;
    out.flush()?;
    summary.repeated_meshes = copies.iter().filter(|&&c| c > 1).count();
    summary.bytes = written(&out);
    Ok(summary)
}

/// Bytes written so far through the buffered, counting writer.
pub(crate) fn written(out: &io::BufWriter<Counting>) -> u64 {
    out.get_ref().bytes + out.buffer().len() as u64
}

/// One node's copy of a mesh: its `v`, `vt`, `vn` and faces, the indices
/// counting from `base` (positions, uvs, normals).
#[allow(clippy::too_many_arguments)]
fn write_mesh(
    out: &mut impl Write,
    m: &Mesh,
    layout: &Layout,
    w: &Affine,
    inv: &Affine,
    flip: bool,
    base: (usize, usize, usize),
    used: &mut [bool],
) -> io::Result<()> {
    let (nv, nt, nn) = base;
    for &v in &layout.positions {
        let q = w.point(m.positions[v as usize]);
        writeln!(out, "v {} {} {}", q.x, q.y, q.z)?;
    }
    if let Some((_, reps)) = &layout.uv {
        for &v in reps {
            let t = m.uvs[v as usize];
            writeln!(out, "vt {} {}", t.x, t.y)?;
        }
    }
    for &v in &layout.normals {
        let k = normal_xform(inv, m.normals[v as usize]);
        writeln!(out, "vn {} {} {}", k.x, k.y, k.z)?;
    }
    let mut current = u32::MAX;
    for (t, &s) in m.triangles.iter().zip(&m.tri_source) {
        let mat = m.sources[s as usize].material;
        if mat != current {
            current = mat;
            used[mat as usize] = true;
            writeln!(out, "usemtl m{mat}")?;
        }
        let corners = if flip { [t[0], t[2], t[1]] } else { *t };
        out.write_all(b"f")?;
        for i in corners {
            let i = i as usize;
            let p = layout.position_of[i] as usize + nv;
            let n = layout.normal_of[i] as usize + nn;
            match &layout.uv {
                Some((uv_of, _)) => write!(out, " {p}/{}/{n}", uv_of[i] as usize + nt)?,
                None => write!(out, " {p}//{n}")?,
            }
        }
        out.write_all(b"\n")?;
    }
    Ok(())
}

/// The `.mtl` text for the materials used, with the baked images it names.
fn write_mtl(
    scene: &Scene,
    ms: &MeshScene,
    used: &[bool],
    target: &Path,
    stem: &str,
    diags: &mut Diagnostics,
) -> Result<(String, Vec<OutputFile>), String> {
    use std::fmt::Write as _;
    let mut mtl = String::new();
    let _ = writeln!(mtl, "# rayshade surfaces (see docs/materials.md)");
    let loc = Locator::new(&scene.source.map);
    let mut reported = std::collections::HashSet::new();
    let mut images = Vec::new();
    for (i, mref) in ms.materials.iter().enumerate() {
        if !used[i] {
            continue;
        }
        let s = scene.surface(mref.surface);
        let name = s
            .name
            .as_deref()
            .unwrap_or(if mref.surface.0 == 0 { "default" } else { "" });
        let _ = writeln!(mtl, "\nnewmtl m{i}");
        if !name.is_empty() {
            let _ = writeln!(mtl, "# surface {name}");
        }
        let baked = mref.baked.and_then(|b| ms.images.get(b as usize));
        let _ = writeln!(mtl, "{}", surface_comment(s, baked.is_some()));
        let (baked_names, dropped_names) = ms.texture_names(mref, baked.is_some());
        for (what, names) in [("baked", baked_names), ("dropped", dropped_names)] {
            if !names.is_empty() {
                let _ = writeln!(mtl, "# rayshade textures {what}: {}", names.join(" "));
            }
        }
        let c = |c: crate::scene::Color| format!("{} {} {}", c.r, c.g, c.b);
        let _ = writeln!(mtl, "Ka {}", c(s.ambient));
        if let Some(img) = baked {
            // The baked image holds the textured diffuse colour.
            let file = format!("{stem}_m{i}.png");
            let _ = writeln!(mtl, "Kd 1 1 1");
            let _ = writeln!(mtl, "map_Kd {file}");
            images.push(OutputFile {
                path: target.with_file_name(&file),
                bytes: crate::proc::bake::encode_png(img)?,
            });
        } else {
            let _ = writeln!(mtl, "Kd {}", c(s.diffuse));
        }
        let _ = writeln!(mtl, "Ks {}", c(s.specular));
        let _ = writeln!(mtl, "Ns {}", s.specpow);
        let _ = writeln!(mtl, "d {}", (1.0 - s.transp).clamp(0.0, 1.0));
        let _ = writeln!(mtl, "Ni {}", s.index);
        let illum = if s.transp > 0.0 {
            6
        } else if s.reflect > 0.0 {
            3
        } else {
            2
        };
        let _ = writeln!(mtl, "illum {illum}");
        if s.transp > 0.0 {
            let _ = writeln!(mtl, "Tf {}", c(s.body));
        }
        for &tn in &mref.textured_by {
            if baked.is_none() && reported.insert(tn) {
                // A missing image was reported when the scene was read.
                for t in ms.textures_of(tn).iter().filter(|t| !t.image_not_found()) {
                    let d = Diagnostic::new(
                        codes::TEXTURE_DROPPED,
                        format!(
                            "the `{}` texture is not carried over to the OBJ file; the surface's own colours are used",
                            t.kind.name()
                        ),
                    );
                    diags.push(loc.label(d, t.span, None));
                }
            }
        }
    }
    Ok((mtl, images))
}

impl StreamingBackend for ObjWriter {
    fn writes(&self) -> Format {
        Format::Obj
    }

    fn write_main(
        &self,
        scene: &Scene,
        ms: &MeshScene,
        options: &ConvertOptions,
        target: &Path,
        out: &mut dyn Write,
        diags: &mut Diagnostics,
    ) -> Result<Vec<OutputFile>, String> {
        let stem = target
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into());
        let mtl_name = format!("{stem}.mtl");
        let summary = write_obj(ms, options.up, &mtl_name, &options.progress, out)
            .map_err(|e| format!("cannot write `{}`: {e}", target.display()))?;
        Expansion {
            bytes: summary.bytes,
            repeated_bytes: summary.repeated_bytes,
            repeats: summary.repeats,
            repeated_meshes: summary.repeated_meshes,
        }
        .warn(ms, "OBJ", diags);
        let (mtl, images) = write_mtl(scene, ms, &summary.used, target, &stem, diags)?;
        let mut files = vec![OutputFile {
            path: target.with_file_name(&mtl_name),
            bytes: mtl.into_bytes(),
        }];
        files.extend(images);
        Ok(files)
    }
}
