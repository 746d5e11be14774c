//! The smoke runner's mutator (not coverage-guided: AFL++ is, for the long
//! campaign): stacked byte edits of the seeds, with the dictionary's
//! tokens and interesting numbers, AFL's "havoc" stage in small. It is
//! deterministic for a seed, so that a run can be repeated.

/// A xorshift64* generator.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// A number below `n` (0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next_u64() % n as u64) as usize
        }
    }
}

/// Reads an AFL dictionary: one `"token"` (optionally `name="token"`) a
/// line, with `\\`, `\"` and `\xNN` escapes; `#` lines are comments.
pub fn parse_dictionary(text: &str) -> Vec<Vec<u8>> {
    let mut tokens = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        if line.starts_with('#') {
            continue;
        }
        let (Some(open), Some(close)) = (line.find('"'), line.rfind('"')) else {
            continue;
        };
        if close <= open {
            continue;
        }
        let body = &line.as_bytes()[open + 1..close];
        let mut token = Vec::new();
        let mut i = 0;
        while i < body.len() {
            match (body[i], body.get(i + 1)) {
                (b'\\', Some(b'x')) if i + 3 < body.len() => {
                    let hex = std::str::from_utf8(&body[i + 2..i + 4]).unwrap_or("");
                    token.push(u8::from_str_radix(hex, 16).unwrap_or(b'?'));
                    i += 4;
                }
                (b'\\', Some(&c)) => {
                    token.push(c);
                    i += 2;
                }
                (c, _) => {
                    token.push(c);
                    i += 1;
                }
            }
        }
        tokens.push(token);
    }
    tokens
}

const INTERESTING: &[&[u8]] = &[
    b"0",
    b"-0",
    b"1",
    b"-1",
    b"1e308",
    b"-1e308",
    b"1e-308",
    b"nan",
    b"inf",
    b"-inf",
    b"4294967295",
    b"4294967296",
    b"2147483647",
    b"2147483648",
    b"9223372036854775807",
    b"18446744073709551616",
    b"65536",
    b"1000000",
    b"0.5",
    b"1e9",
    b"999999999999",
];

/// Bytes that end or start tokens, lines, comments and strings.
const SPECIAL_BYTES: &[u8] = b"\0\n \t#\"(){}[],:-.0123456789e/*\\\xff\x7f";

/// One mutant of `base`: 1 to 8 stacked edits, some from `other` (another
/// seed, for splicing) and `dict`. At most `max_len` bytes.
pub fn mutate(
    rng: &mut Rng,
    base: &[u8],
    other: &[u8],
    dict: &[Vec<u8>],
    max_len: usize,
) -> Vec<u8> {
    let mut data = base.to_vec();
    let edits = 1 + rng.below(8);
    for _ in 0..edits {
        let len = data.len();
        match rng.below(10) {
            0 if len > 0 => {
                let i = rng.below(len);
                data[i] ^= 1 << rng.below(8);
            }
            1 if len > 0 => {
                let i = rng.below(len);
                data[i] = SPECIAL_BYTES[rng.below(SPECIAL_BYTES.len())];
            }
            2 | 3 if !dict.is_empty() => {
                let token = &dict[rng.below(dict.len())];
                let at = rng.below(len + 1);
                let mut t = token.clone();
                if rng.below(2) == 0 {
                    t.insert(0, b' ');
                    t.push(b' ');
                }
                data.splice(at..at, t);
            }
            4 => {
                let number = INTERESTING[rng.below(INTERESTING.len())];
                let at = rng.below(len + 1);
                let mut t = vec![b' '];
                t.extend_from_slice(number);
                t.push(b' ');
                data.splice(at..at, t);
            }
            5 if len > 1 => {
                let from = rng.below(len);
                let to = (from + 1 + rng.below(64.min(len - from))).min(len);
                data.drain(from..to);
            }
            6 if len > 1 => {
                // Repeat a run (amplification: counts, nesting, macros).
                let from = rng.below(len);
                let to = (from + 1 + rng.below(128.min(len - from))).min(len);
                let piece = data[from..to].to_vec();
                let most = if rng.below(8) == 0 { 256 } else { 4 };
                let times = 1 + rng.below(most);
                let at = rng.below(data.len() + 1);
                let mut run = Vec::with_capacity(piece.len() * times);
                for _ in 0..times {
                    run.extend_from_slice(&piece);
                }
                data.splice(at..at, run);
            }
            7 if !other.is_empty() => {
                let from = rng.below(other.len());
                let to = (from + 1 + rng.below(256.min(other.len() - from))).min(other.len());
                let at = rng.below(len + 1);
                data.splice(at..at, other[from..to].iter().copied());
            }
            8 if len > 0 => {
                // A digit run changed: numbers are most of every format.
                let i = rng.below(len);
                if data[i].is_ascii_digit() {
                    data[i] = b'0' + rng.below(10) as u8;
                } else {
                    data.insert(i, b'9');
                }
            }
            _ if len > 2 => {
                let i = rng.below(len - 1);
                data.swap(i, i + 1);
            }
            _ => data.push(b'0'),
        }
    }
    data.truncate(max_len);
    data
}
