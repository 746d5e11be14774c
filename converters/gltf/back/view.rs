//! What the camera sees, roughly: surface samples of the mesh scene, each
//! weighted by the share of the image it covers (occlusion aside). The
//! lights pass picks point-light intensities from it, and the materials
//! pass the environment that stands for ambient and the fitted colours.
//!
//! The passes take means, so the samples are a fixed budget whatever the
//! scene's size. A triangle that looks small (under [`SAMPLE_STEP`] of the
//! view) is one sample at its centroid; beyond [`TRIANGLE_BUDGET`] of
//! them, they are drawn with a chance in proportion to their share of the
//! image (systematic sampling, each drawn one weighing the same), which
//! takes a second walk over the scene for the total. A triangle that
//! looks larger is always taken, and of its pieces the one that looks
//! largest is split in two, along its longest edge, until every piece
//! looks small or there are [`SAMPLE_BUDGET`] samples. A sample is stored
//! in 32 bytes (f32, its place relative to the eye), and each material's
//! share of the view is summed as the samples are made.

use std::collections::BinaryHeap;

use glam::{DVec3, Vec3};

use crate::proc::scene_mesh::MeshScene;
use crate::scene::transform::Affine;
use crate::scene::Scene;

/// The most samples made.
const SAMPLE_BUDGET: usize = 16_384;

/// About this many samples of small triangles at most, so that the budget
/// has room to split the large ones.
const TRIANGLE_BUDGET: usize = SAMPLE_BUDGET / 2;

/// Pieces are split until they look smaller than this share of the
/// larger half field of view (tangent).
const SAMPLE_STEP: f64 = 1.0 / 24.0;

/// At most this many splits in two of one triangle.
const MAX_DEPTH: u8 = 24;

/// A piece of surface the camera sees, as stored: f32 is plenty for
/// means over thousands of samples.
struct StoredSample {
    /// Its centre relative to the eye.
    p: Vec3,
    /// Unit normal.
    n: Vec3,
    /// Its image-plane area (at distance 1) times the sampling stride.
    weight: f32,
    /// The mesh scene's material.
    material: u32,
}

/// A piece of surface the camera sees, in world coordinates.
#[derive(Clone, Copy, Debug)]
pub(super) struct ViewSample {
    pub p: DVec3,
    /// Unit normal.
    pub n: DVec3,
    /// Its image-plane area (at distance 1) times the sampling stride.
    pub weight: f64,
    /// The mesh scene's material.
    pub material: u32,
}

/// The samples in view, from the camera's eye, and each material's share
/// of the view (the sum of its samples' weights).
pub(super) struct View {
    pub eye: DVec3,
    samples: Vec<StoredSample>,
    /// By the mesh scene's material number.
    material_weight: Vec<f64>,
}

impl View {
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    pub fn samples(&self) -> impl Iterator<Item = ViewSample> + '_ {
        let eye = self.eye;
        self.samples.iter().map(move |s| ViewSample {
            p: eye + s.p.as_dvec3(),
            n: s.n.as_dvec3(),
            weight: s.weight as f64,
            material: s.material,
        })
    }

    /// The summed weight of material `m`'s samples (0 when unseen).
    pub fn material_weight(&self, m: u32) -> f64 {
        self.material_weight.get(m as usize).copied().unwrap_or(0.0)
    }
}

/// The camera's frame: eye, unit forward, right and up, and the tangents
/// of the half fields of view.
struct Frame {
    eye: DVec3,
    f: DVec3,
    r: DVec3,
    u: DVec3,
    th: f64,
    tv: f64,
}

impl Frame {
    /// The image-plane area (at distance 1) of `area` at `p` facing `n`,
    /// when in view: its solid angle A·|cos|/d² over cos³ of its angle
    /// off the axis, which is A·|n·v|/z³ (v: from the eye to `p`, z: its
    /// depth).
    fn image_share(&self, p: DVec3, n: DVec3, area: f64) -> Option<f64> {
        let v = p - self.eye;
        let z = v.dot(self.f);
        if z <= 0.0 || v.dot(self.r).abs() > self.th * z || v.dot(self.u).abs() > self.tv * z {
            return None;
        }
        Some(area * n.dot(v).abs() / (z * z * z))
    }
}

/// The camera's fields of view, in degrees, and the tangents of their
/// halves.
pub(super) struct FieldOfView {
    pub hfov: f64,
    /// The scene's, or the horizontal one at the screen's aspect.
    pub vfov: f64,
    pub th: f64,
    pub tv: f64,
}

/// The scene camera's [`FieldOfView`]; `None` when a half tangent is not
/// a positive number.
pub(super) fn field_of_view(scene: &Scene) -> Option<FieldOfView> {
    let cam = &scene.camera;
    let res = scene.options.screen.value;
    let hfov = cam.fov.value.horizontal;
    let vfov = cam
        .fov
        .value
        .vertical
        .unwrap_or(hfov * res.y as f64 / res.x.max(1) as f64);
    let th = (hfov.to_radians() / 2.0).tan();
    let tv = (vfov.to_radians() / 2.0).tan();
    (th.is_finite() && tv.is_finite() && th > 0.0 && tv > 0.0).then_some(FieldOfView {
        hfov,
        vfov,
        th,
        tv,
    })
}

fn frame(scene: &Scene) -> Option<Frame> {
    let cam = &scene.camera;
    let (eye, look) = (cam.eye.value, cam.look.value);
    let f = (look - eye).normalize_or_zero();
    let r = f.cross(cam.up.value).normalize_or_zero();
    if f == DVec3::ZERO || r == DVec3::ZERO {
        return None;
    }
    let FieldOfView { th, tv, .. } = field_of_view(scene)?;
    Some(Frame {
        eye,
        f,
        r,
        u: r.cross(f),
        th,
        tv,
    })
}

impl Frame {
    /// The corner's right and up coordinates and its depth, from the eye.
    fn project(&self, p: DVec3) -> (f64, f64, f64) {
        let v = p - self.eye;
        (v.dot(self.r), v.dot(self.u), v.dot(self.f))
    }

    /// Whether a triangle is wholly outside one side of the view (the
    /// sides compared at each corner's depth: no divisions).
    fn outside(&self, t: &[DVec3; 3]) -> bool {
        let q = t.map(|p| self.project(p));
        if q.iter().all(|&(_, _, z)| z <= 0.0) {
            return true;
        }
        if q.iter().any(|&(_, _, z)| z <= 0.0) {
            return false;
        }
        q.iter().all(|&(x, _, z)| x > self.th * z)
            || q.iter().all(|&(x, _, z)| x < -self.th * z)
            || q.iter().all(|&(_, y, z)| y > self.tv * z)
            || q.iter().all(|&(_, y, z)| y < -self.tv * z)
    }
}

/// A piece of a large triangle, ordered by how large it looks.
struct Piece {
    corners: [DVec3; 3],
    /// The square of its longest edge over its nearest corner's distance
    /// from the eye.
    looks: f64,
    /// The index of its triangle in [`Sampler::large`].
    triangle: u32,
    depth: u8,
}

impl PartialEq for Piece {
    fn eq(&self, other: &Self) -> bool {
        self.looks.total_cmp(&other.looks).is_eq()
    }
}

impl Eq for Piece {}

impl PartialOrd for Piece {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Piece {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.looks.total_cmp(&other.looks)
    }
}

/// A large triangle's unit normal and material.
struct Large {
    n: DVec3,
    material: u32,
}

/// How the small triangles are drawn: all of them, or with a chance of
/// their image share over `each` (each drawn one then weighs `each`),
/// `carry` the systematic sampling's running sum of chances.
#[derive(Clone, Copy)]
enum Draw {
    All,
    Systematic { each: f64, carry: f64 },
}

/// The samples being made: the small triangles' at once, the large
/// triangles' pieces still looking large in a heap, largest first, and
/// the finished pieces.
struct Sampler {
    cam: Frame,
    /// Pieces looking at most this large (squared, as [`looks`]) are not
    /// split.
    step: f64,
    draw: Draw,
    view: View,
    large: Vec<Large>,
    heap: BinaryHeap<Piece>,
    done: Vec<Piece>,
}

/// The square of how large `t` looks from `eye`: its longest edge over
/// its nearest corner's distance (infinite for a piece touching the eye).
fn looks(t: &[DVec3; 3], eye: DVec3) -> f64 {
    let [a, b, c] = *t;
    let longest = (b - a)
        .length_squared()
        .max((c - b).length_squared())
        .max((a - c).length_squared());
    let near = t
        .iter()
        .map(|&p| (p - eye).length_squared())
        .fold(f64::INFINITY, f64::min);
    longest / near
}

impl Sampler {
    fn push(&mut self, p: DVec3, n: DVec3, weight: f64, material: u32) {
        if let Some(w) = self.view.material_weight.get_mut(material as usize) {
            *w += weight;
        }
        self.view.samples.push(StoredSample {
            p: (p - self.cam.eye).as_vec3(),
            n: n.as_vec3(),
            weight: weight as f32,
            material,
        });
    }

    /// A triangle of the scene (unit normal `n`, `area`): a sample when it
    /// looks small and is drawn, its pieces when it looks large.
    fn add(&mut self, t: [DVec3; 3], n: DVec3, area: f64, material: u32) {
        if looks(&t, self.cam.eye) > self.step {
            let triangle = self.large.len() as u32;
            self.large.push(Large { n, material });
            if !self.file(t, triangle, 0) {
                self.large.pop();
            }
            return;
        }
        // A small triangle is in view where its centroid is.
        let p = (t[0] + t[1] + t[2]) / 3.0;
        let Some(share) = self.cam.image_share(p, n, area) else {
            return;
        };
        let weight = match &mut self.draw {
            Draw::All => Some(share),
            Draw::Systematic { each, .. } if share >= *each => Some(share),
            Draw::Systematic { each, carry } => {
                *carry += share / *each;
                (*carry >= 1.0).then(|| {
                    *carry -= 1.0;
                    *each
                })
            }
        };
        if let Some(w) = weight {
            self.push(p, n, w, material);
        }
    }

    /// The piece of large triangle `triangle` with `corners`, filed as
    /// large or done; dropped (false) when wholly out of view.
    fn file(&mut self, corners: [DVec3; 3], triangle: u32, depth: u8) -> bool {
        if self.cam.outside(&corners) {
            return false;
        }
        let piece = Piece {
            corners,
            looks: looks(&corners, self.cam.eye),
            triangle,
            depth,
        };
        if depth < MAX_DEPTH && piece.looks > self.step {
            self.heap.push(piece);
        } else {
            self.done.push(piece);
        }
        true
    }

    /// Splits the largest-looking piece in two along its longest edge
    /// until none looks large or the budget is reached; then one sample
    /// at each piece's centroid.
    fn split(mut self) -> View {
        while let Some(p) = self.heap.pop() {
            let made = self.view.samples.len() + self.done.len() + self.heap.len();
            if made + 2 > SAMPLE_BUDGET {
                self.done.push(p);
                break;
            }
            let [a, b, c] = p.corners;
            let edges = [(b - a).length(), (c - b).length(), (a - c).length()];
            // Rotated so that the longest edge is the first one, a to b.
            let [a, b, c] = if edges[0] >= edges[1] && edges[0] >= edges[2] {
                [a, b, c]
            } else if edges[1] >= edges[2] {
                [b, c, a]
            } else {
                [c, a, b]
            };
            let mid = (a + b) / 2.0;
            self.file([a, mid, c], p.triangle, p.depth + 1);
            self.file([mid, b, c], p.triangle, p.depth + 1);
        }
        let (done, heap) = (
            std::mem::take(&mut self.done),
            std::mem::take(&mut self.heap),
        );
        for piece in done.iter().chain(heap.iter()) {
            let [a, b, c] = piece.corners;
            let Large { n, material } = self.large[piece.triangle as usize];
            let area = (b - a).cross(c - a).length() / 2.0;
            let p = (a + b + c) / 3.0;
            if let Some(weight) = self.cam.image_share(p, n, area) {
                self.push(p, n, weight, material);
            }
        }
        self.view
    }
}

/// Calls `each` with every triangle of the mesh scene that has an area,
/// in world coordinates: corners, unit normal, area and material.
fn for_each_triangle(ms: &MeshScene, mut each: impl FnMut([DVec3; 3], DVec3, f64, u32)) {
    let mut stack: Vec<(u32, Affine)> = ms.roots.iter().map(|&r| (r, Affine::IDENTITY)).collect();
    while let Some((ni, parent)) = stack.pop() {
        let node = &ms.nodes[ni as usize];
        let world = node.local.then(&parent);
        stack.extend(node.children.iter().map(|&c| (c, world)));
        let Some(mi) = node.mesh else { continue };
        let m = &ms.meshes[mi as usize].mesh;
        for (ti, tri) in m.triangles.iter().enumerate() {
            let t = tri.map(|i| world.point(m.positions[i as usize]));
            let cross = (t[1] - t[0]).cross(t[2] - t[0]);
            let area = cross.length() / 2.0;
            if !(area > 0.0 && area.is_finite()) {
                continue;
            }
            let material = m.sources[m.tri_source[ti] as usize].material;
            each(t, cross / (2.0 * area), area, material);
        }
    }
}

/// The samples in view; none when the camera is degenerate or sees
/// nothing.
pub(super) fn view_samples(scene: &Scene, ms: &MeshScene) -> View {
    let view = View {
        eye: scene.camera.eye.value,
        samples: Vec::new(),
        material_weight: vec![0.0; ms.materials.len()],
    };
    let Some(cam) = frame(scene) else {
        return view;
    };
    let step = (cam.th.max(cam.tv) * SAMPLE_STEP).powi(2);
    let draw = if ms.expanded_triangles() <= TRIANGLE_BUDGET {
        Draw::All
    } else {
        // The image share of the small triangles in view, for their
        // chances.
        let mut total = 0.0;
        for_each_triangle(ms, |t, n, area, _| {
            if looks(&t, cam.eye) <= step {
                let p = (t[0] + t[1] + t[2]) / 3.0;
                total += cam.image_share(p, n, area).unwrap_or(0.0);
            }
        });
        Draw::Systematic {
            each: total / TRIANGLE_BUDGET as f64,
            carry: 0.0,
        }
    };
    let mut sampler = Sampler {
        cam,
        step,
        draw,
        view,
        large: Vec::new(),
        heap: BinaryHeap::new(),
        done: Vec::new(),
    };
    for_each_triangle(ms, |t, n, area, material| sampler.add(t, n, area, material));
    sampler.split()
}

/// The mean of 1/d² from a point light at `pos` over what the camera sees
/// of the surfaces it lights (the side facing both it and the camera),
/// each sample weighted by its image area and its cosine to the light;
/// `None` when the light lights nothing in view.
pub(super) fn mean_inverse_square(view: &View, pos: DVec3) -> Option<f64> {
    let (mut sum, mut total) = (0.0, 0.0);
    for s in view.samples() {
        let l = pos - s.p;
        let d2 = l.length_squared();
        if !(d2 > 0.0 && d2.is_finite()) {
            continue;
        }
        let cos_light = s.n.dot(l) / d2.sqrt();
        let to_eye = s.n.dot(view.eye - s.p);
        if cos_light * to_eye <= 0.0 {
            continue;
        }
        let w = s.weight * cos_light.abs();
        sum += w / d2;
        total += w;
    }
    (total > 0.0 && sum > 0.0).then(|| sum / total)
}

/// Where a light is, for shading the samples.
#[derive(Clone, Copy, Debug)]
pub(super) enum Toward {
    /// Unit direction toward a directional light.
    Direction(DVec3),
    Position(DVec3),
}

/// A light as the export writes it, for the material fit: rayshade's
/// colour (no falloff), and for a point light the d̄² its candela were
/// chosen with (the viewer's irradiance / π is then cos·C·d̄²/d²).
#[derive(Clone, Copy, Debug)]
pub(super) struct Illuminant {
    pub toward: Toward,
    pub color: [f64; 3],
    pub d2: f64,
}

impl Illuminant {
    /// At a sample seen from `eye`: the cosine rayshade shades with and the
    /// factor the viewer's falloff puts on it; `None` when the light is on
    /// the other side of the surface from the eye.
    pub fn at(&self, s: &ViewSample, eye: DVec3) -> Option<(f64, f64)> {
        let (l, falloff) = match self.toward {
            Toward::Direction(d) => (d, 1.0),
            Toward::Position(p) => {
                let v = p - s.p;
                let d2 = v.length_squared();
                if !(d2 > 0.0 && d2.is_finite()) {
                    return None;
                }
                (v / d2.sqrt(), self.d2 / d2)
            }
        };
        let cos = s.n.dot(l);
        (cos * s.n.dot(eye - s.p) > 0.0).then_some((cos.abs(), falloff))
    }
}
