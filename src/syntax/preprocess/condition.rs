//! `#if` expressions: C integer constant expressions in `intmax_t` and
//! `uintmax_t` (64 bits), as GCC evaluates them.

use super::lex::{self, Kind, Texts, Tok};
use super::state::Pp;
use crate::diagnostic::{codes, Diagnostic};
use crate::limits::MAX_CONDITION_DEPTH as MAX_DEPTH;

/// An evaluation error: message and the index of the token it is about.
type Error = (String, Option<usize>);

/// A value of the preprocessor's arithmetic: `intmax_t` or `uintmax_t`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Value {
    bits: i64,
    unsigned: bool,
}

impl Value {
    fn signed(v: i64) -> Value {
        Value {
            bits: v,
            unsigned: false,
        }
    }

    fn truth(b: bool) -> Value {
        Value::signed(i64::from(b))
    }

    fn is_true(self) -> bool {
        self.bits != 0
    }
}

struct Parser<'t> {
    toks: &'t [Tok],
    texts: &'t Texts,
    pos: usize,
    depth: u32,
    /// A signed operation overflowed (GCC warns).
    overflow: bool,
}

/// Binary operators with their precedence (higher binds tighter).
fn binary_op(s: &str) -> Option<u8> {
    Some(match s {
        "*" | "/" | "%" => 10,
        "+" | "-" => 9,
        "<<" | ">>" => 8,
        "<" | ">" | "<=" | ">=" => 7,
        "==" | "!=" => 6,
        "&" => 5,
        "^" => 4,
        "|" => 3,
        "&&" => 2,
        "||" => 1,
        _ => return None,
    })
}

impl<'t> Parser<'t> {
    fn spell(&self, i: usize) -> &'t str {
        match self.toks.get(i) {
            Some(t) => lex::spelling(self.texts, t),
            None => "",
        }
    }

    fn peek_punct(&self) -> Option<&'t str> {
        let t = self.toks.get(self.pos)?;
        (t.kind == Kind::Punct).then(|| self.spell(self.pos))
    }

    fn err<T>(&self, msg: impl Into<String>) -> Result<T, Error> {
        let at = if self.pos < self.toks.len() {
            Some(self.pos)
        } else {
            self.toks.len().checked_sub(1)
        };
        Err((msg.into(), at))
    }

    /// `expr := cond {"," cond}`
    fn expr(&mut self, eval: bool) -> Result<Value, Error> {
        let mut v = self.cond(eval)?;
        while self.peek_punct() == Some(",") {
            self.pos += 1;
            v = self.cond(eval)?;
        }
        Ok(v)
    }

    /// `cond := binary(1) ["?" expr ":" cond]`
    fn cond(&mut self, eval: bool) -> Result<Value, Error> {
        let c = self.binary(1, eval)?;
        if self.peek_punct() != Some("?") {
            return Ok(c);
        }
        self.pos += 1;
        self.enter()?;
        let a = self.expr(eval && c.is_true())?;
        if self.peek_punct() != Some(":") {
            return self.err("expected `:` in `?:` expression");
        }
        self.pos += 1;
        let b = self.cond(eval && !c.is_true())?;
        self.depth -= 1;
        // The usual arithmetic conversions apply to both branches.
        let unsigned = a.unsigned || b.unsigned;
        let v = if c.is_true() { a } else { b };
        Ok(Value {
            bits: v.bits,
            unsigned,
        })
    }

    fn enter(&mut self) -> Result<(), Error> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return self.err("expression nested too deeply");
        }
        Ok(())
    }

    fn binary(&mut self, min: u8, eval: bool) -> Result<Value, Error> {
        let mut lhs = self.unary(eval)?;
        while let Some(op) = self.peek_punct() {
            let Some(prec) = binary_op(op) else {
                break;
            };
            if prec < min {
                break;
            }
            let op_at = self.pos;
            self.pos += 1;
            lhs = match op {
                "&&" => {
                    let rhs = self.binary(prec + 1, eval && lhs.is_true())?;
                    Value::truth(lhs.is_true() && rhs.is_true())
                }
                "||" => {
                    let rhs = self.binary(prec + 1, eval && !lhs.is_true())?;
                    Value::truth(lhs.is_true() || rhs.is_true())
                }
                _ => {
                    let rhs = self.binary(prec + 1, eval)?;
                    match apply(op, lhs, rhs, eval) {
                        Some((v, overflow)) => {
                            self.overflow |= overflow && eval;
                            v
                        }
                        None => return Err(("division by zero in `#if`".into(), Some(op_at))),
                    }
                }
            };
        }
        Ok(lhs)
    }

    fn unary(&mut self, eval: bool) -> Result<Value, Error> {
        let Some(t) = self.toks.get(self.pos) else {
            return self.err("expected a value at the end of the expression");
        };
        let s = self.spell(self.pos);
        match t.kind {
            Kind::Punct => match s {
                "+" | "-" | "~" | "!" => {
                    self.pos += 1;
                    self.enter()?;
                    let v = self.unary(eval)?;
                    self.depth -= 1;
                    if s == "-" && !v.unsigned && v.bits == i64::MIN {
                        self.overflow |= eval;
                    }
                    Ok(match s {
                        "-" => Value {
                            bits: v.bits.wrapping_neg(),
                            ..v
                        },
                        "~" => Value { bits: !v.bits, ..v },
                        "!" => Value::truth(!v.is_true()),
                        _ => v,
                    })
                }
                "(" => {
                    self.pos += 1;
                    self.enter()?;
                    let v = self.expr(eval)?;
                    if self.peek_punct() != Some(")") {
                        return self.err("missing `)` in expression");
                    }
                    self.pos += 1;
                    self.depth -= 1;
                    Ok(v)
                }
                _ => self.err(format!("expected a value, found `{s}`")),
            },
            Kind::Number => {
                self.pos += 1;
                parse_number(s).map_err(|m| (m, Some(self.pos - 1)))
            }
            Kind::Char => {
                self.pos += 1;
                parse_char(s)
                    .map(Value::signed)
                    .map_err(|m| (m, Some(self.pos - 1)))
            }
            // Identifiers that are not macros are 0.
            Kind::Ident => {
                self.pos += 1;
                Ok(Value::signed(0))
            }
            _ => self.err(format!(
                "token `{s}` is not valid in preprocessor expressions"
            )),
        }
    }
}

/// A binary operation with C's usual arithmetic conversions (unsigned if
/// either side is), and whether signed arithmetic overflowed; `None` for
/// division by zero (when evaluated).
fn apply(op: &str, a: Value, b: Value, eval: bool) -> Option<(Value, bool)> {
    let unsigned = a.unsigned || b.unsigned;
    // Shifts keep the left operand's type; the rest overflow only when
    // signed.
    let overflow = match op {
        "<<" => shift_overflows(a, shift_count(b)),
        ">>" => shift_overflows(a, -shift_count(b)),
        _ if unsigned => false,
        "*" => a.bits.checked_mul(b.bits).is_none(),
        "+" => a.bits.checked_add(b.bits).is_none(),
        "-" => a.bits.checked_sub(b.bits).is_none(),
        "/" | "%" => a.bits == i64::MIN && b.bits == -1,
        _ => false,
    };
    apply_value(op, a, b, eval).map(|v| (v, overflow))
}

fn apply_value(op: &str, a: Value, b: Value, eval: bool) -> Option<Value> {
    let unsigned = a.unsigned || b.unsigned;
    let (x, y) = (a.bits, b.bits);
    let (ux, uy) = (x as u64, y as u64);
    let arith = |bits: i64| Value { bits, unsigned };
    let compare = |signed: bool, unsigned_result: bool| {
        Value::truth(if unsigned { unsigned_result } else { signed })
    };
    Some(match op {
        "*" => arith(x.wrapping_mul(y)),
        "/" | "%" if y == 0 => {
            if eval {
                return None;
            }
            arith(0)
        }
        "/" if unsigned => arith((ux / uy) as i64),
        "%" if unsigned => arith((ux % uy) as i64),
        "/" => arith(x.wrapping_div(y)),
        "%" => arith(x.wrapping_rem(y)),
        "+" => arith(x.wrapping_add(y)),
        "-" => arith(x.wrapping_sub(y)),
        // A shift has the type of its left operand.
        "<<" => Value {
            bits: shift_left(a, shift_count(b)),
            unsigned: a.unsigned,
        },
        ">>" => Value {
            bits: shift_left(a, -shift_count(b)),
            unsigned: a.unsigned,
        },
        "<" => compare(x < y, ux < uy),
        ">" => compare(x > y, ux > uy),
        "<=" => compare(x <= y, ux <= uy),
        ">=" => compare(x >= y, ux >= uy),
        "==" => Value::truth(x == y),
        "!=" => Value::truth(x != y),
        "&" => arith(x & y),
        "^" => arith(x ^ y),
        "|" => arith(x | y),
        _ => arith(0),
    })
}

/// A shift count as a number (an unsigned count is never negative).
fn shift_count(b: Value) -> i128 {
    if b.unsigned {
        i128::from(b.bits as u64)
    } else {
        i128::from(b.bits)
    }
}

/// Whether shifting the signed `a` left by `n` loses bits (GCC warns).
fn shift_overflows(a: Value, n: i128) -> bool {
    if a.unsigned || n <= 0 || a.bits == 0 {
        return false;
    }
    if n >= 64 {
        return true;
    }
    let r = a.bits.wrapping_shl(n as u32);
    r >> n != a.bits
}

/// `a << n`, shifting right for negative `n` (as GCC does); shifts of 64
/// bits or more give 0 (or -1 for a negative signed value shifted right).
fn shift_left(a: Value, n: i128) -> i64 {
    let x = a.bits;
    if n >= 0 {
        if n >= 64 {
            0
        } else {
            x.wrapping_shl(n as u32)
        }
    } else if a.unsigned {
        if n <= -64 {
            0
        } else {
            ((x as u64) >> (-n) as u32) as i64
        }
    } else if n <= -64 {
        if x < 0 {
            -1
        } else {
            0
        }
    } else {
        x >> (-n) as u32
    }
}

/// An integer constant: decimal, octal, hex or binary, with `u`/`l`
/// suffixes. `u`, or a value too large for `intmax_t`, makes it unsigned.
fn parse_number(s: &str) -> Result<Value, String> {
    let lower = s.to_ascii_lowercase();
    let digits = lower.trim_end_matches(['u', 'l']);
    let suffix = &lower[digits.len()..];
    if suffix.len() > 3 || suffix.matches('u').count() > 1 {
        return Err(format!("invalid suffix on integer constant `{s}`"));
    }
    let (radix, body) = if let Some(h) = digits.strip_prefix("0x") {
        (16, h)
    } else if let Some(b) = digits.strip_prefix("0b") {
        (2, b)
    } else if digits.len() > 1 && digits.starts_with('0') {
        (8, &digits[1..])
    } else {
        (10, digits)
    };
    let floating = body.contains('.')
        || (radix == 10 && body.contains('e'))
        || (radix == 16 && body.contains('p'));
    if floating {
        return Err(format!(
            "floating constant `{s}` in preprocessor expression"
        ));
    }
    if body.is_empty() && radix != 8 {
        return Err(format!("invalid integer constant `{s}`"));
    }
    let mut v: u64 = 0;
    for c in body.chars() {
        let Some(d) = c.to_digit(radix) else {
            return Err(format!("invalid digit `{c}` in constant `{s}`"));
        };
        v = v.wrapping_mul(u64::from(radix)).wrapping_add(u64::from(d));
    }
    Ok(Value {
        bits: v as i64,
        unsigned: suffix.contains('u') || v > i64::MAX as u64,
    })
}

/// A character constant `'a'`, `'\n'`, `'\x41'`, `'\101'`.
fn parse_char(s: &str) -> Result<i64, String> {
    let inner = s.get(1..s.len().saturating_sub(1)).unwrap_or("");
    let mut chars = inner.chars().peekable();
    let mut value: i64 = 0;
    let mut count = 0;
    while let Some(c) = chars.next() {
        let v = if c == '\\' {
            match chars.next() {
                Some('n') => 10,
                Some('t') => 9,
                Some('r') => 13,
                Some('a') => 7,
                Some('b') => 8,
                Some('f') => 12,
                Some('v') => 11,
                Some('e') => 27,
                Some('x') => {
                    let mut v = 0i64;
                    while let Some(d) = chars.peek().and_then(|c| c.to_digit(16)) {
                        v = v.wrapping_mul(16).wrapping_add(i64::from(d));
                        chars.next();
                    }
                    v
                }
                Some(d @ '0'..='7') => {
                    let mut v = i64::from(d.to_digit(8).unwrap_or(0));
                    for _ in 0..2 {
                        match chars.peek().and_then(|c| c.to_digit(8)) {
                            Some(d) => {
                                v = v * 8 + i64::from(d);
                                chars.next();
                            }
                            None => break,
                        }
                    }
                    v
                }
                Some(other) => i64::from(u32::from(other)),
                None => return Err("invalid escape at the end of a character constant".into()),
            }
        } else {
            i64::from(u32::from(c))
        };
        value = value.wrapping_shl(8) | (v & 0xff);
        count += 1;
    }
    if count == 0 {
        return Err("empty character constant".into());
    }
    // A single char constant is a (signed) char in GCC.
    Ok(if count == 1 {
        i64::from(value as u8 as i8)
    } else {
        value
    })
}

impl Pp<'_> {
    /// Evaluates the expression of `#if`/`#elif`; false (with a
    /// diagnostic) when it is invalid.
    pub(super) fn eval_condition(&mut self, rest: &[Tok], dir: &Tok) -> bool {
        let directive = lex::spelling(&self.texts, dir).to_owned();
        if rest.is_empty() {
            let d = Diagnostic::new(
                codes::INVALID_CONDITION,
                format!("`#{directive}` with no expression"),
            );
            self.report_tok(d, dir, Some("an expression must follow".into()));
            return false;
        }
        let (toks, misused) = self.expand_line(rest.to_vec(), true);
        if misused {
            return false;
        }
        let mut p = Parser {
            toks: &toks,
            texts: &self.texts,
            pos: 0,
            depth: 0,
            overflow: false,
        };
        let result = p.expr(true).and_then(|v| {
            if p.pos < toks.len() {
                let s = p.spell(p.pos);
                Err((format!("missing binary operator before `{s}`"), Some(p.pos)))
            } else {
                Ok(v)
            }
        });
        if p.overflow {
            let d = Diagnostic::new(
                codes::INVALID_CONDITION,
                "integer overflow in preprocessor expression",
            )
            .with_severity(crate::diagnostic::Severity::Warning)
            .with_help("the value wraps around, as in GCC's cpp");
            self.report_tok(d, dir, None);
        }
        match result {
            Ok(v) => v.is_true(),
            Err((msg, at)) => {
                let d = Diagnostic::new(
                    codes::INVALID_CONDITION,
                    format!("invalid `#{directive}` expression: {msg}"),
                )
                .with_help("the condition counts as false");
                match at.and_then(|i| toks.get(i)).cloned() {
                    Some(t) => self.report_tok(d, &t, None),
                    None => self.report_tok(d, dir, None),
                }
                false
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants() {
        let n = |s| parse_number(s).map(|v| v.bits);
        assert_eq!(n("42"), Ok(42));
        assert_eq!(n("0x1F"), Ok(31));
        assert_eq!(n("017"), Ok(15));
        assert_eq!(n("0"), Ok(0));
        assert_eq!(n("0b101"), Ok(5));
        assert_eq!(n("10UL"), Ok(10));
        assert!(parse_number("10u").unwrap().unsigned);
        assert!(parse_number("0xffffffffffffffff").unwrap().unsigned);
        assert!(parse_number("10uu").is_err());
        assert!(parse_number("1.5").is_err());
        assert!(parse_number("1e5").is_err());
        assert!(parse_number("08").is_err());
        assert_eq!(parse_char("'a'"), Ok(97));
        assert_eq!(parse_char("'\\n'"), Ok(10));
        assert_eq!(parse_char("'\\x41'"), Ok(65));
        assert_eq!(parse_char("'\\0'"), Ok(0));
    }

    #[test]
    fn operators() {
        let s = Value::signed;
        let u = |bits| Value {
            bits,
            unsigned: true,
        };
        assert_eq!(apply_value("/", s(7), s(0), true), None);
        assert_eq!(apply_value("/", s(7), s(0), false), Some(s(0)));
        assert_eq!(
            apply_value("/", s(i64::MIN), s(-1), true),
            Some(s(i64::MIN))
        );
        assert_eq!(apply_value("<", s(-1), u(0), true), Some(s(0)));
        assert_eq!(
            apply_value("/", s(-12), u(97), true).map(|v| v.bits),
            Some(((u64::MAX - 11) / 97) as i64)
        );
        assert_eq!(apply("*", s(i64::MAX), s(2), true).map(|r| r.1), Some(true));
        assert_eq!(apply("*", u(-1), s(2), true).map(|r| r.1), Some(false));
        assert_eq!(apply("<<", s(1), s(63), true).map(|r| r.1), Some(true));
        assert_eq!(apply("<<", s(1), s(62), true).map(|r| r.1), Some(false));
        assert_eq!(shift_left(s(1), 70), 0);
        assert_eq!(shift_left(s(-8), -1), -4);
        assert_eq!(shift_left(u(-8), -1), ((-8i64 as u64) >> 1) as i64);
    }
}
