//! The STL writer: binary by default, ASCII with `--ascii`. STL has no
//! instancing, no units and no colours: every node's copy of a solid is
//! written out in world coordinates (RS920 when that makes the file
//! large), streamed to its file as it is made. Binary: an 80-byte header
//! saying what wrote it, the exact triangle count (counted in a first
//! pass), then 50 bytes a triangle; ASCII: one `solid NAME` per top-level
//! solid (a named object's instance, or a mesh node outside one, named as
//! OBJ's `o`). Corners are single precision, as STL holds them; a
//! triangle whose corners meet once rounded is left out.

use std::io::{self, Write};
use std::path::Path;

use glam::DVec3;

use super::{facet_normal, world_triangles, Solids};
use crate::converters::obj::back::{clean, written, Counting};
use crate::converters::{ConvertOptions, Expansion, Format, OutputFile, StreamingBackend};
use crate::diagnostic::Diagnostics;
use crate::proc::scene_mesh::MeshScene;
use crate::scene::Scene;

pub struct StlWriter;

/// A position as STL holds it (single precision), back in f64.
fn single(p: DVec3) -> DVec3 {
    DVec3::new(p.x as f32 as f64, p.y as f32 as f64, p.z as f32 as f64)
}

/// The triangles to write, every node's copy counted.
fn count_triangles(ms: &MeshScene, solids: &Solids) -> u64 {
    let mut total = 0u64;
    ms.walk(|_, node, world| {
        for part in solids.mesh_parts(node.mesh) {
            let mesh = node.mesh.map(|m| &ms.meshes[m as usize].mesh);
            total += mesh.map_or(0, |m| {
                world_triangles(m, part, world, single).count() as u64
            });
        }
    });
    total
}

/// The binary header: what wrote the file (never starting with `solid`,
/// which readers take for ASCII), padded to 80 bytes.
fn header(triangles: u64) -> [u8; 80] {
    let text = format!(
        "binary STL by rayshade {} convert: {triangles} triangles, +Z up",
        env!("CARGO_PKG_VERSION")
    );
    let mut h = [b' '; 80];
    let n = text.len().min(80);
    h[..n].copy_from_slice(&text.as_bytes()[..n]);
    h
}

fn binary_triangle(out: &mut impl Write, t: [DVec3; 3]) -> io::Result<()> {
    let mut rec = [0u8; 50];
    for (k, v) in std::iter::once(facet_normal(t)).chain(t).enumerate() {
        for (j, c) in [v.x, v.y, v.z].into_iter().enumerate() {
            let at = 12 * k + 4 * j;
            rec[at..at + 4].copy_from_slice(&(c as f32).to_le_bytes());
        }
    }
    out.write_all(&rec)
}

fn ascii_triangle(out: &mut impl Write, t: [DVec3; 3]) -> io::Result<()> {
    let n = facet_normal(t);
    writeln!(
        out,
        "facet normal {} {} {}\n outer loop",
        n.x as f32, n.y as f32, n.z as f32
    )?;
    for v in t {
        writeln!(out, "  vertex {} {} {}", v.x as f32, v.y as f32, v.z as f32)?;
    }
    writeln!(out, " endloop\nendfacet")
}

/// Writes the STL of the solids to `out`; returns what expanding the
/// instances cost.
fn write_stl(
    ms: &MeshScene,
    solids: &Solids,
    options: &ConvertOptions,
    out: &mut dyn Write,
) -> Result<Expansion, String> {
    let mut out = io::BufWriter::with_capacity(1 << 16, Counting { out, bytes: 0 });
    let ascii = options.stl_ascii;
    if !ascii {
        let count = count_triangles(ms, solids);
        let count32 = u32::try_from(count).map_err(|_| {
            format!("{count} triangles do not fit binary STL's count (at most 4,294,967,295): write --ascii, or .3mf, which keeps each shared mesh once")
        })?;
        let io = |e: io::Error| e.to_string();
        out.write_all(&header(count)).map_err(io)?;
        out.write_all(&count32.to_le_bytes()).map_err(io)?;
    }
    let owner = ms.named_owners();
    let mut copies = vec![0u32; ms.meshes.len()];
    let mut expansion = Expansion {
        bytes: 0,
        repeated_bytes: 0,
        repeats: 0,
        repeated_meshes: 0,
    };
    // ASCII: the solid being written (its name), and the named instance
    // it is, if it is one.
    let mut open: Option<(String, Option<u32>)> = None;
    let mut solids_begun = 0usize;
    let mut result: io::Result<()> = Ok(());
    ms.walk(|id, node, world| {
        let (Some(mi), false) = (node.mesh, result.is_err()) else {
            return;
        };
        let parts = solids.mesh_parts(node.mesh);
        if parts.is_empty() {
            return;
        }
        let start = written(&out);
        let mesh = &ms.meshes[mi as usize].mesh;
        let object = owner[id as usize];
        result = parts.iter().try_for_each(|part| {
            // A named instance is one solid; each part of any other mesh
            // node is its own.
            let continues = object.is_some() && open.as_ref().is_some_and(|o| o.1 == object);
            if ascii && !continues {
                if let Some((previous, _)) = &open {
                    writeln!(out, "endsolid {previous}")?;
                }
                solids_begun += 1;
                let name = match object {
                    Some(o) => ms.nodes[o as usize].name.as_deref().unwrap_or("object"),
                    None => node.label.as_str(),
                };
                let name = format!("{}_{solids_begun}", clean(name));
                writeln!(out, "solid {name}")?;
                open = Some((name, object));
            }
            for t in world_triangles(mesh, part, world, single) {
                match ascii {
                    true => ascii_triangle(&mut out, t)?,
                    false => binary_triangle(&mut out, t)?,
                }
            }
            Ok(())
        });
        options.progress.advance(mesh.triangle_count() as u64);
        copies[mi as usize] += 1;
        if copies[mi as usize] > 1 {
            expansion.repeats += 1;
            expansion.repeated_bytes += written(&out) - start;
        }
    });
    let finish = |out: &mut io::BufWriter<Counting>| -> io::Result<()> {
        result?;
        if let Some((name, _)) = open {
            writeln!(out, "endsolid {name}")?;
        }
        out.flush()
    };
    finish(&mut out).map_err(|e| e.to_string())?;
    expansion.repeated_meshes = copies.iter().filter(|&&c| c > 1).count();
    expansion.bytes = written(&out);
    Ok(expansion)
}

impl StreamingBackend for StlWriter {
    fn writes(&self) -> Format {
        Format::Stl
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
        let solids = Solids::of(scene, ms, "STL", diags);
        if diags.has_errors() {
            return Ok(Vec::new());
        }
        let expansion = write_stl(ms, &solids, options, out)
            .map_err(|e| format!("cannot write `{}`: {e}", target.display()))?;
        expansion.warn(ms, "STL", diags);
        Ok(Vec::new())
    }
}
