//! Rendering diagnostics (STUB).
