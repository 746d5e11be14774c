//! Tessellation: every primitive of LANGUAGE.md §12 as a [`Mesh`], shared by
//! the exporter, the linter's deep checks and render verification.
//!
//! Density comes from a [`Tolerance`]: the largest distance allowed between
//! the mesh and the analytic surface (the *chord error*, absolute or relative
//! to the object's size), an angle limit (no two neighbouring facets of a
//! curved surface differ by more), and a triangle cap per object. A request
//! that would exceed the cap is refused before anything is allocated.
//!
//! Meshes are in the primitive's own coordinates (before its transforms).
//! Closed primitives (sphere, box, torus, blob) are watertight and face
//! outward; normals are the analytic ones and uvs follow rayshade's inverse
//! mapping (§17.11), so textures line up.

mod arrangement;
mod blob;
mod flat;
mod heightfield;
pub mod poly;
mod quadric;
mod sphere;

use glam::DVec3;

use super::mesh::{Aabb, Mesh, Provenance};
use crate::scene::transform::{Affine, Xform};
use crate::scene::NodeKind;

pub use blob::blob_field;
pub use flat::triangle_vertices;
pub use poly::{poly_into, triangulate_polygon};
pub use quadric::canonical_frame;

/// The chord error allowed, in the object's units or as a fraction of its
/// size (the largest side of its bounding box).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Chord {
    Absolute(f64),
    Relative(f64),
}

/// How finely to tessellate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    pub chord: Chord,
    /// Largest angle, in degrees, between the normals of neighbouring facets
    /// of a curved surface (and so the largest angular step).
    pub angle_degrees: f64,
    /// Most triangles one object may become.
    pub max_triangles: usize,
}

impl Default for Tolerance {
    /// 0.2 % of the object's size, 15°, a million triangles per object.
    fn default() -> Self {
        Tolerance {
            chord: Chord::Relative(0.002),
            angle_degrees: 15.0,
            max_triangles: crate::limits::MAX_TRIANGLES,
        }
    }
}

impl Tolerance {
    /// Rejects values that cannot work.
    pub fn validate(&self) -> Result<(), String> {
        let c = match self.chord {
            Chord::Absolute(c) | Chord::Relative(c) => c,
        };
        if !(c.is_finite() && c > 0.0) {
            return Err("the tolerance must be a positive number".into());
        }
        if !(self.angle_degrees.is_finite()
            && self.angle_degrees > 0.0
            && self.angle_degrees <= 90.0)
        {
            return Err("the angle limit must be in (0, 90] degrees".into());
        }
        if self.max_triangles == 0 {
            return Err("the triangle cap must be at least 1".into());
        }
        Ok(())
    }

    /// Parses `0.01` (absolute) or `0.5%` (relative).
    pub fn parse_chord(s: &str) -> Option<Chord> {
        let s = s.trim();
        let (rel, num) = match s.strip_suffix('%') {
            Some(n) => (true, n),
            None => (false, s),
        };
        let v: f64 = num.trim().parse().ok()?;
        if !(v.is_finite() && v > 0.0) {
            return None;
        }
        Some(if rel {
            Chord::Relative(v / 100.0)
        } else {
            Chord::Absolute(v)
        })
    }
}

/// What a tessellation needs to know beyond the primitive.
#[derive(Clone, Copy, Debug)]
pub struct Context {
    /// World units per local unit (the largest stretch of the transforms
    /// above the primitive), so an absolute tolerance holds in the world.
    pub scale: f64,
    /// What an infinite plane is cut to.
    pub plane_cut: Option<PlaneCut>,
    /// Provenance given to every triangle.
    pub source: Provenance,
}

/// How an infinite plane becomes a square, in the primitive's own
/// coordinates.
#[derive(Clone, Copy, Debug)]
pub struct PlaneCut {
    /// What the square covers (the scene's bounded geometry, and the eye
    /// with room around it).
    pub bounds: Aabb,
    /// With the eye: the square is a grid around the eye's foot on the
    /// plane, in equal steps of the angle seen from the eye, its uvs the
    /// grid's parameters, so that a texture baked over it has its texels
    /// where the camera sees detail (near the eye) rather than spread
    /// evenly up to the horizon. Without: two triangles.
    pub eye: Option<DVec3>,
}

/// Why a primitive was not tessellated.
#[derive(Clone, Debug, PartialEq)]
pub enum TessError {
    /// The tolerance asks for more triangles than the cap allows.
    TooManyTriangles { needed: u64, cap: usize },
    /// A height field file that cannot be read or has the wrong contents.
    HeightField(String),
    /// Nothing to tessellate (a blob that never reaches its threshold…).
    Empty(String),
}

impl std::fmt::Display for TessError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TessError::TooManyTriangles { needed, cap } => write!(
                f,
                "the tolerance needs {needed} triangles, more than the cap of {cap}"
            ),
            TessError::HeightField(m) => write!(f, "height field: {m}"),
            TessError::Empty(m) => write!(f, "{m}"),
        }
    }
}

/// Something worth telling the user about a tessellation that succeeded.
#[derive(Clone, Debug, PartialEq)]
pub enum TessNote {
    /// A polygon whose edges cross (filled with the non-zero winding rule).
    SelfIntersectingPolygon,
    /// A polygon with repeated or collinear vertices only.
    DegeneratePolygon,
    /// A polygon whose crossings could not be resolved exactly: its
    /// triangles were cut by ear clipping and only approximate it.
    ApproximatePolygon,
    /// Height field samples marked missing (≤ −1000), and the cells left out.
    MissingSamples { samples: usize, cells: usize },
    /// An infinite plane cut to a square of this half-size.
    PlaneCut { half_size: f64 },
}

/// A tessellated primitive.
#[derive(Clone, Debug)]
pub struct Tessellated {
    pub mesh: Mesh,
    /// True for sphere, box, torus and blob: watertight and outward.
    pub closed: bool,
    pub notes: Vec<TessNote>,
}

/// Tessellates one primitive in its own coordinates. Aggregates and
/// instances are not primitives: they give `Empty`.
pub fn tessellate(
    kind: &NodeKind,
    tol: &Tolerance,
    ctx: &Context,
) -> Result<Tessellated, TessError> {
    let mut notes = Vec::new();
    let (mesh, closed) = match kind {
        NodeKind::Sphere { radius, center } => (sphere::sphere(*radius, *center, tol, ctx)?, true),
        NodeKind::Box { corner1, corner2 } => (box_mesh(*corner1, *corner2, ctx), true),
        NodeKind::Torus {
            major,
            minor,
            center,
            axis,
        } => (
            sphere::torus(*major, *minor, *center, *axis, tol, ctx)?,
            true,
        ),
        NodeKind::Blob(b) => (blob::blob(b, tol, ctx)?, true),
        NodeKind::Cylinder { radius, base, top } => (
            quadric::cone(*radius, *base, *radius, *top, tol, ctx)?,
            false,
        ),
        NodeKind::Cone {
            base_radius,
            base,
            top_radius,
            top,
        } => (
            quadric::cone(*base_radius, *base, *top_radius, *top, tol, ctx)?,
            false,
        ),
        NodeKind::Disc {
            radius,
            center,
            normal,
        } => (flat::disc(*radius, *center, *normal, tol, ctx)?, false),
        NodeKind::Plane { point, normal } => {
            let (m, half) = flat::plane(*point, *normal, ctx);
            notes.push(TessNote::PlaneCut { half_size: half });
            (m, false)
        }
        NodeKind::Triangle(t) => (flat::triangle(t, ctx), false),
        NodeKind::Poly(v) => {
            let (m, n) = poly::poly(v, ctx)?;
            notes.extend(n);
            (m, false)
        }
        NodeKind::Heightfield(h) => {
            let field = read_height_field(h)?;
            let (m, note) = heightfield::mesh(&field, tol, ctx)?;
            notes.extend(note);
            (m, false)
        }
        NodeKind::Aggregate(_) | NodeKind::Instance { .. } => {
            return Err(TessError::Empty("not a primitive".into()))
        }
    };
    Ok(Tessellated {
        mesh,
        closed,
        notes,
    })
}

/// The number of triangles [`tessellate`] gives a primitive, without
/// making its mesh: the same segment counts and the same cap (the same
/// `Err` when it would refuse). A polygon is triangulated (its index
/// triangles only), a height field read and a blob's field marched;
/// nothing is allocated per triangle.
pub fn triangle_count(kind: &NodeKind, tol: &Tolerance, ctx: &Context) -> Result<u64, TessError> {
    Ok(match kind {
        NodeKind::Sphere { radius, .. } => sphere::sphere_count(*radius, tol, ctx)?,
        NodeKind::Box { .. } => 12,
        NodeKind::Torus { major, minor, .. } => sphere::torus_count(*major, *minor, tol, ctx)?,
        NodeKind::Blob(b) => blob::blob_count(b, tol, ctx)?,
        NodeKind::Cylinder { radius, base, top } => {
            quadric::cone_count(*radius, *base, *radius, *top, tol, ctx)?
        }
        NodeKind::Cone {
            base_radius,
            base,
            top_radius,
            top,
        } => quadric::cone_count(*base_radius, *base, *top_radius, *top, tol, ctx)?,
        NodeKind::Disc { radius, .. } => flat::disc_segments(*radius, tol, ctx)?,
        NodeKind::Plane { .. } => flat::plane_count(ctx),
        NodeKind::Triangle(_) => 1,
        NodeKind::Poly(v) => poly::triangulate_polygon(v).map_or(0, |t| t.triangles.len() as u64),
        NodeKind::Heightfield(h) => {
            let field = read_height_field(h)?;
            heightfield::count(&field, tol)?
        }
        NodeKind::Aggregate(_) | NodeKind::Instance { .. } => {
            return Err(TessError::Empty("not a primitive".into()))
        }
    })
}

/// The samples of a height field's file, read for [`tessellate`] and
/// [`triangle_count`].
fn read_height_field(
    h: &crate::scene::geometry::Heightfield,
) -> Result<crate::proc::heightfield::HeightField, TessError> {
    let path =
        h.file.resolved.as_ref().ok_or_else(|| {
            TessError::HeightField(format!("file `{}` not found", h.file.written))
        })?;
    crate::proc::heightfield::read(path).map_err(|e| TessError::HeightField(e.to_string()))
}

/// The chord error allowed for an object of the given local size.
pub(crate) fn local_chord(tol: &Tolerance, ctx: &Context, size: f64) -> f64 {
    let e = match tol.chord {
        Chord::Absolute(a) => a / ctx.scale.max(1e-300),
        Chord::Relative(r) => r * size,
    };
    // Never finer than a millionth of the size: beyond that the cap is the
    // only thing that could stop the request anyway.
    e.max(size * 1e-9).max(1e-300)
}

/// The number of segments for a full circle of radius `r` with chord error
/// at most `e` and angular step at most the angle limit.
pub(crate) fn circle_segments(r: f64, e: f64, tol: &Tolerance) -> u64 {
    let by_angle = (360.0 / tol.angle_degrees).ceil();
    let by_chord = if e >= r {
        3.0
    } else {
        // Sagitta r·(1 − cos(θ/2)) ≤ e.
        let half = (1.0 - e / r).acos();
        (std::f64::consts::PI / half.max(1e-9)).ceil()
    };
    // An absurd request is clamped here and refused by the cap.
    by_angle.max(by_chord).clamp(3.0, 1e12) as u64
}

/// Refuses counts above the cap.
pub(crate) fn check_cap(needed: u64, tol: &Tolerance) -> Result<(), TessError> {
    if needed > tol.max_triangles as u64 {
        Err(TessError::TooManyTriangles {
            needed,
            cap: tol.max_triangles,
        })
    } else {
        Ok(())
    }
}

/// An axis-aligned box: 24 vertices (flat normals per face), 12 triangles,
/// uv 0 (rayshade has no mapping for boxes).
fn box_mesh(c1: DVec3, c2: DVec3, ctx: &Context) -> Mesh {
    let lo = c1.min(c2);
    let hi = c1.max(c2);
    let mut m = Mesh::with_source(ctx.source);
    let corner = |i: usize| {
        DVec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    };
    // Each face as four corner indices, counter-clockwise seen from outside.
    let faces: [([usize; 4], DVec3); 6] = [
        ([1, 3, 7, 5], DVec3::X),
        ([0, 4, 6, 2], DVec3::NEG_X),
        ([2, 6, 7, 3], DVec3::Y),
        ([0, 1, 5, 4], DVec3::NEG_Y),
        ([4, 5, 7, 6], DVec3::Z),
        ([0, 2, 3, 1], DVec3::NEG_Z),
    ];
    for (f, n) in faces {
        let v: Vec<u32> = f
            .iter()
            .map(|&i| m.vertex(corner(i), n, glam::DVec2::ZERO))
            .collect();
        m.tri(v[0], v[1], v[2]);
        m.tri(v[0], v[2], v[3]);
    }
    m
}

/// The largest stretch of the linear part of a map (an upper bound of its
/// largest singular value: the Frobenius norm would overestimate by up to
/// √3, the max row norm times √3 too; this uses the exact value of the
/// Gram matrix's largest eigenvalue by power iteration).
pub fn max_stretch(a: &Affine) -> f64 {
    let m = &a.m;
    // Gram = M·Mᵀ for the row-vector map p·M.
    let mut g = [[0.0f64; 3]; 3];
    for (i, gi) in g.iter_mut().enumerate() {
        for (j, gij) in gi.iter_mut().enumerate() {
            *gij = (0..3).map(|k| m[i][k] * m[j][k]).sum();
        }
    }
    // A diagonal Gram matrix (identity, scales, rotations, the common case:
    // every primitive of an imported mesh asks) has its eigenvalues on the
    // diagonal.
    if g[0][1] == 0.0 && g[0][2] == 0.0 && g[1][2] == 0.0 {
        return g[0][0].max(g[1][1]).max(g[2][2]).sqrt().max(1e-300);
    }
    let mut v = DVec3::new(1.0, 0.7, 0.3);
    let mut lambda = 0.0;
    for _ in 0..32 {
        let w = DVec3::new(
            g[0][0] * v.x + g[0][1] * v.y + g[0][2] * v.z,
            g[1][0] * v.x + g[1][1] * v.y + g[1][2] * v.z,
            g[2][0] * v.x + g[2][1] * v.y + g[2][2] * v.z,
        );
        let l = w.length();
        if l == 0.0 || !l.is_finite() {
            break;
        }
        lambda = l;
        v = w / l;
    }
    lambda.sqrt().max(1e-300)
}

/// `Xform` helpers used by tessellators.
pub(crate) fn apply(m: &mut Mesh, x: &Xform) {
    m.transform(&x.fwd, &x.inv);
}
