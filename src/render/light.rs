//! Light sources as the shader evaluates them (EXACT.md §5).

use glam::DVec3;

use super::math::*;
use super::rng::Drand48;

#[derive(Clone, Debug)]
pub enum LightKind {
    Point {
        pos: DVec3,
    },
    /// Unit direction toward the light.
    Directional {
        dir: DVec3,
    },
    Spot {
        pos: DVec3,
        axis: DVec3,
        coef: f64,
        cin: f64,
        cout: f64,
    },
    Extended {
        pos: DVec3,
        radius: f64,
    },
    /// One cell of an area light.
    AreaCell {
        corner: DVec3,
        e1: DVec3,
        e2: DVec3,
    },
}

#[derive(Clone, Debug)]
pub struct Light {
    pub kind: LightKind,
    pub color: Rgb,
    pub noshadow: bool,
}

impl Light {
    /// Direction (unit) and distance from `p`; an area cell draws its six
    /// numbers here (EXACT.md §5.6).
    #[inline]
    pub fn direction(&self, p: DVec3, rng: &mut Drand48) -> (DVec3, f64, DVec3) {
        match &self.kind {
            LightKind::Point { pos }
            | LightKind::Spot { pos, .. }
            | LightKind::Extended { pos, .. } => {
                let mut l = *pos - p;
                let d = normalize(&mut l);
                (l, d, *pos)
            }
            LightKind::Directional { dir } => (*dir, FAR, DVec3::ZERO),
            LightKind::AreaCell { corner, e1, e2 } => {
                let mut q = *corner;
                q.x += rng.next() * e1.x;
                q.y += rng.next() * e1.y;
                q.z += rng.next() * e1.z;
                q.x += rng.next() * e2.x;
                q.y += rng.next() * e2.y;
                q.z += rng.next() * e2.z;
                let mut l = q - p;
                let d = normalize(&mut l);
                (l, d, q)
            }
        }
    }

    /// The spot factor (EXACT.md §5.4); 1 for other kinds.
    pub fn spot_factor(&self, l: DVec3) -> f64 {
        match &self.kind {
            LightKind::Spot {
                axis,
                coef,
                cin,
                cout,
                ..
            } => {
                let ct = -dot(l, *axis);
                if ct <= 0.0 {
                    return 0.0;
                }
                let mut a = ct.powf(*coef);
                if *cin > 0.0 {
                    a *= ramp(*cout, *cin, ct);
                }
                a
            }
            _ => 1.0,
        }
    }
}

fn ramp(l: f64, r: f64, x: f64) -> f64 {
    if x < l {
        0.0
    } else if x > r {
        1.0
    } else if r == l {
        0.0
    } else {
        let t = (x - l) / (r - l);
        (3.0 - 2.0 * t) * t * t
    }
}

/// Builds the evaluation list from the scene's lights: reverse order of
/// definition, area lights expanded into cells (EXACT.md §5.1), the
/// default directional light when there is none.
pub fn build_lights(lights: &[crate::scene::Light]) -> Result<Vec<Light>, String> {
    use crate::scene::LightKind as K;
    let mut out: Vec<Light> = Vec::new();
    for l in lights {
        let color = rgb(l.color);
        let noshadow = l.noshadow;
        match &l.kind {
            K::Point { position } => out.push(Light {
                kind: LightKind::Point { pos: *position },
                color,
                noshadow,
            }),
            K::Directional { direction } => {
                let mut d = *direction;
                if normalize(&mut d) == 0.0 {
                    return Err("directional light with a zero direction".into());
                }
                out.push(Light {
                    kind: LightKind::Directional { dir: d },
                    color,
                    noshadow,
                })
            }
            K::Extended { radius, position } => out.push(Light {
                kind: LightKind::Extended {
                    pos: *position,
                    radius: *radius,
                },
                color,
                noshadow,
            }),
            K::Spot {
                position,
                at,
                coef,
                angles,
            } => {
                let mut a = *at - *position;
                if normalize(&mut a) == 0.0 {
                    return Err("spotlight aimed at its own position".into());
                }
                let (inner, outer) = angles.map(|s| (s.inner, s.outer)).unwrap_or((0.0, 0.0));
                if inner > outer {
                    return Err("spotlight inner angle larger than the outer one".into());
                }
                out.push(Light {
                    kind: LightKind::Spot {
                        pos: *position,
                        axis: a,
                        coef: *coef,
                        cin: ((inner * PI) / 180.0).cos(),
                        cout: ((outer * PI) / 180.0).cos(),
                    },
                    color,
                    noshadow,
                })
            }
            K::Area {
                corner,
                u_end,
                u_samples,
                v_end,
                v_samples,
            } => {
                let (us, vs) = (*u_samples, *v_samples);
                if us < 1 || vs < 1 {
                    return Err("area light with fewer than one sample".into());
                }
                let n = (us * vs) as f64;
                let isub = [color[0] / n, color[1] / n, color[2] / n];
                let mut u = *u_end - *corner;
                let mut v = *v_end - *corner;
                let ulen = normalize(&mut u);
                let vlen = normalize(&mut v);
                if ulen < EPS || vlen < EPS {
                    return Err("degenerate area light".into());
                }
                let e1 = scale(ulen / us as f64, u);
                let e2 = scale(vlen / vs as f64, v);
                let mut row = *corner;
                for _ in 0..vs {
                    let mut c = row;
                    for _ in 0..us {
                        out.push(Light {
                            kind: LightKind::AreaCell { corner: c, e1, e2 },
                            color: isub,
                            noshadow,
                        });
                        c += e1;
                    }
                    row += e2;
                }
            }
        }
    }
    if out.is_empty() {
        out.push(Light {
            kind: LightKind::Directional {
                dir: normalized(DVec3::new(1.0, -1.0, 1.0)),
            },
            color: [1.0; 3],
            noshadow: false,
        });
    }
    // Prepended while parsing: evaluated last-defined first.
    out.reverse();
    Ok(out)
}
