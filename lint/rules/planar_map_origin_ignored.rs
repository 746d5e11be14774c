//! ## What it does
//! Finds `map planar` mappings (of `image` and `stripe` textures) whose
//! origin is not the origin.
//!
//! ## Why is this bad?
//! The reference drops the translation part when it applies a planar
//! mapping, so the origin has no effect (docs/language.md#mappings, a reference
//! bug): the image stays where it would be for origin 0 0 0. Move the
//! texture with a `translate` after it instead, which works in both.
//!
//! ## Example
//! ```text
//! texture image wall.rle map planar 5 0 0  0 0 1  1 0 0
//! ```
//! Use instead:
//! ```text
//! texture image wall.rle map planar 0 0 0  0 0 1  1 0 0 translate 5 0 0
//! ```
//!
//! ## Fix safety
//! No fix.

use crate::lint::code;
use crate::lint::context::Checker;
use crate::scene::texture::{MapKind, Mapping};
use crate::scene::{Node, TextureKind};

pub(crate) fn node(cx: &mut Checker, node: &Node) {
    for t in node.textures.iter() {
        let mapping: Option<&Mapping> = match &t.kind {
            TextureKind::Image(img) => Some(&img.mapping),
            TextureKind::Stripe { mapping, .. } => Some(mapping),
            _ => None,
        };
        let Some(m) = mapping else { continue };
        let (MapKind::Planar, Some(v)) = (m.kind, &m.vectors) else {
            continue;
        };
        if v[0] == glam::DVec3::ZERO {
            continue;
        }
        let d = cx
            .diag(
                code::PLANAR_MAP_ORIGIN_IGNORED,
                "the origin of a planar mapping has no effect in the reference",
                m.span.unwrap_or(t.span),
                "origin ignored",
            )
            .with_help(
                "the reference drops the mapping's translation; write origin 0 0 0 and move the \
                 texture with `translate` after it",
            );
        cx.push(d);
    }
}
