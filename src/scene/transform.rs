//! Transforms: elementary steps as written, and the reference's exact
//! row-vector arithmetic to compose them (EXACT.md §0.5).

use glam::DVec3;
use serde::Serialize;

use super::expr::{ANum, AVec3, ExprArena};
use crate::span::Span;

/// The reference's ε.
pub const EPSILON: f64 = 1e-5;

/// One elementary transform step.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "type")]
pub enum TransformOp {
    Translate {
        by: AVec3,
    },
    Scale {
        by: AVec3,
    },
    /// Right-handed rotation by `degrees` about `axis` through the origin.
    Rotate {
        axis: AVec3,
        degrees: ANum,
    },
    /// `transform a b c d e f g h i [tx ty tz]`: `rows[0]` is the image of
    /// the x axis (row-vector convention), `translate` is added after.
    Matrix {
        rows: Box<[AVec3; 3]>,
        translate: AVec3,
    },
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Transform {
    #[serde(flatten)]
    pub op: TransformOp,
    pub span: Span,
}

impl Transform {
    pub fn is_animated(&self) -> bool {
        match &self.op {
            TransformOp::Translate { by } | TransformOp::Scale { by } => by.is_animated(),
            TransformOp::Rotate { axis, degrees } => axis.is_animated() || degrees.is_animated(),
            TransformOp::Matrix { rows, translate } => {
                rows.iter().any(|r| r.is_animated()) || translate.is_animated()
            }
        }
    }
}

/// An affine map in the row-vector convention: `p' = p·M + t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affine {
    /// `m[row][col]`.
    pub m: [[f64; 3]; 3],
    pub t: [f64; 3],
}

impl Affine {
    pub const IDENTITY: Affine = Affine {
        m: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        t: [0.0, 0.0, 0.0],
    };

    pub fn point(&self, p: DVec3) -> DVec3 {
        let m = &self.m;
        DVec3::new(
            p.x * m[0][0] + p.y * m[1][0] + p.z * m[2][0] + self.t[0],
            p.x * m[0][1] + p.y * m[1][1] + p.z * m[2][1] + self.t[1],
            p.x * m[0][2] + p.y * m[1][2] + p.z * m[2][2] + self.t[2],
        )
    }

    pub fn vector(&self, v: DVec3) -> DVec3 {
        let m = &self.m;
        DVec3::new(
            v.x * m[0][0] + v.y * m[1][0] + v.z * m[2][0],
            v.x * m[0][1] + v.y * m[1][1] + v.z * m[2][1],
            v.x * m[0][2] + v.y * m[1][2] + v.z * m[2][2],
        )
    }

    /// "Apply `self`, then `next`" (the reference's matrix product).
    pub fn then(&self, next: &Affine) -> Affine {
        let (x, y) = (&self.m, &next.m);
        let mut r = [[0.0; 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                *cell = x[i][0] * y[0][j] + x[i][1] * y[1][j] + x[i][2] * y[2][j];
            }
        }
        let mut t = [0.0; 3];
        for (j, tj) in t.iter_mut().enumerate() {
            *tj = self.t[0] * y[0][j] + self.t[1] * y[1][j] + self.t[2] * y[2][j] + next.t[j];
        }
        Affine { m: r, t }
    }

    /// The determinant of the 3 × 3 part, computed as the reference does.
    pub fn determinant(&self) -> f64 {
        let m = &self.m;
        let c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
        let c10 = m[1][0] * m[2][2] - m[1][2] * m[2][0];
        let c20 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
        m[0][0] * c00 - m[0][1] * c10 + m[0][2] * c20
    }

    /// The inverse by cofactors, exactly as the reference computes it;
    /// `None` if singular (`|det| < ε²`).
    pub fn inverse(&self) -> Option<Affine> {
        let m = &self.m;
        let c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
        let c10 = m[1][0] * m[2][2] - m[1][2] * m[2][0];
        let c20 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
        let c01 = m[0][1] * m[2][2] - m[0][2] * m[2][1];
        let c11 = m[0][0] * m[2][2] - m[0][2] * m[2][0];
        let c21 = m[0][0] * m[2][1] - m[0][1] * m[2][0];
        let c02 = m[0][1] * m[1][2] - m[0][2] * m[1][1];
        let c12 = m[0][0] * m[1][2] - m[0][2] * m[1][0];
        let c22 = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let d = m[0][0] * c00 - m[0][1] * c10 + m[0][2] * c20;
        if d.abs() < EPSILON * EPSILON {
            return None;
        }
        let r = [
            [c00 / d, c01 / -d, c02 / d],
            [c10 / -d, c11 / d, c12 / -d],
            [c20 / d, c21 / -d, c22 / d],
        ];
        let t = self.t;
        let rt = [
            -(r[0][0] * t[0] + r[1][0] * t[1] + r[2][0] * t[2]),
            -(r[0][1] * t[0] + r[1][1] * t[1] + r[2][1] * t[2]),
            -(r[0][2] * t[0] + r[1][2] * t[1] + r[2][2] * t[2]),
        ];
        Some(Affine { m: r, t: rt })
    }
}

/// A forward map with the inverse the reference keeps beside it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Xform {
    pub fwd: Affine,
    pub inv: Affine,
}

/// Why an elementary transform cannot be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum XformError {
    /// A scale component with |s| < ε.
    ZeroScale,
    /// A `transform` matrix with |det| < ε².
    Singular,
}

impl Xform {
    pub const IDENTITY: Xform = Xform {
        fwd: Affine::IDENTITY,
        inv: Affine::IDENTITY,
    };

    pub fn translate(v: DVec3) -> Xform {
        Xform {
            fwd: Affine {
                t: [v.x, v.y, v.z],
                ..Affine::IDENTITY
            },
            inv: Affine {
                t: [-v.x, -v.y, -v.z],
                ..Affine::IDENTITY
            },
        }
    }

    pub fn scale(v: DVec3) -> Result<Xform, XformError> {
        if v.x.abs() < EPSILON || v.y.abs() < EPSILON || v.z.abs() < EPSILON {
            return Err(XformError::ZeroScale);
        }
        let diag = |a: f64, b: f64, c: f64| Affine {
            m: [[a, 0.0, 0.0], [0.0, b, 0.0], [0.0, 0.0, c]],
            t: [0.0; 3],
        };
        Ok(Xform {
            fwd: diag(v.x, v.y, v.z),
            inv: diag(1.0 / v.x, 1.0 / v.y, 1.0 / v.z),
        })
    }

    /// The rotation matrix of EXACT.md §0.5 for a unit axis and an angle in
    /// radians.
    pub fn rotation_matrix(n: DVec3, radians: f64) -> Affine {
        let (s, c) = (radians.sin(), radians.cos());
        let (n1, n2, n3) = (n.x, n.y, n.z);
        Affine {
            m: [
                [
                    n1 * n1 + (1.0 - n1 * n1) * c,
                    n1 * n2 * (1.0 - c) + n3 * s,
                    n1 * n3 * (1.0 - c) - n2 * s,
                ],
                [
                    n1 * n2 * (1.0 - c) - n3 * s,
                    n2 * n2 + (1.0 - n2 * n2) * c,
                    n2 * n3 * (1.0 - c) + n1 * s,
                ],
                [
                    n1 * n3 * (1.0 - c) + n2 * s,
                    n2 * n3 * (1.0 - c) - n1 * s,
                    n3 * n3 + (1.0 - n3 * n3) * c,
                ],
            ],
            t: [0.0; 3],
        }
    }

    /// `rotate ax ay az degrees`. The axis is normalized the reference's way
    /// (a near-zero axis is used as is).
    pub fn rotate(axis: DVec3, degrees: f64) -> Result<Xform, XformError> {
        let n = normalize_like_reference(axis).0;
        let radians = (degrees * std::f64::consts::PI) / 180.0;
        let fwd = Xform::rotation_matrix(n, radians);
        let inv = fwd.inverse().ok_or(XformError::Singular)?;
        Ok(Xform { fwd, inv })
    }

    pub fn matrix(rows: [DVec3; 3], translate: DVec3) -> Result<Xform, XformError> {
        let fwd = Affine {
            m: [rows[0].to_array(), rows[1].to_array(), rows[2].to_array()],
            t: translate.to_array(),
        };
        let inv = fwd.inverse().ok_or(XformError::Singular)?;
        Ok(Xform { fwd, inv })
    }

    /// "`self` first, then `next`": forward `self.fwd × next.fwd`, inverse
    /// `next.inv × self.inv` (not re-inverted).
    pub fn then(&self, next: &Xform) -> Xform {
        Xform {
            fwd: self.fwd.then(&next.fwd),
            inv: next.inv.then(&self.inv),
        }
    }

    /// Builds one elementary step at a time and frame.
    pub fn from_op(
        op: &TransformOp,
        exprs: &ExprArena,
        time: f64,
        frame: f64,
    ) -> Result<Xform, XformError> {
        match op {
            TransformOp::Translate { by } => Ok(Xform::translate(exprs.vec3(*by, time, frame))),
            TransformOp::Scale { by } => Xform::scale(exprs.vec3(*by, time, frame)),
            TransformOp::Rotate { axis, degrees } => Xform::rotate(
                exprs.vec3(*axis, time, frame),
                exprs.value(*degrees, time, frame),
            ),
            TransformOp::Matrix { rows, translate } => Xform::matrix(
                [
                    exprs.vec3(rows[0], time, frame),
                    exprs.vec3(rows[1], time, frame),
                    exprs.vec3(rows[2], time, frame),
                ],
                exprs.vec3(*translate, time, frame),
            ),
        }
    }

    /// Composes a list in written order (the first acts first).
    pub fn compose(
        steps: &[Transform],
        exprs: &ExprArena,
        time: f64,
        frame: f64,
    ) -> Result<Xform, XformError> {
        let mut total = Xform::IDENTITY;
        for (i, step) in steps.iter().enumerate() {
            let x = Xform::from_op(&step.op, exprs, time, frame)?;
            total = if i == 0 { x } else { total.then(&x) };
        }
        Ok(total)
    }
}

/// The reference's `normalize`: divides by the length unless it is below ε,
/// in which case the vector is left unchanged and the length returned is 0.
pub fn normalize_like_reference(v: DVec3) -> (DVec3, f64) {
    let d = (v.x * v.x + v.y * v.y + v.z * v.z).sqrt();
    if d.abs() < EPSILON {
        (v, 0.0)
    } else {
        (DVec3::new(v.x / d, v.y / d, v.z / d), d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-12
    }

    #[test]
    fn rotations_follow_the_right_hand_rule() {
        let r = Xform::rotate(DVec3::Z, 90.0).unwrap();
        assert!(close(r.fwd.point(DVec3::X), DVec3::Y));
        let r = Xform::rotate(DVec3::Y, 90.0).unwrap();
        assert!(close(r.fwd.point(DVec3::X), -DVec3::Z));
    }

    #[test]
    fn matrix_rows_are_axis_images() {
        let x = Xform::matrix(
            [
                DVec3::new(0.0, 1.0, 0.0),
                DVec3::new(-1.0, 0.0, 0.0),
                DVec3::Z,
            ],
            DVec3::new(1.0, 2.0, 3.0),
        )
        .unwrap();
        assert!(close(x.fwd.point(DVec3::X), DVec3::new(1.0, 3.0, 3.0)));
        assert!(close(
            x.inv.point(x.fwd.point(DVec3::new(0.3, 0.7, 1.1))),
            DVec3::new(0.3, 0.7, 1.1)
        ));
    }

    #[test]
    fn composition_applies_in_written_order() {
        let s = Xform::scale(DVec3::splat(2.0)).unwrap();
        let t = Xform::translate(DVec3::X);
        let st = s.then(&t);
        assert!(close(st.fwd.point(DVec3::X), DVec3::new(3.0, 0.0, 0.0)));
        assert!(close(st.inv.point(DVec3::new(3.0, 0.0, 0.0)), DVec3::X));
    }

    #[test]
    fn singular_and_zero_scale_are_rejected() {
        assert_eq!(
            Xform::scale(DVec3::new(1.0, 0.0, 1.0)),
            Err(XformError::ZeroScale)
        );
        assert_eq!(
            Xform::matrix([DVec3::X, DVec3::X, DVec3::Z], DVec3::ZERO),
            Err(XformError::Singular)
        );
    }
}
