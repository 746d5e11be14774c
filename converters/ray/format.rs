//! `rayshade fmt`: a text formatter for `.ray` files.
//!
//! It works on the file as written, before preprocessing: `#` directive
//! lines are kept verbatim on their own lines, comments are kept where they
//! are, macro uses stay as written. Between the tokens (read with the
//! reference's own lexical rules, so `x-1`, `a/b` and `1.5.3` are split
//! exactly as rayshade splits them) only white space changes:
//!
//! * one item per line; the members of `list`, `grid`, `union`,
//!   `intersect`, `difference` one level deeper, `end` back out;
//! * `texture` starts a continuation line one level deeper than its object;
//! * one space between tokens, none inside parentheses or before a comma;
//! * at most one blank line in a row, none at the start, one newline at
//!   the end.
//!
//! Because no token is changed, joined or split, the scene cannot change.
//! Tests check that anyway (the model before and after is the same).

use crate::syntax::lexer::{LexOptions, Lexer};
use crate::syntax::token::{Keyword, TokenKind};

/// How to indent.
#[derive(Clone, Debug)]
pub struct FormatOptions {
    pub indent: &'static str,
}

impl Default for FormatOptions {
    fn default() -> Self {
        FormatOptions { indent: "    " }
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Piece<'a> {
    /// A `#` line, with its continuation lines.
    Directive(&'a str),
    /// A `/* */` or `//` comment.
    Comment(&'a str),
    Token(&'a str, TokenKind),
}

/// A piece and the white space before it.
struct Spaced<'a> {
    piece: Piece<'a>,
    /// Newlines in the white space before the piece.
    newlines: usize,
    /// Any white space before the piece.
    spaced: bool,
}

/// Splits the text into directives, comments and tokens.
fn pieces(text: &str) -> Vec<Spaced<'_>> {
    let mut out = Vec::new();
    let bytes = text.as_bytes();
    let mut chunk_start = 0;
    let mut pos = 0;
    let mut line_start = true;
    let mut in_comment = false;
    // Find directive lines outside comments; lex the chunks between them.
    while pos < bytes.len() {
        if in_comment {
            if bytes[pos] == b'*' && bytes.get(pos + 1) == Some(&b'/') {
                in_comment = false;
                pos += 2;
                continue;
            }
            if bytes[pos] == b'\n' {
                line_start = true;
            }
            pos += 1;
            continue;
        }
        if line_start {
            let mut p = pos;
            while p < bytes.len() && (bytes[p] == b' ' || bytes[p] == b'\t') {
                p += 1;
            }
            if bytes.get(p) == Some(&b'#') {
                lex_chunk(text, chunk_start, pos, &mut out);
                // The directive runs to the end of the line, with `\`
                // continuations.
                let mut end = p;
                loop {
                    while end < bytes.len() && bytes[end] != b'\n' {
                        end += 1;
                    }
                    let line = &text[..end];
                    if line.trim_end_matches(['\r', ' ', '\t']).ends_with('\\') && end < bytes.len()
                    {
                        end += 1;
                        continue;
                    }
                    break;
                }
                let newlines = blank_line_before(text, pos);
                out.push(Spaced {
                    piece: Piece::Directive(text[p..end].trim_end_matches(['\r', ' ', '\t'])),
                    newlines,
                    spaced: true,
                });
                pos = end;
                chunk_start = end;
                line_start = false;
                continue;
            }
            line_start = false;
        }
        match bytes[pos] {
            b'\n' => line_start = true,
            b'/' if bytes.get(pos + 1) == Some(&b'*') => {
                in_comment = true;
                pos += 2;
                continue;
            }
            b'/' if bytes.get(pos + 1) == Some(&b'/') => {
                while pos < bytes.len() && bytes[pos] != b'\n' {
                    pos += 1;
                }
                continue;
            }
            _ => {}
        }
        pos += 1;
    }
    lex_chunk(text, chunk_start, bytes.len(), &mut out);
    out
}

/// 2 if a blank line comes before the line starting at `line_start`, else 1.
fn blank_line_before(text: &str, line_start: usize) -> usize {
    let before = &text[..line_start];
    let before = before.strip_suffix('\n').unwrap_or(before);
    let trimmed = before.trim_end_matches([' ', '\t', '\r']);
    if trimmed.ends_with('\n') {
        2
    } else {
        1
    }
}

/// Lexes `text[start..end]` (no directives in it) into comments and tokens.
fn lex_chunk<'a>(text: &'a str, start: usize, end: usize, out: &mut Vec<Spaced<'a>>) {
    let chunk = &text[start..end];
    let mut lexer = Lexer::new(chunk, LexOptions { cpp: true });
    let mut tokens = Vec::new();
    loop {
        let t = lexer.next_token();
        if t.kind == TokenKind::Eof {
            break;
        }
        tokens.push(t);
    }
    let mut items: Vec<(usize, usize, Option<TokenKind>)> = tokens
        .iter()
        .map(|t| (t.span.start as usize, t.span.end as usize, Some(t.kind)))
        .chain(
            lexer
                .comments
                .iter()
                .map(|c| (c.start as usize, c.end as usize, None)),
        )
        .collect();
    items.sort_by_key(|i| i.0);
    let mut last = 0;
    for (s, e, kind) in items {
        let gap = &chunk[last..s];
        let piece_text = &chunk[s..e];
        let piece = match kind {
            Some(k) => Piece::Token(piece_text, k),
            None => Piece::Comment(piece_text.trim_end_matches(['\r', '\n'])),
        };
        out.push(Spaced {
            piece,
            newlines: gap.matches('\n').count(),
            // A chunk after a directive starts after a newline.
            spaced: !gap.is_empty() || (last == 0 && start > 0),
        });
        last = e;
    }
}

/// Keywords that start an item (LANGUAGE.md §5, §12).
fn starts_item(k: Keyword) -> bool {
    use Keyword as K;
    matches!(
        k.canonical(),
        K::Eyep
            | K::Lookp
            | K::Up
            | K::Fov
            | K::Aperture
            | K::Focaldist
            | K::Eyesep
            | K::Screen
            | K::Window
            | K::Crop
            | K::Sample
            | K::Filter
            | K::Contrast
            | K::Cutoff
            | K::Maxdepth
            | K::Background
            | K::Outfile
            | K::Report
            | K::Shadowtransp
            | K::Frames
            | K::Starttime
            | K::Shutter
            | K::Framelength
            | K::Light
            | K::Surface
            | K::Applysurf
            | K::Name
            | K::Define
            | K::Print
            | K::Atmosphere
            | K::Sphere
            | K::Box
            | K::Torus
            | K::Blob
            | K::Cylinder
            | K::Cone
            | K::Disc
            | K::Plane
            | K::Triangle
            | K::Triangleuv
            | K::Poly
            | K::Heightfield
            | K::List
            | K::Grid
            | K::Union
            | K::Intersect
            | K::Difference
            | K::Object
            | K::End
    )
}

fn is_aggregate(k: Keyword) -> bool {
    matches!(
        k,
        Keyword::List | Keyword::Grid | Keyword::Union | Keyword::Intersect | Keyword::Difference
    )
}

/// Formats `.ray` text; see the module documentation.
pub fn format_text(text: &str, options: &FormatOptions) -> String {
    let pieces = pieces(text);
    let mut out = String::with_capacity(text.len() + text.len() / 8);
    let mut depth: usize = 0;
    // An aggregate head was read: its members go one level deeper.
    let mut open_pending = false;
    // The line being built is a continuation (texture) line.
    let mut line_open = false;
    let mut paren: usize = 0;
    // The last two significant tokens, to see `name NAME <object>` and
    // `filter box`.
    let mut prev: Option<(&str, TokenKind)> = None;
    let mut prev2: Option<(&str, TokenKind)> = None;
    let mut blank_pending = false;
    let mut at_start = true;
    let mut after_line_comment = false;
    // The last token was a sign (a unary `-` or `+`): the next is glued.
    let mut after_sign = false;
    let newline = |out: &mut String, blank: bool| {
        while out.ends_with(' ') {
            out.pop();
        }
        if !out.is_empty() && !out.ends_with('\n') {
            out.push('\n');
        }
        if blank && !out.is_empty() && !out.ends_with("\n\n") {
            out.push('\n');
        }
    };
    let indent = |out: &mut String, depth: usize| {
        for _ in 0..depth {
            out.push_str(options.indent);
        }
    };
    for sp in &pieces {
        if sp.newlines >= 2 && !at_start {
            blank_pending = true;
        }
        match &sp.piece {
            Piece::Directive(d) => {
                newline(&mut out, blank_pending);
                blank_pending = false;
                out.push_str(d);
                out.push('\n');
                line_open = false;
                after_line_comment = false;
                at_start = false;
            }
            Piece::Comment(c) => {
                if sp.newlines > 0 || at_start || after_line_comment || !line_open {
                    newline(&mut out, blank_pending);
                    blank_pending = false;
                    let d = if open_pending { depth + 1 } else { depth };
                    indent(&mut out, d);
                } else if !out.ends_with(' ') && !out.ends_with('(') {
                    out.push(' ');
                }
                out.push_str(c);
                // After a comment on its own line, what follows starts a
                // line of its own (a continued item one level deeper).
                line_open = sp.newlines == 0 && !at_start;
                after_line_comment = c.starts_with("//");
                if after_line_comment {
                    out.push('\n');
                    line_open = false;
                }
                at_start = false;
            }
            Piece::Token(t, kind) => {
                let keyword = match kind {
                    TokenKind::Keyword(k) => Some(*k),
                    _ => None,
                };
                let continues_name = matches!(prev2, Some((_, TokenKind::Keyword(Keyword::Name))))
                    && matches!(prev, Some((_, TokenKind::Ident)));
                let after_filter = matches!(prev, Some((_, TokenKind::Keyword(Keyword::Filter))));
                let new_item = paren == 0
                    && keyword.is_some_and(starts_item)
                    && !continues_name
                    && !after_filter;
                let texture = paren == 0 && keyword == Some(Keyword::Texture);
                if new_item {
                    if keyword == Some(Keyword::End) {
                        if open_pending {
                            open_pending = false;
                        } else {
                            depth = depth.saturating_sub(1);
                        }
                    } else if open_pending {
                        depth += 1;
                        open_pending = false;
                    }
                    newline(&mut out, blank_pending);
                    blank_pending = false;
                    indent(&mut out, depth);
                    line_open = true;
                } else if texture {
                    newline(&mut out, false);
                    blank_pending = false;
                    indent(&mut out, depth + 1);
                    line_open = true;
                } else if !line_open || after_line_comment {
                    // Something that is no item start at the start of a
                    // line (arguments continued): keep it on its own line,
                    // one level deeper.
                    newline(&mut out, blank_pending);
                    blank_pending = false;
                    indent(&mut out, depth + usize::from(!at_start));
                    line_open = true;
                } else {
                    let glue = (after_sign
                        && !matches!(kind, TokenKind::Punct(b'-') | TokenKind::Punct(b'+')))
                        || out.ends_with('(')
                        || matches!(kind, TokenKind::Punct(b')') | TokenKind::Punct(b','))
                        || (matches!(kind, TokenKind::Punct(b'('))
                            && !sp.spaced
                            && matches!(prev, Some((_, TokenKind::Ident))));
                    if !glue && !out.ends_with(' ') {
                        out.push(' ');
                    }
                    // A blank line inside an item is not kept.
                    blank_pending = false;
                }
                out.push_str(t);
                if keyword.is_some_and(is_aggregate) && paren == 0 {
                    open_pending = true;
                }
                match kind {
                    TokenKind::Punct(b'(') => paren += 1,
                    TokenKind::Punct(b')') => paren = paren.saturating_sub(1),
                    _ => {}
                }
                after_line_comment = false;
                // Outside parentheses a `-` or `+` can only be a sign;
                // inside, it is one unless it follows an operand.
                after_sign = matches!(kind, TokenKind::Punct(b'-') | TokenKind::Punct(b'+'))
                    && (paren == 0
                        || !matches!(
                            prev,
                            Some((
                                _,
                                TokenKind::Number | TokenKind::Ident | TokenKind::Punct(b')')
                            ))
                        ));
                prev2 = prev;
                prev = Some((t, *kind));
                at_start = false;
            }
        }
    }
    newline(&mut out, false);
    out
}
