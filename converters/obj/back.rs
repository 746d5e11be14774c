//! The Wavefront OBJ + MTL writer. OBJ has no instancing, so instances are
//! expanded: every mesh is written once per node that uses it, in world
//! coordinates (turned to +Y up unless `--up z`). One `g` group per node
//! with a mesh, named after the nearest named object above it; `usemtl`
//! per rayshade surface; `vn` and `vt` from the mesh; materials in a `.mtl`
//! file beside the `.obj` with rayshade's own numbers (Kd, Ka, Ks, Ns, d,
//! Ni).

use std::fmt::Write as _;
use std::path::Path;

use crate::converters::{Backend, ConvertOptions, Format, OutputFile, Up};
use crate::diagnostic::{codes, Diagnostic, Diagnostics, Locator};
use crate::proc::mesh::normal_xform;
use crate::proc::scene_mesh::MeshScene;
use crate::scene::transform::Affine;
use crate::scene::Scene;

pub struct ObjWriter;

/// A name safe for OBJ/MTL statements (no white space).
fn clean(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_whitespace() || c.is_control() {
                '_'
            } else {
                c
            }
        })
        .collect();
    if s.is_empty() {
        "unnamed".into()
    } else {
        s
    }
}

impl Backend for ObjWriter {
    fn format(&self) -> Format {
        Format::Obj
    }

    fn write(
        &self,
        scene: &Scene,
        ms: &MeshScene,
        options: &ConvertOptions,
        target: &Path,
        diags: &mut Diagnostics,
    ) -> Result<Vec<OutputFile>, String> {
        let stem = target
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into());
        let mtl_name = format!("{stem}.mtl");
        let up = match options.up {
            // (x, y, z) → (x, z, −y): rayshade's +Z becomes +Y.
            Up::Y => Affine {
                m: [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]],
                t: [0.0; 3],
            },
            Up::Z => Affine::IDENTITY,
        };
        let mut obj = String::new();
        let _ = writeln!(
            obj,
            "# rayshade {} convert: {} triangles, instances expanded",
            env!("CARGO_PKG_VERSION"),
            ms.expanded_triangles()
        );
        let _ = writeln!(obj, "mtllib {mtl_name}");
        // Names of the nearest named ancestor of each node.
        let mut owner: Vec<Option<String>> = vec![None; ms.nodes.len()];
        let mut stack: Vec<(u32, Option<String>)> = ms.roots.iter().map(|&r| (r, None)).collect();
        while let Some((n, inherited)) = stack.pop() {
            let node = &ms.nodes[n as usize];
            let name = node.name.clone().or(inherited);
            owner[n as usize] = name.clone();
            for &c in &node.children {
                stack.push((c, name.clone()));
            }
        }
        let (mut nv, mut group) = (1usize, 0usize);
        let mut used = vec![false; ms.materials.len()];
        ms.walk(|id, node, world| {
            let Some(mi) = node.mesh else { return };
            let m = &ms.meshes[mi as usize].mesh;
            if m.triangles.is_empty() {
                return;
            }
            let w = world.then(&up);
            let inv = w.inverse().unwrap_or(Affine::IDENTITY);
            group += 1;
            let g = match &owner[id as usize] {
                Some(n) => format!("{}_{group}", clean(n)),
                None => format!("{}_{group}", clean(&node.label)),
            };
            let _ = writeln!(obj, "g {g}");
            for p in &m.positions {
                let q = w.point(*p);
                let _ = writeln!(obj, "v {} {} {}", q.x, q.y, q.z);
            }
            for t in &m.uvs {
                let _ = writeln!(obj, "vt {} {}", t.x, t.y);
            }
            for n in &m.normals {
                let k = normal_xform(&inv, *n);
                let _ = writeln!(obj, "vn {} {} {}", k.x, k.y, k.z);
            }
            let flip = w.determinant() < 0.0;
            let mut current = u32::MAX;
            for (t, &s) in m.triangles.iter().zip(&m.tri_source) {
                let mat = m.sources[s as usize].material;
                if mat != current {
                    current = mat;
                    used[mat as usize] = true;
                    let _ = writeln!(obj, "usemtl m{mat}");
                }
                let [a, b, c] = t.map(|i| i as usize + nv);
                let (b, c) = if flip { (c, b) } else { (b, c) };
                let _ = writeln!(obj, "f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}");
            }
            options.progress.advance(m.triangles.len() as u64);
            nv += m.positions.len();
        });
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
            let name =
                s.name
                    .as_deref()
                    .unwrap_or(if mref.surface.0 == 0 { "default" } else { "" });
            let _ = writeln!(mtl, "\nnewmtl m{i}");
            if !name.is_empty() {
                let _ = writeln!(mtl, "# surface {name}");
            }
            let c = |c: crate::scene::Color| format!("{} {} {}", c.r, c.g, c.b);
            let _ = writeln!(mtl, "Ka {}", c(s.ambient));
            let baked = mref.baked.and_then(|b| ms.images.get(b as usize));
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
                    for t in ms.textures_of(tn) {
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
        let mut files = vec![
            OutputFile {
                path: target.to_path_buf(),
                bytes: obj.into_bytes(),
            },
            OutputFile {
                path: target.with_file_name(&mtl_name),
                bytes: mtl.into_bytes(),
            },
        ];
        files.extend(images);
        Ok(files)
    }
}
