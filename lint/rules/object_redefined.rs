//! ## What it does
//! Reports a `name` that defines an object name again.
//!
//! ## Why is this bad?
//! Redefining an object is silent in the reference: later `object`
//! references get the new definition, earlier ones keep the old
//! (docs/language.md#namespaces). That is sometimes intended (generated scenes reuse
//! names), so this is only info; but a copied block whose name was not
//! changed replaces an object unnoticed.
//!
//! ## Example
//! ```text
//! name leg box 0 0 0 .1 .1 1
//! name leg box 1 0 0 1.1 .1 1     /* meant `leg2` */
//! ```
//!
//! ## What to do
//! Give the second object its own name, or remove the first definition if
//! it is replaced on purpose.
//!
//! ## Fix safety
//! No fix.

use std::collections::HashMap;

use crate::lint::code;
use crate::lint::context::Checker;

const MAX_REPORTS: usize = 20;

pub(crate) fn scene(cx: &mut Checker) {
    let mut first: HashMap<&str, usize> = HashMap::new();
    let mut count = 0;
    for (i, o) in cx.scene.objects.iter().enumerate() {
        match first.get(&*o.name) {
            None => {
                first.insert(&o.name, i);
            }
            Some(&j) => {
                count += 1;
                if count > MAX_REPORTS {
                    continue;
                }
                let earlier = cx.scene.objects[j].name_span;
                let mut d = cx.diag(
                    code::OBJECT_REDEFINED,
                    format!("object `{}` is defined again", o.name),
                    o.name_span,
                    "redefined here",
                );
                d = cx.label(d, earlier, "first defined here").with_help(
                    "later `object` references get this definition, earlier ones the first; rename \
                     one if both are meant",
                );
                cx.push(d);
            }
        }
    }
}
