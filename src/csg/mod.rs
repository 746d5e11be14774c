//! Constructive solid geometry on tessellated operands.
//!
//! Booleans run in a [`CsgKernel`]; the default one is the C++ Manifold
//! library ([`manifold::ManifoldKernel`], feature `csg`), the only `unsafe`
//! code of the project, kept behind this trait so that a pure-Rust port
//! could replace it.
//!
//! Manifold accepts some meshes our semantics must reject: an entire
//! inside-out solid (volume −1 for a unit cube) and several overlapping
//! shells in one mesh. [`check_operand`] adds those checks (signed volume,
//! shell count) to Manifold's own status.

#[cfg(feature = "csg")]
pub mod manifold;

pub mod deep;

use crate::proc::mesh::{EdgeReport, Mesh, Provenance};

/// What a kernel says about a mesh it was given (Manifold's `Error` enum).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    NoError,
    NonFiniteVertex,
    NotManifold,
    VertexOutOfBounds,
    ResultTooLarge,
    Other(i32),
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::NoError => "NoError",
            Status::NonFiniteVertex => "NonFiniteVertex",
            Status::NotManifold => "NotManifold",
            Status::VertexOutOfBounds => "VertexOutOfBounds",
            Status::ResultTooLarge => "ResultTooLarge",
            Status::Other(_) => "Other",
        }
    }
}

/// The three CSG operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoolOp {
    Union,
    Intersect,
    Difference,
}

/// A boolean engine on closed triangle meshes.
pub trait CsgKernel {
    type Solid;
    /// A human name with version, for diagnostics.
    fn name(&self) -> &'static str;
    /// Builds a solid; its validity is [`CsgKernel::status`].
    fn solid(&self, mesh: &Mesh) -> Self::Solid;
    fn status(&self, s: &Self::Solid) -> Status;
    fn volume(&self, s: &Self::Solid) -> f64;
    fn genus(&self, s: &Self::Solid) -> i32;
    fn boolean(&self, a: &Self::Solid, b: &Self::Solid, op: BoolOp) -> Self::Solid;
    /// The solid's triangles; `sources` is the table the input meshes'
    /// `tri_source` indexed (see [`unify_sources`]).
    fn to_mesh(&self, s: &Self::Solid, sources: &[Provenance]) -> Mesh;
}

/// Why an operand cannot take part in a boolean.
#[derive(Clone, Debug, PartialEq)]
pub enum Rejection {
    /// The kernel's own verdict.
    Kernel(Status),
    /// Accepted by the kernel, but its volume is negative: the whole solid
    /// faces inward.
    InsideOut { volume: f64 },
    /// Nothing to work with.
    Empty,
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Rejection::Kernel(s) => write!(f, "Manifold status {}", s.as_str()),
            Rejection::InsideOut { volume } => {
                write!(f, "inside out (signed volume {volume:.6})")
            }
            Rejection::Empty => write!(f, "no triangles"),
        }
    }
}

/// Everything known about one operand.
#[derive(Clone, Debug, PartialEq)]
pub struct OperandReport {
    pub status: Status,
    /// Signed volume of our own mesh (positive = outward).
    pub signed_volume: f64,
    /// The kernel's volume (0 when it rejected the mesh).
    pub kernel_volume: f64,
    pub genus: i32,
    /// Connected pieces of the mesh.
    pub shells: usize,
    pub edges: EdgeReport,
    pub triangles: usize,
    pub rejection: Option<Rejection>,
}

/// Checks an operand mesh and builds its solid when it is usable.
pub fn check_operand<K: CsgKernel>(k: &K, mesh: &Mesh) -> (Option<K::Solid>, OperandReport) {
    let edges = mesh.edge_report();
    let shells = mesh.shells().1;
    let signed_volume = mesh.signed_volume();
    let mut report = OperandReport {
        status: Status::NoError,
        signed_volume,
        kernel_volume: 0.0,
        genus: 0,
        shells,
        edges,
        triangles: mesh.triangle_count(),
        rejection: None,
    };
    if mesh.is_empty() {
        report.rejection = Some(Rejection::Empty);
        return (None, report);
    }
    let solid = k.solid(mesh);
    report.status = k.status(&solid);
    if report.status != Status::NoError {
        report.rejection = Some(Rejection::Kernel(report.status));
        return (None, report);
    }
    report.kernel_volume = k.volume(&solid);
    report.genus = k.genus(&solid);
    if report.kernel_volume < 0.0 || signed_volume < 0.0 {
        report.rejection = Some(Rejection::InsideOut {
            volume: signed_volume.min(report.kernel_volume),
        });
        return (None, report);
    }
    (Some(solid), report)
}

/// The weld tolerance for operands, relative to the operand's size: far
/// above the rounding of seams computed along two paths (1e-16 of the
/// size), far below any feature a tessellation makes (the finest, a blob
/// at its finest grid, keeps vertices 1e-9 of its size apart).
pub const WELD_RELATIVE: f64 = 1e-10;

/// Welds an operand before the kernel sees it: vertices within
/// [`WELD_RELATIVE`] of the operand's size (and at least a few rounding
/// steps of its coordinates) become one, and the triangles that collapse
/// are dropped. Pieces of a `list` meet at rims that their primitives
/// compute in different frames (a cylinder under a cone), so their seams
/// are equal only to rounding; Manifold, which joins bit-identical
/// positions only, would see open edges. Returns how many vertices moved.
pub fn weld_operand(mesh: &mut Mesh) -> usize {
    let b = mesh.bounds();
    if b.is_empty() {
        return 0;
    }
    let magnitude = b.min.abs().max(b.max.abs()).max_element();
    let tol = (b.size().max_element() * WELD_RELATIVE).max(magnitude * 8.0 * f64::EPSILON);
    let moved = mesh.snap_close_vertices(tol);
    if moved > 0 {
        mesh.drop_degenerate_triangles();
    }
    moved
}

/// Gives several meshes one shared source table (so provenance tags mean
/// the same in all of them); returns the table.
pub fn unify_sources(meshes: &mut [&mut Mesh]) -> Vec<Provenance> {
    let mut table: Vec<Provenance> = Vec::new();
    for m in meshes.iter_mut() {
        let map: Vec<u32> = m
            .sources
            .iter()
            .map(|s| match table.iter().position(|x| x == s) {
                Some(i) => i as u32,
                None => {
                    table.push(*s);
                    (table.len() - 1) as u32
                }
            })
            .collect();
        for t in &mut m.tri_source {
            *t = map[*t as usize];
        }
    }
    for m in meshes.iter_mut() {
        m.sources = table.clone();
    }
    table
}

/// The result of one boolean on two operand meshes.
pub struct BooleanOutcome {
    /// `None` when an operand was rejected.
    pub mesh: Option<Mesh>,
    pub operands: [OperandReport; 2],
    /// Result volume by the kernel.
    pub volume: f64,
    pub genus: i32,
}

/// Evaluates `a op b`, the operands welded first ([`weld_operand`]).
pub fn boolean<K: CsgKernel>(k: &K, a: &mut Mesh, b: &mut Mesh, op: BoolOp) -> BooleanOutcome {
    weld_operand(a);
    weld_operand(b);
    let table = unify_sources(&mut [a, b]);
    let (sa, ra) = check_operand(k, a);
    let (sb, rb) = check_operand(k, b);
    match (sa, sb) {
        (Some(sa), Some(sb)) => {
            let r = k.boolean(&sa, &sb, op);
            let mesh = k.to_mesh(&r, &table);
            BooleanOutcome {
                volume: k.volume(&r),
                genus: k.genus(&r),
                mesh: Some(mesh),
                operands: [ra, rb],
            }
        }
        _ => BooleanOutcome {
            mesh: None,
            operands: [ra, rb],
            volume: 0.0,
            genus: 0,
        },
    }
}

/// The kernel type of builds without one: it has no values, so code
/// generic over kernels can be called with `None`.
pub enum NoKernel {}

impl CsgKernel for NoKernel {
    type Solid = ();
    fn name(&self) -> &'static str {
        match *self {}
    }
    fn solid(&self, _: &Mesh) {
        match *self {}
    }
    fn status(&self, _: &()) -> Status {
        match *self {}
    }
    fn volume(&self, _: &()) -> f64 {
        match *self {}
    }
    fn genus(&self, _: &()) -> i32 {
        match *self {}
    }
    fn boolean(&self, _: &(), _: &(), _: BoolOp) {
        match *self {}
    }
    fn to_mesh(&self, _: &(), _: &[Provenance]) -> Mesh {
        match *self {}
    }
}
