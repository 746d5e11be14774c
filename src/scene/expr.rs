//! Animated numbers: expressions that depend on `time` or `frame`.
//!
//! Everything the reference evaluates at parse time is a plain `f64` in the
//! model. Only the parameters of transforms (of objects and textures) and
//! the values of `define`s may vary with time; those are [`ANum::Anim`]
//! expression trees in the scene's [`ExprArena`], evaluated by
//! [`ExprArena::eval`] with the reference's arithmetic.

use serde::Serialize;

/// Index into an [`ExprArena`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(transparent)]
pub struct ExprId(pub u32);

/// A number that is either a constant or a time-varying expression.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ANum {
    Const(f64),
    Anim(ExprId),
}

impl ANum {
    /// The constant value, if it is one.
    pub fn constant(self) -> Option<f64> {
        match self {
            ANum::Const(v) => Some(v),
            ANum::Anim(_) => None,
        }
    }

    pub fn is_animated(self) -> bool {
        matches!(self, ANum::Anim(_))
    }
}

/// Three animated numbers.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct AVec3(pub [ANum; 3]);

impl AVec3 {
    pub fn constant(self) -> Option<glam::DVec3> {
        Some(glam::DVec3::new(
            self.0[0].constant()?,
            self.0[1].constant()?,
            self.0[2].constant()?,
        ))
    }

    pub fn is_animated(self) -> bool {
        self.0.iter().any(|n| n.is_animated())
    }
}

/// One-argument functions of the expression language.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Func1 {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sqrt,
}

impl Func1 {
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func1::Sin => x.sin(),
            Func1::Cos => x.cos(),
            Func1::Tan => x.tan(),
            Func1::Asin => x.asin(),
            Func1::Acos => x.acos(),
            Func1::Atan => x.atan(),
            Func1::Sqrt => x.sqrt(),
        }
    }
}

/// Binary operators, with the reference's semantics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Op2 {
    Add,
    Sub,
    Mul,
    Div,
    /// Both operands truncated to integers, C remainder (sign of the
    /// dividend). A zero divisor gives NaN here (the reference crashes).
    Rem,
    Pow,
    Hypot,
}

impl Op2 {
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Op2::Add => a + b,
            Op2::Sub => a - b,
            Op2::Mul => a * b,
            Op2::Div => a / b,
            Op2::Rem => c_remainder(a, b),
            Op2::Pow => a.powf(b),
            Op2::Hypot => a.hypot(b),
        }
    }
}

/// `(int)a % (int)b` as C computes it; NaN for a zero divisor or values
/// that do not fit a C `int`.
pub fn c_remainder(a: f64, b: f64) -> f64 {
    let (ta, tb) = (a.trunc(), b.trunc());
    let range = i32::MIN as f64..=i32::MAX as f64;
    if !range.contains(&ta) || !range.contains(&tb) || tb == 0.0 {
        return f64::NAN;
    }
    (ta as i32).wrapping_rem(tb as i32) as f64
}

/// `linear(t0, v0, t1, v1)` at `time`, as the reference computes it.
pub fn linear(time: f64, t0: f64, v0: f64, t1: f64, v1: f64) -> f64 {
    if time < t0 {
        v0
    } else if time > t1 {
        v1
    } else if (t0 - t1).abs() < 1e-5 {
        v0
    } else {
        v0 + (v1 - v0) * (time - t0) / (t1 - t0)
    }
}

/// A node of an animated expression.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AnimExpr {
    Const(f64),
    Time,
    Frame,
    Neg(ExprId),
    Call(Func1, ExprId),
    Binary(Op2, ExprId, ExprId),
    /// `linear(t0, v0, t1, v1)`.
    Linear([ExprId; 4]),
}

/// The arena of animated expressions of a scene. Variables share their
/// trees: a time-varying `define` used twice is one subtree referenced twice.
#[derive(Clone, Debug, Default, Serialize)]
#[serde(transparent)]
pub struct ExprArena {
    pub nodes: Vec<AnimExpr>,
}

impl ExprArena {
    pub fn push(&mut self, e: AnimExpr) -> ExprId {
        self.nodes.push(e);
        ExprId(self.nodes.len() as u32 - 1)
    }

    pub fn get(&self, id: ExprId) -> AnimExpr {
        self.nodes[id.0 as usize]
    }

    /// Evaluates an expression at a time and frame number. Iterative over an
    /// explicit stack, so a deeply nested expression cannot overflow.
    pub fn eval(&self, id: ExprId, time: f64, frame: f64) -> f64 {
        enum Task {
            Visit(ExprId),
            Finish(ExprId),
        }
        let mut tasks = vec![Task::Visit(id)];
        let mut values: Vec<f64> = Vec::new();
        while let Some(task) = tasks.pop() {
            match task {
                Task::Visit(id) => match self.get(id) {
                    AnimExpr::Const(v) => values.push(v),
                    AnimExpr::Time => values.push(time),
                    AnimExpr::Frame => values.push(frame),
                    AnimExpr::Neg(a) | AnimExpr::Call(_, a) => {
                        tasks.push(Task::Finish(id));
                        tasks.push(Task::Visit(a));
                    }
                    AnimExpr::Binary(_, a, b) => {
                        tasks.push(Task::Finish(id));
                        tasks.push(Task::Visit(b));
                        tasks.push(Task::Visit(a));
                    }
                    AnimExpr::Linear(args) => {
                        tasks.push(Task::Finish(id));
                        for a in args.iter().rev() {
                            tasks.push(Task::Visit(*a));
                        }
                    }
                },
                Task::Finish(id) => {
                    let v = match self.get(id) {
                        AnimExpr::Neg(_) => -values.pop().unwrap_or(f64::NAN),
                        AnimExpr::Call(f, _) => f.apply(values.pop().unwrap_or(f64::NAN)),
                        AnimExpr::Binary(op, _, _) => {
                            let b = values.pop().unwrap_or(f64::NAN);
                            let a = values.pop().unwrap_or(f64::NAN);
                            op.apply(a, b)
                        }
                        AnimExpr::Linear(_) => {
                            let n = values.len();
                            if n < 4 {
                                f64::NAN
                            } else {
                                let v = linear(
                                    time,
                                    values[n - 4],
                                    values[n - 3],
                                    values[n - 2],
                                    values[n - 1],
                                );
                                values.truncate(n - 4);
                                v
                            }
                        }
                        AnimExpr::Const(v) => v,
                        AnimExpr::Time => time,
                        AnimExpr::Frame => frame,
                    };
                    values.push(v);
                }
            }
        }
        values.pop().unwrap_or(f64::NAN)
    }

    /// The value of an animated number at a time and frame.
    pub fn value(&self, n: ANum, time: f64, frame: f64) -> f64 {
        match n {
            ANum::Const(v) => v,
            ANum::Anim(id) => self.eval(id, time, frame),
        }
    }

    pub fn vec3(&self, v: AVec3, time: f64, frame: f64) -> glam::DVec3 {
        glam::DVec3::new(
            self.value(v.0[0], time, frame),
            self.value(v.0[1], time, frame),
            self.value(v.0[2], time, frame),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn remainder_follows_c() {
        assert_eq!(c_remainder(7.5, 2.0), 1.0);
        assert_eq!(c_remainder(-7.0, 3.0), -1.0);
        assert!(c_remainder(1.0, 0.0).is_nan());
    }

    #[test]
    fn linear_clamps_and_interpolates() {
        assert_eq!(linear(-1.0, 0.0, 0.0, 30.0, 360.0), 0.0);
        assert_eq!(linear(15.0, 0.0, 0.0, 30.0, 360.0), 180.0);
        assert_eq!(linear(40.0, 0.0, 0.0, 30.0, 360.0), 360.0);
        assert_eq!(linear(5.0, 5.0, 1.0, 5.0, 2.0), 1.0);
    }

    #[test]
    fn eval_tree() {
        let mut a = ExprArena::default();
        let t = a.push(AnimExpr::Time);
        let two = a.push(AnimExpr::Const(2.0));
        let m = a.push(AnimExpr::Binary(Op2::Mul, t, two));
        let n = a.push(AnimExpr::Neg(m));
        assert_eq!(a.eval(n, 3.0, 0.0), -6.0);
    }
}
