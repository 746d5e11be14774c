//! [`TreeBuilder`]: a [`Sink`] that assembles the whole tree.

use crate::span::Span;
use crate::syntax::ast::*;

use super::Sink;

/// A [`Sink`] that assembles the whole tree.
#[derive(Default)]
pub struct TreeBuilder {
    items: Vec<Item>,
    open: Vec<(AggregateHead, Vec<Item>)>,
}

impl TreeBuilder {
    pub fn finish(mut self, comments: Vec<Span>) -> File {
        // The parser always closes what it opens; be robust anyway.
        while let Some((head, items)) = self.open.pop() {
            let span = head.span;
            self.end_aggregate_with(head, items, None, Vec::new(), Vec::new(), span);
        }
        File {
            items: self.items,
            comments,
        }
    }

    fn end_aggregate_with(
        &mut self,
        head: AggregateHead,
        items: Vec<Item>,
        end_span: Option<Span>,
        transforms: Vec<Transform>,
        textures: Vec<Texture>,
        span: Span,
    ) {
        let item = Item {
            kind: ItemKind::Instance(Instance {
                name: head.name,
                object: Object::Aggregate(Box::new(Aggregate {
                    head,
                    items,
                    end_span,
                })),
                transforms,
                textures,
            }),
            span,
        };
        self.item(item);
    }
}

impl Sink for TreeBuilder {
    fn item(&mut self, item: Item) {
        match self.open.last_mut() {
            Some((_, items)) => items.push(item),
            None => self.items.push(item),
        }
    }

    fn begin_aggregate(&mut self, head: AggregateHead) {
        self.open.push((head, Vec::new()));
    }

    fn end_aggregate(&mut self, tail: AggregateTail) {
        if let Some((head, items)) = self.open.pop() {
            self.end_aggregate_with(
                head,
                items,
                tail.end_span,
                tail.transforms,
                tail.textures,
                tail.span,
            );
        }
    }
}
