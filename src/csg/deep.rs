//! `rayshade lint --deep`: the Manifold checks of every CSG node, with spans.
