//! ## What it does
//! Finds textures whose transform list mixes a time-varying step with
//! other steps.
//!
//! ## Why is this bad?
//! Object transforms apply in the order written. For a texture whose list
//! has a time-dependent step, the reference applies the list in *reverse*
//! order of groups — each time-dependent step is a group, each run of
//! constant steps another (docs/language.md#transforms, a reference bug): `scale 2 2 2
//! translate (linear(0,1,1,1)) 0 0` places the texture like `translate
//! … scale 2 2 2`. Renderers that follow the written order show something
//! else.
//!
//! ## Example
//! ```text
//! sphere 1 0 0 0 texture checker red scale 2 2 2 translate (linear(0, 0, 1, 2)) 0 0
//! ```
//! Put the animated step on an enclosing object, or write a single step.
//!
//! ## What to do
//! Write the steps of an animated texture in the order the reference applies
//! them (reversed by groups), or avoid mixing constant and time-dependent
//! steps in one texture: move the constant ones to the object.
//!
//! ## Fix safety
//! No fix.

use crate::lint::code;
use crate::lint::context::Checker;
use crate::scene::Node;

pub(crate) fn node(cx: &mut Checker, node: &Node) {
    for t in node.textures.iter() {
        if t.transforms.len() < 2 || !t.transforms.iter().any(|s| s.is_animated()) {
            continue;
        }
        let mut groups = 0;
        let mut prev_const = false;
        for s in t.transforms.iter() {
            if s.is_animated() {
                groups += 1;
                prev_const = false;
            } else {
                if !prev_const {
                    groups += 1;
                }
                prev_const = true;
            }
        }
        if groups < 2 {
            continue;
        }
        cx.push_on_transforms(
            code::ANIMATED_TEXTURE_TRANSFORM_ORDER,
            &t.transforms,
            "the reference applies these texture transforms in reverse order",
            format!("{groups} groups, applied last to first"),
            "with a time-varying step, the reference reverses a texture's transform groups; put \
             the animation on the object, or keep one step",
        );
    }
}
