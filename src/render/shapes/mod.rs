//! The primitives, one file each, as the reference intersects them
//! (EXACT.md §7). Each test returns the distance it would accept with its
//! own rule, but accepts a distance *equal* to `tmax` too: the caller
//! resolves exact ties with the rule of EXACT.md §7.1 ([`Prim::strict`])
//! and the reference's test order, so that a different traversal order
//! (the BVH) picks the same object.

pub mod blob;
pub mod boxes;
pub mod canon;
pub mod cone;
pub mod cylinder;
pub mod disc;
pub mod heightfield;
pub mod plane;
pub mod polygon;
pub mod roots;
pub mod sphere;
pub mod torus;
pub mod triangle;

use glam::DVec3;

use super::math::*;

/// Normals at a hit: shading N, geometric G, and whether N is
/// interpolated (Phong triangles only).
#[derive(Clone, Copy, Debug)]
pub struct Geometry {
    pub n: DVec3,
    pub g: DVec3,
    pub smooth: bool,
}

impl Geometry {
    pub fn flat(n: DVec3) -> Geometry {
        Geometry {
            n,
            g: n,
            smooth: false,
        }
    }
}

/// Surface coordinates and derivatives.
#[derive(Clone, Copy, Debug)]
pub struct Uv {
    pub u: f64,
    pub v: f64,
    pub pu: DVec3,
    pub pv: DVec3,
}

impl Uv {
    /// (u, v) with derivatives +x and +y.
    pub fn flat(u: f64, v: f64) -> Uv {
        Uv {
            u,
            v,
            pu: DVec3::X,
            pv: DVec3::Y,
        }
    }
}

/// Per-hit primitive state (triangle weights, height-field triangle
/// normal), which the reference keeps in the shared primitive.
pub type PrimState = [f64; 3];

#[derive(Clone, Debug)]
pub enum Prim {
    Sphere(sphere::Sphere),
    Box(boxes::BoxShape),
    Torus(Box<torus::Torus>),
    Blob(Box<blob::Blob>),
    Cylinder(Box<cylinder::Cylinder>),
    Cone(Box<cone::Cone>),
    Disc(disc::Disc),
    Plane(plane::Plane),
    Triangle(Box<triangle::Triangle>),
    Polygon(Box<polygon::Polygon>),
    Heightfield(Box<heightfield::Heightfield>),
}

impl Prim {
    pub fn name(&self) -> &'static str {
        match self {
            Prim::Sphere(_) => "sphere",
            Prim::Box(_) => "box",
            Prim::Torus(_) => "torus",
            Prim::Blob(_) => "blob",
            Prim::Cylinder(_) => "cylinder",
            Prim::Cone(_) => "cone",
            Prim::Disc(_) => "disc",
            Prim::Plane(_) => "plane",
            Prim::Triangle(_) => "triangle",
            Prim::Polygon(_) => "polygon",
            Prim::Heightfield(_) => "heightfield",
        }
    }

    /// Index for per-kind statistics.
    pub fn kind_index(&self) -> usize {
        match self {
            Prim::Sphere(_) => 0,
            Prim::Box(_) => 1,
            Prim::Torus(_) => 2,
            Prim::Blob(_) => 3,
            Prim::Cylinder(_) => 4,
            Prim::Cone(_) => 5,
            Prim::Disc(_) => 6,
            Prim::Plane(_) => 7,
            Prim::Triangle(_) => 8,
            Prim::Polygon(_) => 9,
            Prim::Heightfield(_) => 10,
        }
    }

    /// Strict acceptance (`t < tmax`): an equal-distance hit tested later
    /// does not replace an earlier one. Discs, polygons and triangles use
    /// `t ≤ tmax` (EXACT.md §7.1).
    pub fn strict(&self) -> bool {
        !matches!(self, Prim::Disc(_) | Prim::Polygon(_) | Prim::Triangle(_))
    }

    /// Kinds the reference bounds-tests before the primitive test
    /// (EXACT.md §4.1 step 1).
    pub fn bound_tested(&self) -> bool {
        !matches!(self, Prim::Box(_) | Prim::Plane(_) | Prim::Disc(_))
    }

    /// The box in the primitive's own frame; `None` when unbounded.
    pub fn bounds(&self) -> Option<Bounds> {
        Some(match self {
            Prim::Sphere(s) => s.bounds(),
            Prim::Box(b) => b.b,
            Prim::Torus(t) => t.bounds(),
            Prim::Blob(b) => b.bounds(),
            Prim::Cylinder(c) => c.bounds(),
            Prim::Cone(c) => c.bounds(),
            Prim::Disc(d) => d.bounds(),
            Prim::Plane(_) => return None,
            Prim::Triangle(t) => t.bounds(),
            Prim::Polygon(p) => p.bounds(),
            Prim::Heightfield(h) => h.bounds(),
        })
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, tmin: f64, tmax: f64, state: &mut PrimState) -> Option<f64> {
        match self {
            Prim::Sphere(s) => s.intersect(ray, tmin, tmax),
            Prim::Box(b) => b.intersect(ray, tmin, tmax),
            Prim::Torus(t) => t.intersect(ray, tmin, tmax),
            Prim::Blob(b) => b.intersect(ray, tmin, tmax),
            Prim::Cylinder(c) => c.intersect(ray, tmin, tmax),
            Prim::Cone(c) => c.intersect(ray, tmin, tmax),
            Prim::Disc(d) => d.intersect(ray, tmin, tmax),
            Prim::Plane(p) => p.intersect(ray, tmin, tmax),
            Prim::Triangle(t) => {
                let (d, b) = t.intersect(ray, tmin, tmax)?;
                *state = b;
                Some(d)
            }
            Prim::Polygon(p) => p.intersect(ray, tmin, tmax),
            Prim::Heightfield(h) => {
                let (d, n) = h.intersect(ray, tmin, tmax)?;
                *state = n;
                Some(d)
            }
        }
    }

    pub fn normal(&self, p: DVec3, state: &PrimState) -> Geometry {
        match self {
            Prim::Sphere(s) => s.normal(p),
            Prim::Box(b) => b.normal(p),
            Prim::Torus(t) => t.normal(p),
            Prim::Blob(b) => b.normal(p),
            Prim::Cylinder(c) => c.normal(p),
            Prim::Cone(c) => c.normal(p),
            Prim::Disc(d) => d.normal(),
            Prim::Plane(pl) => pl.normal(),
            Prim::Triangle(t) => t.normal(state),
            Prim::Polygon(pg) => pg.normal(),
            Prim::Heightfield(_) => heightfield::Heightfield::normal(state),
        }
    }

    /// The CSG entering test (EXACT.md §7.13, §7.2, §7.3), in the
    /// primitive's frame, with the primitive's start distance and hit
    /// distance.
    pub fn entering(&self, ray: &Ray, tmin: f64, t: f64, state: &PrimState) -> bool {
        match self {
            Prim::Sphere(s) => s.entering(ray, tmin),
            Prim::Box(b) => b.entering(ray, tmin),
            _ => {
                let q = at(ray.o, t, ray.d);
                let g = self.normal(q, state).g;
                dot(ray.d, g) < 0.0
            }
        }
    }

    /// (u, v) and derivatives at `p` with the given normal `m`.
    pub fn uv(&self, p: DVec3, m: DVec3, state: &mut PrimState) -> Uv {
        match self {
            Prim::Sphere(s) => s.uv(p),
            Prim::Box(b) => b.uv(),
            Prim::Torus(t) => t.uv(p, m),
            Prim::Blob(b) => b.uv(),
            Prim::Cylinder(c) => c.uv(p),
            Prim::Cone(c) => c.uv(p),
            Prim::Disc(d) => d.uv(p, m),
            Prim::Plane(pl) => pl.uv(p, m),
            Prim::Triangle(t) => t.uv(p, state),
            Prim::Polygon(pg) => pg.uv(p),
            Prim::Heightfield(h) => h.uv(p),
        }
    }
}
