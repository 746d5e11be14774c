//! Parsing and lowering on two threads for large units.
//!
//! The parser runs on a scoped thread and sends its events in batches
//! through a bounded channel; this thread lowers them in order. The events
//! and their order are exactly those of the sequential path, so the scene is
//! the same; only the parser's and the lowerer's diagnostics are collected
//! in separate lists (as they are anyway, see [`super::lower_unit`]).

use std::sync::mpsc::{sync_channel, SyncSender};

use super::Lowerer;
use crate::diagnostic::Diagnostics;
use crate::span::{SourceUnit, Span};
use crate::syntax::ast::{AggregateHead, AggregateTail, Item};
use crate::syntax::lexer::LexOptions;
use crate::syntax::parser::{parse, Sink};

/// Items per batch: large enough to make the channel cost negligible,
/// small enough to keep the lowerer busy early.
const BATCH: usize = 256;
/// Batches in flight: bounds the memory the parser can run ahead with.
const IN_FLIGHT: usize = 16;

// Nearly every event is an item; boxing it would cost an allocation each.
#[allow(clippy::large_enum_variant)]
enum Event {
    Item(Item),
    Begin(AggregateHead),
    End(AggregateTail),
}

/// The parser side: collects events into batches.
struct Batcher {
    batch: Vec<Event>,
    tx: SyncSender<Vec<Event>>,
    /// The receiver is gone (the lowering thread stopped): drop events.
    closed: bool,
}

impl Batcher {
    fn push(&mut self, e: Event) {
        self.batch.push(e);
        if self.batch.len() >= BATCH {
            self.flush();
        }
    }

    fn flush(&mut self) {
        if self.batch.is_empty() || self.closed {
            self.batch.clear();
            return;
        }
        let batch = std::mem::replace(&mut self.batch, Vec::with_capacity(BATCH));
        if self.tx.send(batch).is_err() {
            self.closed = true;
        }
    }
}

impl Sink for Batcher {
    fn item(&mut self, item: Item) {
        self.push(Event::Item(item));
    }
    fn begin_aggregate(&mut self, head: AggregateHead) {
        self.push(Event::Begin(head));
    }
    fn end_aggregate(&mut self, tail: AggregateTail) {
        self.push(Event::End(tail));
    }
}

/// Parses `unit` on a second thread, lowering its events here. Returns the
/// comment spans; parser diagnostics go to `diags`.
pub(super) fn parse_and_lower(
    unit: &SourceUnit,
    lex: LexOptions,
    lowerer: &mut Lowerer,
    diags: &mut Diagnostics,
) -> Vec<Span> {
    let (tx, rx) = sync_channel::<Vec<Event>>(IN_FLIGHT);
    let mut parse_diags = Diagnostics::with_cap(diags.cap());
    let comments = std::thread::scope(|scope| {
        let parser = scope.spawn(|| {
            let mut sink = Batcher {
                batch: Vec::with_capacity(BATCH),
                tx,
                closed: false,
            };
            let comments = parse(unit, lex, &mut sink, &mut parse_diags);
            sink.flush();
            comments
        });
        for batch in rx {
            for event in batch {
                match event {
                    Event::Item(item) => lowerer.item(item),
                    Event::Begin(head) => lowerer.begin_aggregate(head),
                    Event::End(tail) => lowerer.end_aggregate(tail),
                }
            }
        }
        match parser.join() {
            Ok(comments) => comments,
            // A panic in the parser is a bug; let it surface as one.
            Err(panic) => std::panic::resume_unwind(panic),
        }
    });
    diags.extend(parse_diags);
    comments
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use crate::diagnostic::Diagnostics;
    use crate::lower::{lower_unit_with, LowerOptions};
    use crate::scene::dump::write_dump;
    use crate::span::SourceUnit;
    use crate::syntax::lexer::LexOptions;

    #[test]
    fn pipeline_gives_the_sequential_scene() {
        let mut text = String::from("surface s diffuse 1 0 0\nname n list sphere 1 0 0 0 end\n");
        for i in 0..3000 {
            text.push_str(&format!(
                "sphere s {} {} 0 0\nlist box 0 0 0 1 1 {} object n translate {i} 0 0 end\nsphere 0 0 0 0\nfoo\n",
                1 + i % 7,
                i,
                1 + i % 3
            ));
        }
        let run = |min: usize| {
            let unit = Arc::new(SourceUnit::from_text("p.ray", &text));
            let mut diags = Diagnostics::new();
            let scene = lower_unit_with(
                unit,
                LexOptions::default(),
                &LowerOptions::default(),
                &mut diags,
                min,
            );
            let mut out = Vec::new();
            write_dump(&scene, &mut out).unwrap();
            let codes: Vec<_> = diags
                .iter()
                .map(|d| (d.code.code, d.message.clone()))
                .collect();
            (out, codes, diags.error_count(), diags.warning_count())
        };
        let sequential = run(usize::MAX);
        let pipelined = run(0);
        assert!(sequential.2 > 0 && sequential.3 > 0);
        assert_eq!(sequential, pipelined);
    }
}
