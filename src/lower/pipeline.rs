//! Parsing and lowering on two threads for large units.
//!
//! The parser runs on a scoped thread and sends its events in batches
//! through a bounded channel; this thread lowers them in order and sends
//! the emptied batches back for reuse (allocating and freeing a batch per
//! 256 items made the allocator hand memory back to the kernel and fault it
//! in again: about half the page faults of a million-sphere load). The events
//! and their order are exactly those of the sequential path, so the scene is
//! the same; only the parser's and the lowerer's diagnostics are collected
//! in separate lists (as they are anyway, see [`super::lower_unit`]).

use std::sync::mpsc::{sync_channel, Receiver, SyncSender};

use super::Lowerer;
use crate::diagnostic::{codes, Diagnostic, Diagnostics, Locator};
use crate::huge_pages::Prefault;
use crate::span::{SourceUnit, Span};
use crate::syntax::ast::{AggregateHead, AggregateTail, Item, Name};
use crate::syntax::lexer::LexOptions;
use crate::syntax::parser::{
    parse_unit, parse_with_prescan, plain_split_point, read_plain_run, ParseOptions, Parsed,
    PlainPrimitive, PlainRun, Sink,
};
use crate::syntax::token::Keyword;

/// Items per batch: large enough to make the channel cost negligible (with
/// 256, a million spheres made 6,400 context switches, about 5% of the CPU
/// time), small enough to keep the lowerer busy early.
const BATCH: usize = 1024;
/// Batches in flight: bounds the memory the parser can run ahead with.
const IN_FLIGHT: usize = 8;

/// Items and aggregate heads and tails are boxed: in the large scenes this
/// path is for nearly every event is a [`Event::Plain`], and an unboxed
/// `Item` would make every event (and every batch) several times larger.
enum Event {
    Item(Box<Item>),
    Begin(Box<AggregateHead>),
    End(Box<AggregateTail>),
    /// A run read ahead ([`Sink::plain_run`]), lowered here as it is: not
    /// copied into batches by the parser thread.
    Run(Box<PlainRun>),
    /// A [`PlainPrimitive`] whose numbers are `numbers[start..end]` of the
    /// batch.
    Plain {
        keyword: Keyword,
        keyword_span: Span,
        surface: Option<Name>,
        span: Span,
        start: usize,
        end: usize,
    },
}

#[derive(Default)]
struct Batch {
    events: Vec<Event>,
    numbers: Vec<(f64, Span)>,
}

/// The parser side: collects events into batches.
struct Batcher {
    batch: Batch,
    tx: SyncSender<Batch>,
    /// Emptied batches coming back from the lowering thread.
    recycled: Receiver<Batch>,
    /// The receiver is gone (the lowering thread stopped): drop events.
    closed: bool,
}

impl Batcher {
    fn push(&mut self, e: Event) {
        self.batch.events.push(e);
        if self.batch.events.len() >= BATCH {
            self.flush();
        }
    }

    fn flush(&mut self) {
        if self.batch.events.is_empty() || self.closed {
            self.batch.events.clear();
            self.batch.numbers.clear();
            return;
        }
        let next = self.recycled.try_recv().unwrap_or_else(|_| Batch {
            events: Vec::with_capacity(BATCH),
            numbers: Vec::with_capacity(BATCH * 8),
        });
        let batch = std::mem::replace(&mut self.batch, next);
        if self.tx.send(batch).is_err() {
            self.closed = true;
        }
    }
}

impl Sink for Batcher {
    fn item(&mut self, item: Item) {
        self.push(Event::Item(Box::new(item)));
    }
    fn begin_aggregate(&mut self, head: AggregateHead) {
        self.push(Event::Begin(Box::new(head)));
    }
    fn end_aggregate(&mut self, tail: AggregateTail) {
        self.push(Event::End(Box::new(tail)));
    }
    fn plain_run(&mut self, run: PlainRun) {
        self.flush();
        self.push(Event::Run(Box::new(run)));
        self.flush();
    }
    fn plain_primitive(&mut self, p: &PlainPrimitive<'_>) {
        let start = self.batch.numbers.len();
        self.batch.numbers.extend_from_slice(p.numbers);
        self.push(Event::Plain {
            keyword: p.keyword,
            keyword_span: p.keyword_span,
            surface: p.surface,
            span: p.span,
            start,
            end: self.batch.numbers.len(),
        });
    }
}

/// The lowerer as the parser's sink, noting the parts of items the lint
/// rules edit ([`crate::syntax::parts`]) on the way: the sequential path's
/// twin of what [`parse_and_lower`] does with each event.
pub(super) struct NotingParts<'a>(pub &'a mut Lowerer);

impl Sink for NotingParts<'_> {
    fn item(&mut self, item: Item) {
        self.0.scene.item_parts.note_item(&item);
        self.0.item(item);
    }
    fn begin_aggregate(&mut self, head: AggregateHead) {
        self.0.scene.item_parts.note_head(&head);
        self.0.begin_aggregate(head);
    }
    fn end_aggregate(&mut self, tail: AggregateTail) {
        self.0.end_aggregate(tail);
    }
    fn plain_primitive(&mut self, p: &PlainPrimitive<'_>) {
        self.0.scene.item_parts.note_plain(p);
        Sink::plain_primitive(self.0, p);
    }
    fn plain_run(&mut self, run: PlainRun) {
        self.0.scene.item_parts.note_run(&run);
        Sink::plain_run(self.0, run);
    }
}

/// Parses `unit` on a second thread, lowering its events here; parser
/// diagnostics go to `diags`. A repairing parse (`missing_ends`) reads no
/// run ahead: it may close aggregates between any two items.
pub(super) fn parse_and_lower(
    unit: &SourceUnit,
    options: ParseOptions,
    lowerer: &mut Lowerer,
    diags: &mut Diagnostics,
    prescan: bool,
) -> Parsed {
    let lex = options.lex;
    let prescan = prescan && options.missing_ends == 0;
    let (tx, rx) = sync_channel::<Batch>(IN_FLIGHT);
    // Room for every batch there is, so that sending one back never blocks.
    let (give_back, recycled) = sync_channel::<Batch>(IN_FLIGHT + 2);
    let mut parse_diags = Diagnostics::with_cap(diags.cap());
    let parsed = std::thread::scope(|scope| {
        // For very large units a third thread reads the second half's run
        // of plain primitives ahead, while the parser does the first half.
        let split = prescan
            .then(|| plain_split_point(&unit.text, unit.text.len() / 2, 1 << 20))
            .flatten();
        let prescan = split.map(|start| (start, scope.spawn(move || read_ahead(unit, lex, start))));
        let parser = scope.spawn(|| {
            let mut sink = Batcher {
                batch: Batch::default(),
                tx,
                recycled,
                closed: false,
            };
            let parsed = match prescan {
                Some((start, handle)) => {
                    let mut handle = Some(handle);
                    let mut panicked = None;
                    // An empty run makes the parser read that half itself:
                    // the scene is whole either way, but a panic is a bug
                    // and is said (RS099), not swallowed.
                    let mut read = || match handle.take().map(|h| h.join()) {
                        Some(Ok(run)) => run,
                        Some(Err(panic)) => {
                            panicked = Some(panic_message(panic.as_ref()));
                            PlainRun::default()
                        }
                        None => PlainRun::default(),
                    };
                    let parsed = parse_with_prescan(
                        unit,
                        lex,
                        &mut sink,
                        &mut parse_diags,
                        start,
                        &mut read,
                    );
                    if let Some(message) = panicked {
                        parse_diags.push(prescan_panic(unit, start, &message));
                    }
                    parsed
                }
                None => parse_unit(unit, options, &mut sink, &mut parse_diags),
            };
            sink.flush();
            parsed
        });
        for mut batch in rx {
            for event in batch.events.drain(..) {
                let parts = &mut lowerer.scene.item_parts;
                match event {
                    Event::Item(item) => {
                        parts.note_item(&item);
                        lowerer.item(*item)
                    }
                    Event::Begin(head) => {
                        parts.note_head(&head);
                        lowerer.begin_aggregate(*head)
                    }
                    Event::End(tail) => lowerer.end_aggregate(*tail),
                    Event::Run(run) => {
                        parts.note_run(&run);
                        // The nodes of the run, reserved at once and faulted
                        // in by a helper ahead of this thread: from here on
                        // this thread often runs alone.
                        let nodes = &mut lowerer.scene.nodes;
                        nodes.reserve(run.records.len());
                        let prefault = Prefault::spare(nodes, run.records.len());
                        let helper = scope.spawn(move || prefault.run());
                        lowerer.plain_run(*run);
                        // Joined before the arena can grow again.
                        let _ = helper.join();
                    }
                    Event::Plain {
                        keyword,
                        keyword_span,
                        surface,
                        span,
                        start,
                        end,
                    } => {
                        let p = PlainPrimitive {
                            keyword,
                            keyword_span,
                            surface,
                            numbers: batch.numbers.get(start..end).unwrap_or(&[]),
                            span,
                        };
                        parts.note_plain(&p);
                        Sink::plain_primitive(lowerer, &p)
                    }
                }
            }
            batch.numbers.clear();
            // The parser may be done and gone: then the batch is just freed.
            let _ = give_back.try_send(batch);
        }
        match parser.join() {
            Ok(parsed) => parsed,
            // A panic in the parser is a bug; let it surface as one.
            Err(panic) => std::panic::resume_unwind(panic),
        }
    });
    diags.extend(parse_diags);
    parsed
}

/// The text of a panic's payload (`panic!` with a literal or a format).
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".to_string())
}

/// The internal-error diagnostic for a panicked read-ahead thread, at the
/// place it started reading.
fn prescan_panic(unit: &SourceUnit, start: u32, message: &str) -> Diagnostic {
    Locator::new(&unit.map).label(
        Diagnostic::new(
            codes::INTERNAL_ERROR,
            format!("internal error: the read-ahead of the second half panicked: {message}"),
        )
        .with_help(
            "this is a bug in rayshade; the file was read again on one thread, so the \
             result is complete. Please report it with the file",
        ),
        Span::point(start),
        Some("the read-ahead started here".to_string()),
    )
}

/// Under test, a unit named [`INJECT_PRESCAN_PANIC`] makes the read-ahead
/// thread panic (a hook for the test of the diagnostic above).
#[cfg(test)]
pub(crate) const INJECT_PRESCAN_PANIC: &str = "<inject-prescan-panic>";

/// [`read_plain_run`], with the test hook.
fn read_ahead(unit: &SourceUnit, lex: LexOptions, start: u32) -> PlainRun {
    #[cfg(test)]
    if unit
        .map
        .files
        .first()
        .is_some_and(|f| &*f.name == INJECT_PRESCAN_PANIC)
    {
        panic!("injected for the test");
    }
    read_plain_run(unit, lex, start)
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use crate::diagnostic::Diagnostics;
    use crate::lower::{lower_unit_with, LowerOptions, Threads};
    use crate::scene::dump::write_dump;
    use crate::span::SourceUnit;
    use crate::syntax::lexer::LexOptions;

    /// The dump of the scene, the diagnostics (code, message, primary
    /// place) and the counts of errors and warnings.
    type Lowered = (
        Vec<u8>,
        Vec<(&'static str, String, Option<u32>)>,
        usize,
        usize,
    );

    fn lower_as(text: &str, threads: Threads) -> Lowered {
        lower_named("p.ray", text, threads)
    }

    fn lower_named(name: &str, text: &str, threads: Threads) -> Lowered {
        let unit = Arc::new(SourceUnit::from_text(name, text));
        let mut diags = Diagnostics::new();
        let scene = lower_unit_with(
            unit,
            LexOptions::default(),
            &LowerOptions::default(),
            &mut diags,
            threads,
        );
        let mut out = Vec::new();
        write_dump(&scene, &mut out).unwrap();
        let codes: Vec<_> = diags
            .iter()
            .map(|d| (d.code.code, d.message.clone(), d.primary().map(|s| s.start)))
            .collect();
        (out, codes, diags.error_count(), diags.warning_count())
    }

    const PIPELINED: Threads = Threads {
        pipeline_min_bytes: 0,
        prescan_min_bytes: usize::MAX,
    };
    const PRESCANNED: Threads = Threads {
        pipeline_min_bytes: 0,
        prescan_min_bytes: 0,
    };

    #[test]
    fn a_repaired_unit_is_the_same_on_every_thread_layout() {
        // An aggregate left open (read again to place its `end`), then a
        // plain run the read-ahead splits.
        let mut text =
            String::from("name n list\n  grid 2 2 2\n    sphere 1 0 0 0\n  sphere 1 0 0 1\nend\n");
        for i in 0..3000 {
            text.push_str(&format!("sphere 1 {i} 0 0\n"));
        }
        text.push_str("object n\neyep 0 -10 0\n");
        let sequential = lower_as(&text, Threads::SEQUENTIAL);
        let found: Vec<_> = sequential.1.iter().map(|d| (d.0, d.2)).collect();
        assert_eq!(found, vec![("RS013", Some(14))]);
        assert!(lower_as(&text, PIPELINED) == sequential);
        assert!(lower_as(&text, PRESCANNED) == sequential);
    }

    #[test]
    fn a_panicking_read_ahead_is_an_internal_error_and_the_scene_is_whole() {
        let mut text = String::from("surface s diffuse 1 0 0\n");
        for i in 0..3000 {
            text.push_str(&format!("sphere s 1 {i} 0 0\n"));
        }
        let name = super::INJECT_PRESCAN_PANIC;
        let sequential = lower_named(name, &text, Threads::SEQUENTIAL);
        assert!(sequential.1.is_empty(), "{:?}", sequential.1);
        let (dump, diags, errors, warnings) = lower_named(name, &text, PRESCANNED);
        assert_eq!(dump, sequential.0);
        assert_eq!((errors, warnings), (0, 1));
        assert_eq!(diags.len(), 1);
        assert_eq!(diags[0].0, "RS099");
        assert!(
            diags[0].1.contains("injected for the test"),
            "{}",
            diags[0].1
        );
        // Without the hook the same text reads ahead quietly.
        assert_eq!(lower_as(&text, PRESCANNED).1, Vec::new());
    }

    #[test]
    fn pipeline_gives_the_sequential_scene() {
        let mut text = String::from("surface s diffuse 1 0 0\nname n list sphere 1 0 0 0 end\n");
        for i in 0..1500 {
            text.push_str(&format!(
                "sphere s {} {} 0 0\nlist box 0 0 0 1 1 {} object n translate {i} 0 0 end\nsphere 0 0 0 0\nfoo\n",
                1 + i % 7,
                i,
                1 + i % 3
            ));
        }
        for i in 0..2000 {
            text.push_str(&format!(
                "sphere s {} {i} 0 0\nbox 0 0 0 1 {} 1\n",
                1 + i % 5,
                1 + i % 4
            ));
        }
        for i in 0..1500 {
            text.push_str(&format!(
                "sphere s {} {} 0 0\nlist box 0 0 0 1 1 {} object n translate {i} 0 0 end\nsphere 0 0 0 0\nfoo\n",
                1 + i % 7,
                i,
                1 + i % 3
            ));
        }
        // The read-ahead split must land in the plain block in the middle.
        let split = crate::syntax::parser::plain_split_point(&text, text.len() / 2, 1 << 20);
        assert!(split
            .is_some_and(|s| text[s as usize..].starts_with("sphere s")
                || text[s as usize..].starts_with("box")));
        let run = |threads: Threads| lower_as(&text, threads);
        let sequential = run(Threads::SEQUENTIAL);
        let pipelined = run(PIPELINED);
        let prescanned = run(PRESCANNED);
        assert!(sequential.2 > 0 && sequential.3 > 0);
        assert_eq!(sequential, pipelined);
        assert_eq!(sequential, prescanned);
    }
}

#[cfg(test)]
mod plain_tests {
    use std::sync::Arc;

    use crate::diagnostic::Diagnostics;
    use crate::lower::{LowerOptions, Lowerer};
    use crate::scene::dump::write_dump;
    use crate::span::SourceUnit;
    use crate::syntax::ast::{AggregateHead, AggregateTail, Item};
    use crate::syntax::lexer::LexOptions;
    use crate::syntax::parser::{parse, Sink};

    /// Forwards to a lowerer but takes the default `plain_primitive`, i.e.
    /// the ordinary item the general parser would build.
    struct ViaItems<'a>(&'a mut Lowerer);

    impl Sink for ViaItems<'_> {
        fn item(&mut self, item: Item) {
            self.0.item(item);
        }
        fn begin_aggregate(&mut self, head: AggregateHead) {
            self.0.begin_aggregate(head);
        }
        fn end_aggregate(&mut self, tail: AggregateTail) {
            self.0.end_aggregate(tail);
        }
    }

    #[test]
    fn plain_primitives_lower_like_items() {
        let text = "surface s diffuse 1 0 0\napplysurf diffuse 0 1 0\n\
            sphere 1 0 0 0 sphere s 0 0 0 0 box 0 0 0 1 1 0 box s 0 0 0 1 1 1\n\
            cone 1 0 0 0 1 0 0 1 cone 1 0 0 0 0.5 0 0 1 cylinder -1 0 0 0 0 0 1\n\
            torus 2 0.5 0 0 0 0 0 1 disc 1 0 0 0 0 0 0 plane 0 0 0 0 0 1\n\
            triangle 0 0 0 1 0 0 0 1 0 triangle 0 0 0 1 0 0 2 0 0\n\
            triangle 0 0 0 0 0 -1 1 0 0 0 0 -1 0 1 0 0 0 -1\n\
            triangleuv 0 0 0 0 0 1 0 0 1 0 0 0 0 1 1 0 0 1 0 0 0 1 0 1\n\
            poly 0 0 0 1 0 0 1 1 0 0 1 0 poly 0 0 0 1 1 1 2 2 2\n\
            blob 0.5 1 1 0 0 0 1 1 1 0 0 blob 0.5 0 1 0 0 0\n\
            list sphere undefined 1 0 0 0 end";
        let lower = |fast: bool| {
            let unit = Arc::new(SourceUnit::from_text("p.ray", text));
            let mut diags = Diagnostics::new();
            let mut lowerer = Lowerer::new(unit.clone(), &LowerOptions::default());
            if fast {
                parse(&unit, LexOptions::default(), &mut lowerer, &mut diags);
            } else {
                parse(
                    &unit,
                    LexOptions::default(),
                    &mut ViaItems(&mut lowerer),
                    &mut diags,
                );
            }
            let (scene, lowered) = lowerer.finish();
            diags.extend(lowered);
            let mut out = Vec::new();
            write_dump(&scene, &mut out).unwrap();
            let d: Vec<_> = diags
                .iter()
                .map(|d| (d.code.code, d.message.clone(), d.primary()))
                .collect();
            (String::from_utf8(out).unwrap(), d)
        };
        let (fast, slow) = (lower(true), lower(false));
        assert!(fast.1.len() >= 6, "{:?}", fast.1);
        assert_eq!(fast, slow);
    }
}
