//! The 3D-printing back ends: STL ([`stl`]) and 3MF ([`three_mf`]).
//!
//! A printer needs closed solids, so these formats hold only the closed,
//! outward-facing shells of the mesh scene ([`solids`]): every shell of
//! every mesh is judged on its own (the one edge count of
//! [`Mesh::edge_report`], over positions welded bit for bit, which the
//! tessellators and CSG keep at seams), and an open one (a plane, a lone
//! triangle, an uncapped cylinder) is left out with RS916. A scene with no
//! solid at all is an error (RS917) and nothing is written.
//!
//! Coordinates are the scene's own, +Z up (what slicers expect); `--up`
//! does not apply. Triangles are wound counter-clockwise seen from
//! outside (the facet normal is the winding's), mirrored nodes turned
//! back, and triangles whose corners meet in the written precision are
//! left out.

pub mod stl;
pub mod three_mf;

use std::collections::HashSet;

use glam::DVec3;

use crate::diagnostic::{codes, Diagnostic, Diagnostics, Locator};
use crate::proc::mesh::{Aabb, Mesh};
use crate::proc::scene_mesh::MeshScene;
use crate::scene::transform::Affine;
use crate::scene::{NodeId, Scene};

/// What one scene unit is in a 3MF file (its `unit` attribute).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Unit {
    Micron,
    #[default]
    Millimeter,
    Centimeter,
    Meter,
    Inch,
    Foot,
}

impl Unit {
    /// The name 3MF Core gives it.
    pub fn name(self) -> &'static str {
        match self {
            Unit::Micron => "micron",
            Unit::Millimeter => "millimeter",
            Unit::Centimeter => "centimeter",
            Unit::Meter => "meter",
            Unit::Inch => "inch",
            Unit::Foot => "foot",
        }
    }
}

/// The solids of each shared mesh: `parts[mesh]` lists its top-level
/// solids, each as the triangles to write (none when no shell is closed).
pub struct Solids {
    pub parts: Vec<Vec<Vec<u32>>>,
}

impl Solids {
    /// Judges every shell of every mesh some node uses; reports each open
    /// surface left out once (RS916, at the primitive it comes from), and
    /// RS917 when nothing is left.
    pub fn of(scene: &Scene, ms: &MeshScene, format: &str, diags: &mut Diagnostics) -> Solids {
        let mut used = vec![false; ms.meshes.len()];
        for n in &ms.nodes {
            if let Some(m) = n.mesh {
                used[m as usize] = true;
            }
        }
        let mut reported: HashSet<NodeId> = HashSet::new();
        let parts = ms
            .meshes
            .iter()
            .zip(&used)
            .map(|(shared, &used)| match used {
                true => closed_parts(&shared.mesh, |node, why| {
                    if reported.insert(node) {
                        diags.push(left_out(scene, node, why, format));
                    }
                }),
                false => Vec::new(),
            })
            .collect::<Vec<_>>();
        let solids = Solids { parts };
        if !ms
            .nodes
            .iter()
            .any(|n| !solids.mesh_parts(n.mesh).is_empty())
        {
            diags.push(
                Diagnostic::new(
                    codes::NO_SOLID,
                    format!("the scene has no closed solid to write to {format}: nothing written"),
                )
                .with_help("give the scene a solid (sphere, box, torus, a closed mesh, CSG of them), or convert to .glb or .obj, which keep open surfaces"),
            );
        }
        solids
    }

    /// The solids of a node's mesh (none for a node without one).
    pub fn mesh_parts(&self, mesh: Option<u32>) -> &[Vec<u32>] {
        mesh.map_or(&[], |m| &self.parts[m as usize])
    }
}

/// Why a shell is left out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Why {
    Open,
    InsideOut,
}

/// The solids of `mesh`: each closed shell enclosing a positive volume,
/// with the closed shells of negative volume inside its bounds (cavities,
/// as a CSG difference leaves them). `drop` is told the primitive of each
/// shell left out: open, or inside out with no solid around it.
fn closed_parts(mesh: &Mesh, mut drop: impl FnMut(NodeId, Why)) -> Vec<Vec<u32>> {
    let mut solids: Vec<(Vec<u32>, Aabb)> = Vec::new();
    let mut cavities = Vec::new();
    for (tris, shell) in split_shells(mesh) {
        let origin = primitive_of(mesh, tris[0]);
        if !shell.edge_report().is_watertight() {
            drop(origin, Why::Open);
        } else if shell.signed_volume() > 0.0 {
            solids.push((tris, shell.bounds()));
        } else {
            cavities.push((tris, shell.bounds(), origin));
        }
    }
    for (tris, bounds, origin) in cavities {
        let around = solids
            .iter_mut()
            .filter(|(_, b)| b.contains(&bounds, 0.0))
            .min_by(|a, b| a.1.diagonal().total_cmp(&b.1.diagonal()));
        match around {
            Some((solid, _)) => solid.extend(tris),
            None => drop(origin, Why::InsideOut),
        }
    }
    solids.into_iter().map(|(t, _)| t).collect()
}

/// Each shell of a mesh ([`Mesh::shells`]) as its triangles and a mesh of
/// its own (positions and triangles only), in one pass: a vertex belongs
/// to one shell.
fn split_shells(mesh: &Mesh) -> Vec<(Vec<u32>, Mesh)> {
    let (shell_of, count) = mesh.shells();
    let mut shells: Vec<(Vec<u32>, Mesh)> = vec![(Vec::new(), Mesh::default()); count];
    let mut map = vec![u32::MAX; mesh.positions.len()];
    for (t, (corners, &s)) in mesh.triangles.iter().zip(&shell_of).enumerate() {
        let (tris, shell) = &mut shells[s as usize];
        tris.push(t as u32);
        let corners = corners.map(|v| {
            let v = v as usize;
            if map[v] == u32::MAX {
                map[v] = shell.positions.len() as u32;
                shell.positions.push(mesh.positions[v]);
            }
            map[v]
        });
        shell.triangles.push(corners);
    }
    shells
}

/// The primitive a triangle was made from.
fn primitive_of(mesh: &Mesh, triangle: u32) -> NodeId {
    mesh.sources[mesh.tri_source[triangle as usize] as usize].node
}

/// RS916 for a surface left out.
fn left_out(scene: &Scene, node: NodeId, why: Why, format: &str) -> Diagnostic {
    let kind = scene.node(node).kind.name();
    let message = match why {
        Why::Open => format!(
            "this `{kind}` is an open surface: it bounds no volume, so it is left out of the {format} file"
        ),
        Why::InsideOut => format!(
            "this `{kind}` faces inward: a printer reads it as a hole, so it is left out of the {format} file"
        ),
    };
    let help = match why {
        Why::Open => "to print it, make it a solid: a `box` for a plane, a cylinder or cone closed by `disc` caps facing out",
        Why::InsideOut => "reverse the vertex order of its triangles or polygons",
    };
    let d = Diagnostic::new(codes::OPEN_SURFACE_LEFT_OUT, message).with_help(help);
    Locator::new(&scene.source.map).label(d, scene.node(node).span, None)
}

/// A mesh node's copy of a solid in world coordinates: its triangles as
/// corner positions, wound outward (a mirroring map turned back), those
/// whose corners meet once rounded by `round` left out.
pub fn world_triangles<'a>(
    mesh: &'a Mesh,
    kept: &'a [u32],
    world: &'a Affine,
    round: impl Fn(DVec3) -> DVec3 + 'a,
) -> impl Iterator<Item = [DVec3; 3]> + 'a {
    let flip = world.determinant() < 0.0;
    kept.iter().filter_map(move |&t| {
        let [a, b, c] =
            mesh.triangles[t as usize].map(|i| round(world.point(mesh.positions[i as usize])));
        let corners = if flip { [a, c, b] } else { [a, b, c] };
        (a != b && b != c && a != c).then_some(corners)
    })
}

/// The unit normal of a triangle wound counter-clockwise seen from
/// outside (zero for a sliver with no area).
pub fn facet_normal([a, b, c]: [DVec3; 3]) -> DVec3 {
    (b - a).cross(c - a).normalize_or_zero()
}
