//! The one decimal scanner: where a number ends and what it is worth.
//!
//! Every reader of decimal text uses it: the `.ray` lexer (its token and
//! its fast paths for lists of plain numbers), the OBJ and MTL reader and
//! the NFF reader. The token's shapes are the reference's (LANGUAGE.md
//! §2.4): `d+`, `d+.d*[E]`, `d*.d+[E]`, `d+E`, where E is `e` or `E`, an
//! optional sign and at least one digit (`1e` is the number `1` and the
//! word `e`). Values are correctly rounded, as C's `atof` (glibc's
//! `strtod`) and Rust's `str::parse::<f64>` give them.
//!
//! The fast path is Clinger's: a number of at most 15 significant digits
//! without an exponent is an exact integer (an `i64`, whose conversion to
//! `f64` is one instruction; `u64`'s is not) over an exact power of ten,
//! so one division rounds correctly. Everything else goes to
//! `str::parse::<f64>`. Digits are read one byte at a time on purpose:
//! reading eight at a time (SWAR) took about 50 instructions per digit run
//! against about 9 per digit here, a loss on the short runs of coordinates
//! (`-12.3456`: runs of 2 and 4).

/// Powers of ten that are exact doubles.
const POW10: [f64; 16] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
];

/// The most significant digits the fast path takes.
const FAST_DIGITS: usize = 15;

/// The digits at `t[i..]` folded into `mantissa` (wrapping: the caller
/// only trusts it for at most 15 digits) and the index after them.
#[inline(always)]
fn scan_digits(t: &[u8], mut i: usize, mut mantissa: i64) -> (usize, i64) {
    while i < t.len() {
        let d = t[i].wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        mantissa = mantissa.wrapping_mul(10).wrapping_add(d as i64);
        i += 1;
    }
    (i, mantissa)
}

/// The plain decimal at `t[i]`: an optional sign, digits with an optional
/// point (`12`, `-0.5`, `+3.`, `.25`), at most 15 digits, no exponent. Its
/// value (sign applied, correctly rounded) and the index after it; `None`
/// when there is none (no digit, more than 15, a sign with nothing after
/// it). What follows it is the caller's to check: an exponent or a letter
/// there means this was not the whole number.
#[inline(always)]
pub fn scan_plain(t: &[u8], mut i: usize) -> Option<(f64, usize)> {
    let len = t.len();
    let negative = i < len && t[i] == b'-';
    if i < len && (t[i] == b'-' || t[i] == b'+') {
        i += 1;
    }
    let int_start = i;
    let mut mantissa;
    (i, mantissa) = scan_digits(t, int_start, 0);
    let mut digits = i - int_start;
    let mut frac_digits = 0;
    if i < len && t[i] == b'.' {
        let frac_start = i + 1;
        (i, mantissa) = scan_digits(t, frac_start, mantissa);
        frac_digits = i - frac_start;
        digits += frac_digits;
    }
    if digits == 0 || digits > FAST_DIGITS {
        return None;
    }
    let value = mantissa as f64 / POW10[frac_digits];
    Some((if negative { -value } else { value }, i))
}

/// The number token at `t[start]` (unsigned, the shapes above, longest
/// match): the index after it and its value. `None` when no number starts
/// there. The value may be infinite (`1e999`): the caller reports that.
#[inline]
pub fn scan_token(t: &[u8], start: usize) -> Option<(usize, f64)> {
    // One pass: the end and, for the fast path, the digits' value.
    let len = t.len();
    let (mut i, mut mantissa) = scan_digits(t, start, 0);
    let mut digits = i - start;
    let mut frac_digits = 0;
    if i < len && t[i] == b'.' {
        let frac_start = i + 1;
        (i, mantissa) = scan_digits(t, frac_start, mantissa);
        frac_digits = i - frac_start;
        if digits == 0 && frac_digits == 0 {
            return None;
        }
        digits += frac_digits;
    } else if digits == 0 {
        return None;
    }
    let mut exponent = false;
    if i < len && (t[i] | 0x20) == b'e' {
        let mut j = i + 1;
        if j < len && (t[j] == b'+' || t[j] == b'-') {
            j += 1;
        }
        if j < len && t[j].is_ascii_digit() {
            while j < len && t[j].is_ascii_digit() {
                j += 1;
            }
            i = j;
            exponent = true;
        }
    }
    let value = if !exponent && digits <= FAST_DIGITS {
        mantissa as f64 / POW10[frac_digits]
    } else {
        parse_number_bytes(&t[start..i])
    };
    Some((i, value))
}

/// Parses an unsigned decimal number token. Exact (correctly rounded)
/// like C's `strtod`; short numbers take the fast path.
pub fn parse_number(s: &str) -> f64 {
    parse_number_bytes(s.as_bytes())
}

/// [`parse_number`] on the bytes of a number token (NaN for bytes that
/// are no number at all).
pub fn parse_number_bytes(bytes: &[u8]) -> f64 {
    if let Some((v, end)) = scan_plain(bytes, 0) {
        if end == bytes.len() {
            return v;
        }
    }
    // Number tokens are ASCII digits, '.', 'e', signs: valid UTF-8 and
    // valid for Rust's parser, which rounds correctly like glibc's strtod.
    std::str::from_utf8(bytes)
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .unwrap_or(f64::NAN)
}

/// A whole field of a mesh format (OBJ, MTL, NFF) as a finite number: an
/// optional sign, then decimal notation with an optional exponent (`1`,
/// `-0.5`, `1e-3`). `None` for anything else, and for infinities and NaN
/// (which `str::parse` would take as `inf` or `nan`).
pub fn parse_field(s: &str) -> Option<f64> {
    if let Some((v, end)) = scan_plain(s.as_bytes(), 0) {
        if end == s.len() {
            return Some(v);
        }
    }
    let v: f64 = s.parse().ok()?;
    v.is_finite().then_some(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A number token as the reference writes them: every shape of
    /// LANGUAGE.md §2.4, with long digit runs and exponents near the
    /// limits of a double.
    fn token() -> impl Strategy<Value = String> {
        let digits = |n: usize| proptest::string::string_regex(&format!("[0-9]{{{n}}}")).unwrap();
        let exponent =
            proptest::option::of(("[eE]", "[+-]?", 1..4usize)).prop_flat_map(move |e| match e {
                Some((e, sign, n)) => digits(n).prop_map(move |d| format!("{e}{sign}{d}")).boxed(),
                None => Just(String::new()).boxed(),
            });
        (0..22usize, proptest::option::of(0..22usize), exponent)
            .prop_filter("a digit", |(i, f, _)| *i > 0 || f.is_some_and(|f| f > 0))
            .prop_flat_map(move |(i, f, e)| {
                let int = digits(i);
                let frac = match f {
                    Some(f) => digits(f).prop_map(|d| format!(".{d}")).boxed(),
                    None => Just(String::new()).boxed(),
                };
                (int, frac, Just(e))
            })
            .prop_map(|(int, frac, e)| format!("{int}{frac}{e}"))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]

        /// A whole token scans to its end and is worth what
        /// `str::parse::<f64>` says, to the bit.
        #[test]
        fn tokens_match_str_parse(s in token()) {
            let expected = s.parse::<f64>().unwrap();
            let (end, value) = scan_token(s.as_bytes(), 0).unwrap();
            prop_assert_eq!(end, s.len());
            prop_assert_eq!(value.to_bits(), expected.to_bits());
            prop_assert_eq!(parse_number(&s).to_bits(), expected.to_bits());
        }

        /// With a sign in front, the fast path (when it takes the number)
        /// and the field parser agree with `str::parse` too.
        #[test]
        fn signed_fields_match_str_parse(s in token(), sign in "[+-]?") {
            let field = format!("{sign}{s}");
            let expected = field.parse::<f64>().unwrap();
            if let Some((v, end)) = scan_plain(field.as_bytes(), 0) {
                if end == field.len() {
                    prop_assert_eq!(v.to_bits(), expected.to_bits());
                }
            }
            let finite = expected.is_finite().then_some(expected.to_bits());
            prop_assert_eq!(parse_field(&field).map(f64::to_bits), finite);
        }

        /// On any text the token is the longest prefix of a number shape:
        /// the text up to the end parses, and one more byte of the shape's
        /// alphabet cannot extend it (or the exponent needs its digit).
        #[test]
        fn tokens_are_the_longest_match(s in "[0-9.eE+a-]{0,12}", at in 0..12usize) {
            let b = s.as_bytes();
            let at = at.min(b.len());
            match scan_token(b, at) {
                Some((end, value)) => {
                    let text = &s[at..end];
                    prop_assert_eq!(value.to_bits(), text.parse::<f64>().unwrap().to_bits());
                    // No longer prefix is a whole number token.
                    for longer in end + 1..=b.len() {
                        let (e, _) = scan_token(&b[..longer], at).unwrap();
                        prop_assert!(e < longer, "{} is a longer token", &s[at..longer]);
                    }
                }
                None => {
                    let starts = b.get(at).is_some_and(u8::is_ascii_digit)
                        || (b.get(at) == Some(&b'.') && b.get(at + 1).is_some_and(u8::is_ascii_digit));
                    prop_assert!(!starts, "{} starts a number", &s[at..]);
                }
            }
        }
    }

    #[test]
    fn shapes_of_the_reference() {
        fn scan(s: &str) -> Option<(&str, f64)> {
            scan_token(s.as_bytes(), 0).map(|(e, v)| (&s[..e], v))
        }
        assert_eq!(scan("42"), Some(("42", 42.0)));
        assert_eq!(scan("42."), Some(("42.", 42.0)));
        assert_eq!(scan("1.e5"), Some(("1.e5", 1e5)));
        assert_eq!(scan(".5e1"), Some((".5e1", 5.0)));
        assert_eq!(scan("3E+2"), Some(("3E+2", 300.0)));
        assert_eq!(scan("1e"), Some(("1", 1.0)), "`1e` is 1 and the word e");
        assert_eq!(scan("1e+x"), Some(("1", 1.0)));
        assert_eq!(scan("1.5.3"), Some(("1.5", 1.5)), "longest match");
        assert_eq!(scan("."), None);
        assert_eq!(scan("e5"), None);
        assert_eq!(scan("-1"), None, "signs are not part of the token");
        assert!(scan("1e999").unwrap().1.is_infinite());
        assert_eq!(parse_field("-0.748828"), Some(-0.748828));
        assert_eq!(parse_field("1e-3"), Some(1e-3));
        assert_eq!(parse_field("inf"), None);
        assert_eq!(parse_field("nan"), None);
        assert_eq!(parse_field("1e999"), None);
        assert_eq!(parse_field("1.2.3"), None);
        assert_eq!(parse_field("-"), None);
    }
}
