//! `rayshade check --dump`: the scene model as JSON.
//!
//! The format is documented in `docs/dump-format.md`. It is the model's
//! serde form with spans written as `"file:line:column"`, wrapped in an
//! envelope with a format version and summary counts.

use serde::Serialize;

use super::Scene;
use crate::span::with_span_context;

/// Version of the dump format; bumped on any incompatible change.
pub const DUMP_FORMAT_VERSION: u32 = 1;

#[derive(Serialize)]
struct Counts {
    primitives: std::collections::BTreeMap<&'static str, usize>,
    nodes: usize,
    world: usize,
    named_objects: usize,
    /// Surfaces in the arena, the default surface excluded.
    surfaces: usize,
    named_surfaces: usize,
    lights: usize,
    dropped: usize,
}

#[derive(Serialize)]
struct Envelope<'a> {
    format: &'static str,
    version: u32,
    file: &'a str,
    counts: Counts,
    scene: &'a Scene,
}

/// Summary counts of a scene, as the dump's `counts` object has them.
pub fn counts_json(scene: &Scene) -> serde_json::Value {
    serde_json::to_value(counts(scene)).unwrap_or(serde_json::Value::Null)
}

fn counts(scene: &Scene) -> Counts {
    Counts {
        primitives: scene.primitive_counts().into_iter().collect(),
        nodes: scene.nodes.len(),
        world: scene.world.len(),
        named_objects: scene.objects.len(),
        surfaces: scene.surfaces.len() - 1,
        named_surfaces: scene.surfaces.iter().filter(|s| s.name.is_some()).count(),
        lights: scene.lights.len(),
        dropped: scene.dropped.len(),
    }
}

/// Writes the dump of a scene as pretty-printed JSON.
pub fn write_dump(scene: &Scene, out: &mut dyn std::io::Write) -> std::io::Result<()> {
    let file = scene
        .source
        .map
        .files
        .first()
        .map(|f| f.name.to_string())
        .unwrap_or_default();
    let envelope = Envelope {
        format: "rayshade-scene",
        version: DUMP_FORMAT_VERSION,
        file: &file,
        counts: counts(scene),
        scene,
    };
    with_span_context(&scene.source, || {
        // `from` keeps the kind of a write error (`BrokenPipe` stays one).
        serde_json::to_writer_pretty(&mut *out, &envelope).map_err(std::io::Error::from)
    })?;
    writeln!(out)
}
