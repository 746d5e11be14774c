//! ## What it does
//! Finds a number directly followed by a sign and another number, such as
//! `3-2` or `1+1`, outside parentheses.
//!
//! ## Why is this bad?
//! Signs are not part of number tokens, and outside parentheses a number
//! may be preceded by one sign: `3-2` is **two** numbers, 3 and −2
//! (docs/language.md#numbers). Written without spaces it reads like a subtraction,
//! and it shifts every following number of the item by one: `sphere 1 0 0
//! 3-2` has five numbers. Inside parentheses, `(3-2)` is 1.
//!
//! ## Example
//! ```text
//! translate 0 0 10-2    /* meant 8: it is 10 and -2, and one number too many */
//! ```
//! Use instead: `translate 0 0 (10-2)`, or `translate 0 0 8`.
//!
//! ## Fix safety
//! The fix inserts a space before the sign, which says what the reference
//! reads (`10 -2`). It is safe: the meaning does not change.

use crate::diagnostic::counted;
use crate::diagnostic::Applicability;
use crate::lint::code;
use crate::lint::context::Checker;
use crate::scene::Scene;
use crate::span::Span;

const MAX_REPORTS: usize = 20;

/// The offsets of the signs that start a number run together with the one
/// before: from the scene's text and comments only, so that a big scene's
/// tens of megabytes can be scanned on a thread of their own
/// (`checker::run`).
pub(crate) fn find(scene: &Scene) -> Vec<u32> {
    let text = scene.source.text.as_bytes();
    let comments = &scene.comments;
    let n = text.len();
    let is_num = |b: u8| b.is_ascii_digit() || b == b'.';
    let is_word = |b: u8| b.is_ascii_alphanumeric() || b == b'.' || b == b'_' || b == b'-';
    // Comments are sorted spans of the unit text.
    let in_comment = |i: usize| {
        let k = comments.partition_point(|c| c.start as usize <= i);
        k > 0 && (comments[k - 1].end as usize) > i
    };
    // A line marker (`# N "file"`) is not scene text. The positions asked
    // about only grow (the signs in order, and the parentheses between
    // them), so the start of the current line is kept and looked for only
    // in the text since the last question: one pass over the text, however
    // long its lines.
    let mut line_start = 0usize;
    let mut asked_to = 0usize;
    let mut in_marker = |i: usize| {
        if i > asked_to {
            if let Some(k) = memchr::memrchr(b'\n', &text[asked_to..i]) {
                line_start = asked_to + k + 1;
            }
            asked_to = i;
        }
        text[line_start] == b'#'
    };
    // The text is scanned for signs right after a digit or a point only (a
    // big scene has tens of megabytes of text, and a sign in every line);
    // the parenthesis depth is brought up to date from
    // the last candidate when a sign sits between two digits.
    let mut depth: i32 = 0;
    let mut depth_at = 0usize;
    let mut found: Vec<u32> = Vec::new();
    // The word the last sign looked at: (sign, word start, a letter in the
    // word before the sign). A run `1-3-3-3…` is one word: each sign
    // continues it from the last instead of scanning it again.
    let mut last: Option<(usize, usize, bool)> = None;
    for i in signs_after_numbers(text) {
        if i + 1 >= n || !is_num(text[i + 1]) {
            continue;
        }
        if in_comment(i) || in_marker(i) {
            continue;
        }
        for j in memchr::memchr2_iter(b'(', b')', &text[depth_at..i]) {
            let j = depth_at + j;
            if in_comment(j) || in_marker(j) {
                continue;
            }
            if text[j] == b'(' {
                depth += 1;
            } else {
                depth = (depth - 1).max(0);
            }
        }
        depth_at = i;
        // The token the sign follows: a word unless it starts with a digit
        // or a point.
        let floor = last.map_or(0, |l| l.0);
        let mut s = i;
        while s > floor && is_word(text[s - 1]) {
            s -= 1;
        }
        let mut alpha = text[s..i].iter().any(|c| c.is_ascii_alphabetic());
        if let Some((at, start, had_alpha)) = last {
            if s == at && is_word(text[at]) {
                s = start;
                alpha |= had_alpha;
            }
        }
        last = Some((i, s, alpha));
        if depth > 0 {
            continue;
        }
        let starts_number = is_num(text[s]);
        let exponent = matches!(text[i - 1], b'e' | b'E');
        if starts_number && !exponent && !alpha {
            found.push(i as u32);
        }
    }
    found
}

/// Reports what [`find`] found.
pub(crate) fn report(cx: &mut Checker, found: &[u32]) {
    for (k, &at) in found.iter().enumerate() {
        if k >= MAX_REPORTS {
            let d = cx
                .diag(
                    code::NUMBERS_RUN_TOGETHER,
                    format!(
                        "{} run together with a sign",
                        counted(found.len() - MAX_REPORTS, "more number")
                    ),
                    Span::new(at, at + 1),
                    "the next one",
                )
                .with_help("put a space before the sign, or the subtraction in parentheses");
            cx.push(d);
            break;
        }
        // The whole `a-b` for the label.
        let text = &cx.scene.source.text;
        let bytes = text.as_bytes();
        let mut s = at as usize;
        while s > 0 && (bytes[s - 1].is_ascii_digit() || bytes[s - 1] == b'.') {
            s -= 1;
        }
        let mut e = at as usize + 1;
        while e < bytes.len()
            && (bytes[e].is_ascii_digit() || bytes[e] == b'.' || matches!(bytes[e], b'e' | b'E'))
        {
            e += 1;
        }
        let whole = Span::new(s as u32, e as u32);
        let (left, right) = (&text[s..at as usize], &text[at as usize..e]);
        let mut d = cx
            .diag(
                code::NUMBERS_RUN_TOGETHER,
                format!("`{left}{right}` is two numbers, {left} and {right}, not a subtraction"),
                whole,
                "read as two numbers",
            )
            .with_help(format!(
                "outside parentheses a sign starts a new number; write `({left}{right})` for the \
                 difference, or `{left} {right}` to say it is two numbers"
            ));
        if let Some(fix) = cx.fix(
            "Put a space before the sign",
            Applicability::Safe,
            vec![cx.edit(Span::point(at), " ")],
        ) {
            d = d.with_fix(fix);
        }
        cx.push(d);
    }
}

/// The positions of the `-` and `+` that follow a digit or a point, in
/// order. Blocks of 32 bytes with none are passed over with a test the
/// compiler turns into vector instructions: in a big scene nearly every
/// line has a sign, but after a space, so memchr stops far too often.
fn signs_after_numbers(text: &[u8]) -> Vec<usize> {
    const BLOCK: usize = 32;
    let hit = |prev: u8, b: u8| {
        let sign = (b == b'-') | (b == b'+');
        let num = (prev.wrapping_sub(b'0') < 10) | (prev == b'.');
        sign & num
    };
    let mut out = Vec::new();
    let mut check = |at: usize| {
        if hit(text[at - 1], text[at]) {
            out.push(at);
        }
    };
    // Position `at` pairs `text[at - 1]` with `text[at]`.
    let mut at = 1;
    while at + BLOCK <= text.len() {
        let prev: &[u8; BLOCK] = text[at - 1..at - 1 + BLOCK]
            .try_into()
            .unwrap_or(&[0; BLOCK]);
        let cur: &[u8; BLOCK] = text[at..at + BLOCK].try_into().unwrap_or(&[0; BLOCK]);
        let mut any = false;
        for k in 0..BLOCK {
            any |= hit(prev[k], cur[k]);
        }
        if any {
            for k in at..at + BLOCK {
                check(k);
            }
        }
        at += BLOCK;
    }
    while at < text.len() {
        check(at);
        at += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn signs_after_numbers_match_a_plain_scan() {
        let mut text = Vec::new();
        let mut state = 7u32;
        for _ in 0..5000 {
            state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
            text.push(b"0123456789.-+ ex(\n"[(state >> 16) as usize % 18]);
        }
        for len in [0, 1, 2, 31, 32, 33, 64, 65, 100, 5000] {
            let t = &text[..len];
            let plain: Vec<usize> = (1..t.len())
                .filter(|&i| {
                    matches!(t[i], b'-' | b'+') && (t[i - 1].is_ascii_digit() || t[i - 1] == b'.')
                })
                .collect();
            assert_eq!(super::signs_after_numbers(t), plain, "length {len}");
        }
    }
}
