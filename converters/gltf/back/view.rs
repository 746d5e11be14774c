//! What the camera sees, roughly: surface samples of the mesh scene in
//! world coordinates, each weighted by the share of the image it covers
//! (occlusion aside). The lights pass picks point-light intensities from
//! it, and the materials pass the environment that stands for ambient.

use glam::DVec3;

use crate::proc::scene_mesh::MeshScene;
use crate::scene::transform::Affine;
use crate::scene::Scene;

/// At most this many triangles are sampled (every k-th one beyond it).
const SAMPLE_BUDGET: usize = 200_000;

/// A piece of surface the camera sees.
pub(super) struct ViewSample {
    pub p: DVec3,
    /// Unit normal.
    pub n: DVec3,
    /// Its image-plane area (at distance 1) times the sampling stride.
    pub weight: f64,
    /// The mesh scene's material.
    pub material: u32,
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
    /// off the axis.
    fn image_share(&self, p: DVec3, n: DVec3, area: f64) -> Option<f64> {
        let v = p - self.eye;
        let z = v.dot(self.f);
        if z <= 0.0 {
            return None;
        }
        let (x, y) = (v.dot(self.r) / z, v.dot(self.u) / z);
        if x.abs() > self.th || y.abs() > self.tv {
            return None;
        }
        let dist = v.length();
        let cos_view = n.dot(v).abs() / dist;
        let off_axis = z / dist;
        Some(area * cos_view / (dist * dist) / off_axis.powi(3))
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

/// Sub-triangles are split until they look smaller than this share of the
/// larger half field of view (tangent).
const SAMPLE_STEP: f64 = 1.0 / 24.0;

/// At most this many splits in four of one triangle.
const MAX_SPLITS: u32 = 12;

impl Frame {
    /// The corner's (x, y) on the image plane at distance 1 and its depth.
    fn project(&self, p: DVec3) -> (f64, f64, f64) {
        let v = p - self.eye;
        let z = v.dot(self.f);
        (v.dot(self.r) / z, v.dot(self.u) / z, z)
    }

    /// Whether a triangle is wholly outside one side of the view.
    fn outside(&self, t: &[DVec3; 3]) -> bool {
        let q = t.map(|p| self.project(p));
        if q.iter().all(|&(_, _, z)| z <= 0.0) {
            return true;
        }
        if q.iter().any(|&(_, _, z)| z <= 0.0) {
            return false;
        }
        q.iter().all(|&(x, _, _)| x > self.th)
            || q.iter().all(|&(x, _, _)| x < -self.th)
            || q.iter().all(|&(_, y, _)| y > self.tv)
            || q.iter().all(|&(_, y, _)| y < -self.tv)
    }

    /// Samples triangle `t` (normal `n`, its area counted `stride` times):
    /// split in four until each piece looks small, pieces out of view
    /// dropped, one sample at each piece's centroid.
    fn sample(
        &self,
        t: [DVec3; 3],
        n: DVec3,
        stride: f64,
        material: u32,
        out: &mut Vec<ViewSample>,
    ) {
        let mut stack = vec![(t, 0u32)];
        let step = self.th.max(self.tv) * SAMPLE_STEP;
        while let Some((t @ [a, b, c], depth)) = stack.pop() {
            if self.outside(&t) {
                continue;
            }
            let longest = (b - a).length().max((c - b).length()).max((a - c).length());
            let near = t
                .iter()
                .map(|&p| (p - self.eye).length())
                .fold(f64::INFINITY, f64::min);
            if depth < MAX_SPLITS && longest > step * near {
                let (ab, bc, ca) = ((a + b) / 2.0, (b + c) / 2.0, (c + a) / 2.0);
                stack.extend([([a, ab, ca], depth + 1), ([ab, b, bc], depth + 1)]);
                stack.extend([([ca, bc, c], depth + 1), ([ab, bc, ca], depth + 1)]);
                continue;
            }
            let area = (b - a).cross(c - a).length() / 2.0 * stride;
            let p = (a + b + c) / 3.0;
            if let Some(weight) = self.image_share(p, n, area) {
                out.push(ViewSample {
                    p,
                    n,
                    weight,
                    material,
                });
            }
        }
    }
}

/// The samples in view; empty when the camera is degenerate or sees
/// nothing.
pub(super) fn view_samples(scene: &Scene, ms: &MeshScene) -> Vec<ViewSample> {
    let Some(cam) = frame(scene) else {
        return Vec::new();
    };
    let stride = ms.expanded_triangles().div_ceil(SAMPLE_BUDGET).max(1);
    let mut out = Vec::new();
    let mut stack: Vec<(u32, Affine)> = ms.roots.iter().map(|&r| (r, Affine::IDENTITY)).collect();
    let mut phase = 0usize;
    while let Some((ni, parent)) = stack.pop() {
        let node = &ms.nodes[ni as usize];
        let world = node.local.then(&parent);
        stack.extend(node.children.iter().map(|&c| (c, world)));
        let Some(mi) = node.mesh else { continue };
        let m = &ms.meshes[mi as usize].mesh;
        // A phase that moves from node to node, so that a stride does not
        // pick the same triangle of every instance.
        phase = (phase + 1) % stride;
        for ti in (phase..m.triangles.len()).step_by(stride) {
            let t = m.triangles[ti].map(|i| world.point(m.positions[i as usize]));
            let cross = (t[1] - t[0]).cross(t[2] - t[0]);
            let area = cross.length() / 2.0;
            if !(area > 0.0 && area.is_finite()) {
                continue;
            }
            let material = m.sources[m.tri_source[ti] as usize].material;
            cam.sample(t, cross / (2.0 * area), stride as f64, material, &mut out);
        }
    }
    out
}

/// The mean of 1/d² from a point light at `pos` over what the camera sees
/// of the surfaces it lights (the side facing both it and the camera),
/// each sample weighted by its image area and its cosine to the light;
/// `None` when the light lights nothing in view.
pub(super) fn mean_inverse_square(samples: &[ViewSample], pos: DVec3, eye: DVec3) -> Option<f64> {
    let (mut sum, mut total) = (0.0, 0.0);
    for s in samples {
        let l = pos - s.p;
        let d2 = l.length_squared();
        if !(d2 > 0.0 && d2.is_finite()) {
            continue;
        }
        let cos_light = s.n.dot(l) / d2.sqrt();
        let to_eye = s.n.dot(eye - s.p);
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
