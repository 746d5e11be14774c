//! Numbers: evaluating expressions with the reference's arithmetic
//! (LANGUAGE.md §4), `define` and `print`.
//!
//! Every number position is evaluated as soon as its item arrives. Constant
//! subtrees are folded with double arithmetic; a value that depends on
//! `time`, `frame` or `linear` becomes an [`AnimExpr`] tree in the scene's
//! expression arena and is accepted only where the reference accepts an
//! animated number (transform parameters and `define` values). The
//! evaluator is iterative, so a deeply nested expression cannot overflow
//! the stack.

use glam::DVec3;

use super::names::{
    suggest, suggest_name, Predefined, VarEntry, VarValue, PREDEFINED_FUNCTIONS, PREDEFINED_VALUES,
};
use super::Lowerer;
use crate::diagnostic::{codes, Severity};
use crate::scene::expr::{AnimExpr, Op2};
use crate::scene::{ANum, AVec3, Color, ExprId, Variable};
use crate::span::Span;
use crate::syntax::ast::{BinaryOp, Expr, ExprKind, Name, UnaryOp, Vec3};

/// The value of an expression while it is evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Val {
    Const(f64),
    /// Time-varying; the span is where the dependence on time comes from
    /// (`time`, `frame`, a `linear(…)` call or a time-varying variable).
    Anim(ExprId, Span),
    /// Could not be computed; the reason was already reported.
    Poison,
}

enum Task<'e> {
    Eval(&'e Expr),
    Apply(&'e Expr),
}

/// Formats a number like C's `%f`.
pub(super) fn c_f(v: f64) -> String {
    format!("{v:.6}")
}

/// Formats a number for messages (shortest form that reads back).
pub(super) fn show(v: f64) -> String {
    // `Display` writes every digit: `(1e308*10)` made a 339-character
    // message. Very large and very small magnitudes use the exponent form.
    if v != 0.0 && v.is_finite() && !(1e-5..1e16).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl Lowerer {
    /// Evaluates an expression.
    pub(super) fn eval(&mut self, e: &Expr) -> Val {
        // Fast paths for what nearly every number is: a plain or signed
        // number token. They avoid the task stack entirely.
        match &e.kind {
            ExprKind::Number(v) => return literal(*v),
            ExprKind::Unary { op, operand } => {
                if let ExprKind::Number(v) = operand.kind {
                    return match literal(v) {
                        Val::Const(v) if *op == UnaryOp::Neg => Val::Const(-v),
                        other => other,
                    };
                }
            }
            _ => {}
        }
        let mut tasks = vec![Task::Eval(e)];
        let mut values: Vec<Val> = Vec::new();
        while let Some(task) = tasks.pop() {
            match task {
                Task::Eval(e) => match &e.kind {
                    ExprKind::Number(v) => values.push(literal(*v)),
                    ExprKind::Error => values.push(Val::Poison),
                    ExprKind::Var(name) => {
                        let v = self.variable(*name);
                        values.push(v);
                    }
                    ExprKind::Paren(inner) => tasks.push(Task::Eval(inner)),
                    ExprKind::Unary { operand, .. } => {
                        tasks.push(Task::Apply(e));
                        tasks.push(Task::Eval(operand));
                    }
                    ExprKind::Binary { operands, .. } => {
                        tasks.push(Task::Apply(e));
                        tasks.push(Task::Eval(&operands[1]));
                        tasks.push(Task::Eval(&operands[0]));
                    }
                    ExprKind::Call(call) => {
                        tasks.push(Task::Apply(e));
                        for a in call.args.iter().rev() {
                            tasks.push(Task::Eval(a));
                        }
                    }
                },
                Task::Apply(e) => {
                    let v = match &e.kind {
                        ExprKind::Unary { op, .. } => {
                            let a = values.pop().unwrap_or(Val::Poison);
                            self.unary(*op, a)
                        }
                        ExprKind::Binary { op, .. } => {
                            let b = values.pop().unwrap_or(Val::Poison);
                            let a = values.pop().unwrap_or(Val::Poison);
                            self.binary(*op, a, b, e.span)
                        }
                        ExprKind::Call(call) => {
                            let at = values.len().saturating_sub(call.args.len());
                            let argv: Vec<Val> = values.split_off(at);
                            self.call(call.name, &call.args, &argv, e.span)
                        }
                        _ => Val::Poison,
                    };
                    values.push(v);
                }
            }
        }
        values.pop().unwrap_or(Val::Poison)
    }

    fn push_expr(&mut self, e: AnimExpr) -> ExprId {
        self.scene.exprs.push(e)
    }

    /// An arena node for a value (constants get a `Const` leaf).
    fn node_of(&mut self, v: Val) -> Option<ExprId> {
        match v {
            Val::Const(c) => Some(self.push_expr(AnimExpr::Const(c))),
            Val::Anim(id, _) => Some(id),
            Val::Poison => None,
        }
    }

    fn unary(&mut self, op: UnaryOp, a: Val) -> Val {
        match (op, a) {
            (UnaryOp::Plus, a) => a,
            (UnaryOp::Neg, Val::Const(v)) => Val::Const(-v),
            (UnaryOp::Neg, Val::Anim(id, from)) => {
                Val::Anim(self.push_expr(AnimExpr::Neg(id)), from)
            }
            (UnaryOp::Neg, Val::Poison) => Val::Poison,
        }
    }

    fn binary(&mut self, op: BinaryOp, a: Val, b: Val, span: Span) -> Val {
        let op2 = match op {
            BinaryOp::Add => Op2::Add,
            BinaryOp::Sub => Op2::Sub,
            BinaryOp::Mul => Op2::Mul,
            BinaryOp::Div => Op2::Div,
            BinaryOp::Rem => Op2::Rem,
            BinaryOp::Pow => Op2::Pow,
        };
        match (a, b) {
            (Val::Poison, _) | (_, Val::Poison) => Val::Poison,
            (Val::Const(x), Val::Const(y)) => {
                let r = op2.apply(x, y);
                if r.is_finite() {
                    return Val::Const(r);
                }
                let (message, label) = match op {
                    BinaryOp::Rem if y.trunc() == 0.0 => (
                        "remainder by zero".to_string(),
                        format!(
                            "`%` truncates both sides to integers, and `{}` becomes 0",
                            show(y)
                        ),
                    ),
                    BinaryOp::Rem => (
                        "remainder of numbers too large for an integer".to_string(),
                        "`%` truncates both sides to C `int`s".to_string(),
                    ),
                    BinaryOp::Div if y == 0.0 => {
                        ("division by zero".to_string(), format!("gives {}", show(r)))
                    }
                    _ => (
                        format!(
                            "`{} {} {}` is not a finite number",
                            show(x),
                            op.as_str(),
                            show(y)
                        ),
                        format!("gives {}", show(r)),
                    ),
                };
                self.invalid_value(message, span, label);
                Val::Poison
            }
            (a, b) => {
                let from = match (a, b) {
                    (Val::Anim(_, s), _) | (_, Val::Anim(_, s)) => s,
                    _ => span,
                };
                match (self.node_of(a), self.node_of(b)) {
                    (Some(x), Some(y)) => {
                        Val::Anim(self.push_expr(AnimExpr::Binary(op2, x, y)), from)
                    }
                    _ => Val::Poison,
                }
            }
        }
    }

    fn invalid_value(&mut self, message: String, span: Span, label: String) {
        if self.mute(codes::INVALID_VALUE, Severity::Error) {
            return;
        }
        let d = self
            .diag(codes::INVALID_VALUE, message, span, label)
            .with_help("the original rayshade would carry NaN or infinity into the scene (or crash, for `%` by zero)");
        self.emit(d);
    }

    /// A name used as a value: `(r)`, `(pi)`, `(time)`.
    fn variable(&mut self, name: Name) -> Val {
        let text = self.text(name.span);
        if let Some(p) = Predefined::lookup(text) {
            return match p {
                Predefined::Constant(v) => Val::Const(v),
                Predefined::Time => {
                    let id = match self.time_node {
                        Some(id) => id,
                        None => {
                            let id = self.push_expr(AnimExpr::Time);
                            self.time_node = Some(id);
                            id
                        }
                    };
                    Val::Anim(id, name.span)
                }
                Predefined::Frame => {
                    let id = match self.frame_node {
                        Some(id) => id,
                        None => {
                            let id = self.push_expr(AnimExpr::Frame);
                            self.frame_node = Some(id);
                            id
                        }
                    };
                    Val::Anim(id, name.span)
                }
                _ => {
                    let text = text.to_string();
                    if !self.mute(codes::WRONG_SYMBOL_KIND, Severity::Error) {
                        let d = self
                            .diag(
                                codes::WRONG_SYMBOL_KIND,
                                format!("`{text}` is a function, not a value"),
                                name.span,
                                "a function used as a value",
                            )
                            .with_help(format!(
                                "call it with its argument{}: `{text}(…)`",
                                if p.arity() > 1 { "s" } else { "" }
                            ));
                        self.emit(d);
                    }
                    Val::Poison
                }
            };
        }
        match self.vars.get(text) {
            Some(VarEntry::Defined {
                value: VarValue::Const(v),
                ..
            }) => Val::Const(*v),
            Some(VarEntry::Defined {
                value: VarValue::Anim(id),
                ..
            }) => Val::Anim(*id, name.span),
            Some(VarEntry::Poisoned) => Val::Poison,
            None => {
                self.undefined_variable(name, false);
                Val::Poison
            }
        }
    }

    fn undefined_variable(&mut self, name: Name, called: bool) {
        if self.mute(codes::UNDEFINED_VARIABLE, Severity::Error) {
            return;
        }
        let text = self.text(name.span).to_string();
        let (what, label) = if called {
            ("function", "no such function")
        } else {
            ("variable", "not defined before this point")
        };
        let mut d = self.diag(
            codes::UNDEFINED_VARIABLE,
            format!("undefined {what} `{text}`"),
            name.span,
            label,
        );
        let suggestion = if called {
            suggest(&text, PREDEFINED_FUNCTIONS)
        } else {
            suggest_name(&text, self.vars.keys().map(|k| &**k), PREDEFINED_VALUES)
        };
        if let Some(s) = suggestion {
            d = d.with_help(format!("did you mean `{s}`?"));
        } else if called {
            d = d.with_help(format!(
                "the functions are {}",
                PREDEFINED_FUNCTIONS.join(", ")
            ));
        } else if self.surfaces.contains_key(text.as_str())
            || self.objects.contains_key(text.as_str())
        {
            d = d.with_help(format!(
                "`{text}` is a surface or object name; variables are made with `define {text} …`"
            ));
        } else {
            d = d.with_help(format!("define it first: `define {text} …`"));
        }
        self.emit(d);
    }

    /// `name(args…)`.
    fn call(&mut self, name: Name, args: &[Expr], argv: &[Val], span: Span) -> Val {
        let text = self.text(name.span).to_string();
        let Some(p) = Predefined::lookup(&text).filter(|p| p.is_function()) else {
            let known_var =
                Predefined::lookup(&text).is_some() || self.vars.contains_key(text.as_str());
            if matches!(self.vars.get(text.as_str()), Some(VarEntry::Poisoned)) {
                return Val::Poison;
            }
            if known_var {
                if !self.mute(codes::WRONG_SYMBOL_KIND, Severity::Error) {
                    let d = self
                        .diag(
                            codes::WRONG_SYMBOL_KIND,
                            format!("`{text}` is a variable, not a function"),
                            name.span,
                            "called like a function",
                        )
                        .with_help(format!("use the value as `({text})`; multiplication needs `*`: `({text} * (…))`"));
                    self.emit(d);
                }
            } else {
                self.undefined_variable(name, true);
            }
            return Val::Poison;
        };
        let arity = p.arity();
        let fname = text;
        if args.len() < arity {
            if !self.mute(codes::WRONG_ARGUMENT_COUNT, Severity::Error) {
                let d = self
                    .diag(
                        codes::WRONG_ARGUMENT_COUNT,
                        format!(
                            "`{fname}` takes {arity} argument{}, but {} {} given",
                            if arity == 1 { "" } else { "s" },
                            args.len(),
                            if args.len() == 1 { "was" } else { "were" }
                        ),
                        span,
                        "too few arguments",
                    )
                    .with_help(signature(p));
                self.emit(d);
            }
            return Val::Poison;
        }
        if args.len() > arity && !self.mute(codes::WRONG_ARGUMENT_COUNT, Severity::Warning) {
            let extra = args[arity].span.to(args[args.len() - 1].span);
            let mut d = self
                .diag(
                    codes::WRONG_ARGUMENT_COUNT,
                    format!(
                        "`{fname}` takes {arity} argument{}, but {} were given",
                        if arity == 1 { "" } else { "s" },
                        args.len()
                    ),
                    extra,
                    "ignored by the reference",
                )
                .with_severity(Severity::Warning)
                .with_help(signature(p));
            d = self.label(d, name.span, "this function");
            self.emit(d);
        }
        let argv = &argv[..arity.min(argv.len())];
        if argv.len() < arity || argv.contains(&Val::Poison) {
            return Val::Poison;
        }
        match p {
            Predefined::Func1(f) => match argv[0] {
                Val::Const(x) => {
                    let r = f.apply(x);
                    if r.is_finite() {
                        Val::Const(r)
                    } else {
                        self.invalid_value(
                            format!("`{fname}({})` is not a finite number", show(x)),
                            span,
                            format!("gives {}", show(r)),
                        );
                        Val::Poison
                    }
                }
                Val::Anim(id, from) => Val::Anim(self.push_expr(AnimExpr::Call(f, id)), from),
                Val::Poison => Val::Poison,
            },
            Predefined::Hypot => self.apply_hypot(argv[0], argv[1], span),
            Predefined::Linear => {
                let mut ids = [ExprId(0); 4];
                for (slot, v) in ids.iter_mut().zip(argv) {
                    match self.node_of(*v) {
                        Some(id) => *slot = id,
                        None => return Val::Poison,
                    }
                }
                Val::Anim(self.push_expr(AnimExpr::Linear(ids)), span)
            }
            _ => Val::Poison,
        }
    }

    fn apply_hypot(&mut self, a: Val, b: Val, span: Span) -> Val {
        match (a, b) {
            (Val::Const(x), Val::Const(y)) => {
                let r = x.hypot(y);
                if r.is_finite() {
                    Val::Const(r)
                } else {
                    self.invalid_value(
                        "`hypot` overflows".into(),
                        span,
                        format!("gives {}", show(r)),
                    );
                    Val::Poison
                }
            }
            (a, b) => {
                let from = match (a, b) {
                    (Val::Anim(_, s), _) | (_, Val::Anim(_, s)) => s,
                    _ => span,
                };
                match (self.node_of(a), self.node_of(b)) {
                    (Some(x), Some(y)) => {
                        Val::Anim(self.push_expr(AnimExpr::Binary(Op2::Hypot, x, y)), from)
                    }
                    _ => Val::Poison,
                }
            }
        }
    }

    // ------------------------------------------------------------ positions

    /// A Number position: must be constant.
    #[inline]
    pub(super) fn num(&mut self, e: &Expr) -> Option<f64> {
        // Nearly every number is a plain literal (finite: the lexer reports
        // out-of-range ones).
        if let ExprKind::Number(v) = e.kind {
            if v.is_finite() {
                return Some(v);
            }
        }
        self.num_slow(e)
    }

    fn num_slow(&mut self, e: &Expr) -> Option<f64> {
        match self.eval(e) {
            Val::Const(v) => Some(v),
            Val::Anim(_, from) => {
                self.time_in_constant(e.span, from);
                None
            }
            Val::Poison => None,
        }
    }

    fn time_in_constant(&mut self, span: Span, from: Span) {
        if self.mute(codes::TIME_IN_CONSTANT, Severity::Error) {
            return;
        }
        let mut d = self
            .diag(
                codes::TIME_IN_CONSTANT,
                "a time-varying value where a constant is required",
                span,
                "this depends on time",
            )
            .with_help(
                "only the parameters of `translate`, `scale`, `rotate` and `transform` (of objects and textures) \
                 and `define` values may depend on `time`, `frame` or `linear`",
            );
        if from != span {
            let what = self.text(from).to_string();
            d = self.label(d, from, format!("`{what}` varies with time"));
        }
        self.emit(d);
    }

    /// An animated-number position (transform parameters, `define`).
    pub(super) fn anum(&mut self, e: &Expr) -> Option<ANum> {
        match self.eval(e) {
            Val::Const(v) => Some(ANum::Const(v)),
            Val::Anim(id, _) => Some(ANum::Anim(id)),
            Val::Poison => None,
        }
    }

    /// A Number or an Integer, as the caller's type asks ([`Lowered`]).
    pub(super) fn value<T: Lowered>(&mut self, e: &Expr) -> Option<T> {
        T::lower(self, e)
    }

    /// An Integer position: a Number truncated toward zero (C cast).
    pub(super) fn int(&mut self, e: &Expr) -> Option<i32> {
        let v = self.num(e)?;
        self.truncate(v, e.span, None)
    }

    /// Truncates like a C cast; a fractional value gets RS034 (with an
    /// optional extra remark).
    pub(super) fn truncate(&mut self, v: f64, span: Span, remark: Option<&str>) -> Option<i32> {
        let t = v.trunc();
        if !(i32::MIN as f64..=i32::MAX as f64).contains(&t) {
            if !self.mute(codes::INVALID_VALUE, Severity::Error) {
                let d = self.diag(
                    codes::INVALID_VALUE,
                    format!("`{}` does not fit an integer", show(v)),
                    span,
                    "the reference converts this to a C `int`",
                );
                self.emit(d);
            }
            return None;
        }
        if t != v && !self.mute(codes::INTEGER_TRUNCATED, Severity::Warning) {
            let mut d = self.diag(
                codes::INTEGER_TRUNCATED,
                format!("`{}` is read as the integer {}", show(v), t as i32),
                span,
                format!("the reference reads {}", t as i32),
            );
            d = d.with_help(match remark {
                Some(r) => r.to_string(),
                None => format!("write `{}` to say what is used", t as i32),
            });
            self.emit(d);
        }
        Some(t as i32)
    }

    /// Three numbers. All are evaluated (so every error is reported) before
    /// giving up.
    pub(super) fn vec3(&mut self, v: &Vec3) -> Option<DVec3> {
        let x = self.num(&v[0]);
        let y = self.num(&v[1]);
        let z = self.num(&v[2]);
        Some(DVec3::new(x?, y?, z?))
    }

    pub(super) fn color(&mut self, v: &Vec3) -> Option<Color> {
        let c = self.vec3(v)?;
        Some(Color::new(c.x, c.y, c.z))
    }

    pub(super) fn avec3(&mut self, v: &Vec3) -> Option<AVec3> {
        let x = self.anum(&v[0]);
        let y = self.anum(&v[1]);
        let z = self.anum(&v[2]);
        Some(AVec3([x?, y?, z?]))
    }

    // ------------------------------------------------------------ items

    /// `define NAME value`.
    pub(super) fn define(&mut self, name: Name, value: &Expr, span: Span) {
        let text: Box<str> = self.text(name.span).into();
        let value = self.anum(value);
        if Predefined::lookup(&text).is_some() {
            if !self.mute(codes::VARIABLE_REDEFINED, Severity::Error) {
                let d = self
                    .diag(
                        codes::VARIABLE_REDEFINED,
                        format!("`{text}` is predefined and cannot be redefined"),
                        name.span,
                        "redefined here",
                    )
                    .with_help("the predefined names are pi, dtor, rtod, time, frame and the functions; choose another name");
                self.emit(d);
            }
            return;
        }
        match self.vars.get(&*text) {
            Some(VarEntry::Defined { span: first, .. }) => {
                let first = *first;
                if !self.mute(codes::VARIABLE_REDEFINED, Severity::Error) {
                    let mut d = self
                        .diag(codes::VARIABLE_REDEFINED, format!("variable `{text}` is defined again"), name.span, "redefined here")
                        .with_help("the reference stops with \"symbol redefined\"; variables cannot change, use another name");
                    d = self.note(d, "first defined here", first);
                    self.emit(d);
                }
                return;
            }
            // The earlier definition was broken (already reported).
            Some(VarEntry::Poisoned) => return,
            None => {}
        }
        let entry = match value {
            Some(ANum::Const(v)) => VarEntry::Defined {
                value: VarValue::Const(v),
                span: name.span,
            },
            Some(ANum::Anim(id)) => VarEntry::Defined {
                value: VarValue::Anim(id),
                span: name.span,
            },
            None => VarEntry::Poisoned,
        };
        self.vars.insert(text.clone(), entry);
        if let Some(value) = value {
            self.scene.variables.push(Variable {
                name: text,
                value,
                span,
            });
        }
    }

    /// `print Number`.
    pub(super) fn print(&mut self, e: &Expr, span: Span) {
        let Some(v) = self.num(e) else { return };
        self.scene
            .prints
            .push(crate::scene::Printed { value: v, span });
        if !self.mute(codes::PRINT, Severity::Info) {
            let d = self.diag(codes::PRINT, format!("print: {}", c_f(v)), e.span, c_f(v));
            self.emit(d);
        }
    }
}

/// A number token's value; one too large for a double was already reported
/// by the lexer.
fn literal(v: f64) -> Val {
    if v.is_finite() {
        Val::Const(v)
    } else {
        Val::Poison
    }
}

fn signature(p: Predefined) -> String {
    match p {
        Predefined::Hypot => "usage: `hypot(x, y)`".into(),
        Predefined::Linear => {
            "usage: `linear(t0, v0, t1, v1)`: v0 before time t0, v1 after t1, linear in between"
                .into()
        }
        _ => "usage: `f(x)` (one argument, in radians for the trigonometric functions)".into(),
    }
}

/// What [`Lowerer::value`] can lower an expression to.
pub(super) trait Lowered: Sized {
    fn lower(l: &mut Lowerer, e: &Expr) -> Option<Self>;
}

/// A Number.
impl Lowered for f64 {
    fn lower(l: &mut Lowerer, e: &Expr) -> Option<f64> {
        l.num(e)
    }
}

/// An Integer: a Number truncated toward zero.
impl Lowered for i32 {
    fn lower(l: &mut Lowerer, e: &Expr) -> Option<i32> {
        l.int(e)
    }
}
