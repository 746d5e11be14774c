//! What the rules see: the [`Checker`] with the scene, its shared
//! analyses and the reporting helpers, and what the checker's walk notes
//! on the way ([`Uses`]).
//!
//! A level below both the walk ([`super::checker`]) and the rules: the
//! rules take a `Checker`, the walk builds one and calls the rules.

use std::collections::{HashMap, HashSet};

use super::analysis::{Analysis, FastMap};
use super::LintSettings;
use crate::diagnostic::{Applicability, Code, Diagnostic, Edit, Fix, Locator};
use crate::scene::{Binding, Node, NodeId, NodeKind, ObjectId, Scene, TextureKind};
use crate::span::{FileSpan, SourceMap, Span};
use crate::syntax::parts::{Part, PartsOf};

/// The state rules see.
pub(crate) struct Checker<'a> {
    pub scene: &'a Scene,
    pub map: &'a SourceMap,
    pub an: Analysis<'a>,
    /// Enabled rules by code number (`RS101` → 101).
    on: Vec<bool>,
    pub settings: &'a LintSettings,
    pub(super) out: Vec<Diagnostic>,
    /// Nodes reachable from the World or a named object.
    pub reachable: Vec<bool>,
    /// Face members (see [`is_face_member`]) of the reachable
    /// aggregates that have some, by node index; the World's under
    /// [`WORLD`].
    face_members: FastMap<u32, u32>,
    /// What the nodes of the arena use, noted in the checker's pass over it.
    pub uses: Uses,
    /// Nodes below some CSG node (through instances).
    pub under_csg: Vec<bool>,
    /// For a CSG node that is (part of) an operand of another CSG node: that
    /// node and the operand index.
    pub csg_parent: HashMap<NodeId, (NodeId, usize)>,
    /// CSG operands (node, operand index) the fast rules found open, so
    /// that `--deep` does not report them again.
    pub open_operands: HashSet<(NodeId, usize)>,
    /// CSG nodes the fast rules found coincident faces in.
    pub coincident_csg: HashSet<NodeId>,
}

impl<'a> Checker<'a> {
    pub(super) fn new(
        scene: &'a Scene,
        an: Analysis<'a>,
        enabled: &'a [bool],
        settings: &'a LintSettings,
    ) -> Checker<'a> {
        let n = scene.nodes.len();
        let mut reachable = vec![false; n];
        // The reachability walk reads every reachable node's kind anyway:
        // it also notes the CSG nodes (for the marking below, without a
        // pass over the arena) and counts each aggregate's face members
        // (`RS202` looks at the members of an aggregate with two or more).
        let mut csg_nodes: Vec<u32> = Vec::new();
        let mut face_members: FastMap<u32, u32> = FastMap::default();
        let mut stack: Vec<(NodeId, u32)> = scene.world.iter().map(|&c| (c, WORLD)).collect();
        stack.extend(scene.objects.iter().map(|o| (o.root, NO_PARENT)));
        while let Some((id, parent)) = stack.pop() {
            let i = id.0 as usize;
            if i >= n {
                continue;
            }
            let kind = &scene.node(id).kind;
            if parent != NO_PARENT && is_face_member(kind) {
                *face_members.entry(parent).or_default() += 1;
            }
            if reachable[i] {
                continue;
            }
            reachable[i] = true;
            match kind {
                NodeKind::Aggregate(agg) => {
                    if agg.kind.is_csg() {
                        csg_nodes.push(id.0);
                    }
                    // Primitive children are counted and marked here, as
                    // their turn on the stack would: most of a big
                    // aggregate, a million pushes and pops saved.
                    let mut faces = 0;
                    for &c in &agg.children {
                        let j = c.0 as usize;
                        let Some(child) = scene.nodes.get(j) else {
                            continue;
                        };
                        if matches!(
                            child.kind,
                            NodeKind::Aggregate(_) | NodeKind::Instance { .. }
                        ) {
                            stack.push((c, id.0));
                            continue;
                        }
                        faces += is_face_member(&child.kind) as u32;
                        reachable[j] = true;
                    }
                    if faces > 0 {
                        *face_members.entry(id.0).or_default() += faces;
                    }
                }
                NodeKind::Instance { object } => {
                    stack.push((scene.object(*object).root, NO_PARENT))
                }
                _ => {}
            }
        }
        // In arena order, as a pass over the arena would meet them: the
        // first CSG node met is a nested CSG node's `csg_parent`.
        csg_nodes.sort_unstable();
        let mut under_csg = vec![false; n];
        let mut csg_parent = HashMap::new();
        for &i in &csg_nodes {
            let Some(agg) = scene.nodes[i as usize].kind.as_aggregate() else {
                continue;
            };
            for (k, &child) in agg.children.iter().enumerate() {
                // Mark the operand's subtree; note CSG nodes met on the way.
                let mut stack = vec![(child, true)];
                let mut guard = 0usize;
                while let Some((id, direct)) = stack.pop() {
                    guard += 1;
                    if guard > 4 * n + 16 {
                        break;
                    }
                    let j = id.0 as usize;
                    if j >= n {
                        continue;
                    }
                    let kind = &scene.node(id).kind;
                    let is_csg = kind.as_aggregate().is_some_and(|a| a.kind.is_csg());
                    if is_csg && direct {
                        csg_parent.entry(id).or_insert((NodeId(i), k));
                    }
                    if under_csg[j] && !is_csg {
                        continue;
                    }
                    under_csg[j] = true;
                    match kind {
                        NodeKind::Aggregate(a) if !is_csg => {
                            stack.extend(a.children.iter().map(|&c| (c, direct)))
                        }
                        NodeKind::Aggregate(_) => {}
                        NodeKind::Instance { object } => {
                            stack.push((scene.object(*object).root, direct))
                        }
                        _ => {}
                    }
                }
            }
        }
        Checker {
            scene,
            map: &scene.source.map,
            an,
            on: {
                let mut on = vec![false; 1000];
                for (r, &e) in super::RULES.iter().zip(enabled) {
                    if let Some(n) = code_number(r.code.code) {
                        on[n] = e;
                    }
                }
                on
            },
            settings,
            out: Vec::new(),
            reachable,
            face_members,
            uses: Uses::new(scene),
            under_csg,
            csg_parent,
            open_operands: HashSet::new(),
            coincident_csg: HashSet::new(),
        }
    }

    /// True if the aggregate (`None`: the World) has two or more face
    /// members: fewer make no mesh.
    pub fn has_face_members(&self, aggregate: Option<NodeId>) -> bool {
        let key = aggregate.map_or(WORLD, |id| id.0);
        self.face_members.get(&key).is_some_and(|&k| k >= 2)
    }

    /// True if the rule with this code runs.
    pub fn enabled(&self, code: &Code) -> bool {
        // By number, not by a search of the rule table: this runs several
        // times for every node.
        code_number(code.code)
            .and_then(|n| self.on.get(n))
            .copied()
            .unwrap_or(false)
    }

    /// A diagnostic with its primary label at a unit span.
    pub fn diag(
        &self,
        code: Code,
        message: impl Into<String>,
        span: Span,
        label: impl Into<String>,
    ) -> Diagnostic {
        Locator::new(self.map).label(Diagnostic::new(code, message), span, Some(label.into()))
    }

    /// Adds a secondary label at a unit span.
    pub fn label(&self, d: Diagnostic, span: Span, label: impl Into<String>) -> Diagnostic {
        Locator::new(self.map).label(d, span, Some(label.into()))
    }

    pub fn push(&mut self, d: Diagnostic) {
        self.out.push(d);
    }

    /// Reports a finding on a run of transforms, labelled from the first
    /// to the last; nothing if there are none.
    pub fn push_on_transforms(
        &mut self,
        code: Code,
        transforms: &[crate::scene::transform::Transform],
        message: &str,
        label: String,
        help: &str,
    ) {
        let (Some(first), Some(last)) = (transforms.first(), transforms.last()) else {
            return;
        };
        let d = self
            .diag(code, message, first.span.to(last.span), label)
            .with_help(help);
        self.push(d);
    }

    /// The original-file span of a unit span, if the text there is exactly
    /// what the user wrote (not from a macro, not across files).
    pub fn verbatim(&self, span: Span) -> Option<FileSpan> {
        let r = self.map.resolve(span)?;
        if !r.expansions.is_empty() || r.span.end - r.span.start != span.len() {
            return None;
        }
        let file = self.map.files.get(r.span.file.0 as usize)?;
        let text = file.text.get(r.span.start as usize..r.span.end as usize)?;
        (text == self.scene.text(span)).then_some(r.span)
    }

    /// An edit replacing a unit span, if it is verbatim text.
    pub fn edit(&self, span: Span, replacement: impl Into<String>) -> Option<Edit> {
        Some(Edit {
            span: self.verbatim(span)?,
            replacement: replacement.into(),
        })
    }

    /// A fix from edits; `None` if any edit is not possible.
    pub fn fix(
        &self,
        title: impl Into<String>,
        applicability: Applicability,
        edits: Vec<Option<Edit>>,
    ) -> Option<Fix> {
        let edits: Option<Vec<Edit>> = edits.into_iter().collect();
        let edits = edits?;
        (!edits.is_empty()).then(|| Fix {
            title: title.into(),
            edits,
            applicability,
        })
    }

    /// The parts the parse noted of the item whose keyword starts at
    /// `at` (a node's or a light's span starts there), if it is of the
    /// kind `what`: spans of the unit text, exactly as `check` read them.
    pub fn parts(&self, at: u32, what: PartsOf) -> Option<Vec<Part>> {
        self.scene.item_parts.get(at, what)
    }

    /// The span of a node's keyword (the first word of its text): a label
    /// on a whole aggregate would cover many lines.
    pub fn keyword_span(&self, id: NodeId) -> Span {
        let span = self.scene.node(id).span;
        let text = self.text(span);
        let len = text
            .bytes()
            .take_while(|b| b.is_ascii_alphanumeric())
            .count();
        if len == 0 {
            span
        } else {
            Span::new(span.start, span.start + len as u32)
        }
    }

    /// Labels a chain of enclosing CSG nodes, starting from `id`: "which
    /// is the left operand of this `union`", up to `limit` levels.
    pub fn label_csg_ancestors(
        &self,
        mut d: Diagnostic,
        mut id: NodeId,
        limit: usize,
    ) -> Diagnostic {
        for _ in 0..limit {
            let Some(&(parent, k)) = self.csg_parent.get(&id) else {
                break;
            };
            let kind = self.scene.node(parent).kind.name();
            d = self.label(
                d,
                self.keyword_span(parent),
                format!("which is in the {} operand of this `{kind}`", side(k)),
            );
            id = parent;
        }
        d
    }

    /// True if some reachable node is a CSG object.
    pub fn has_csg(&self) -> bool {
        self.scene.nodes.iter().enumerate().any(|(i, n)| {
            self.reachable[i] && n.kind.as_aggregate().is_some_and(|a| a.kind.is_csg())
        })
    }

    /// `--deep` was asked for in a build without the CSG kernel: say so
    /// once rather than pass silently.
    pub fn deep_unavailable(&mut self) {
        let span = self
            .scene
            .nodes
            .iter()
            .find(|n| n.kind.as_aggregate().is_some_and(|a| a.kind.is_csg()))
            .map(|n| n.span)
            .unwrap_or_default();
        let d = self
            .diag(
                super::code::REJECTED_CSG_OPERAND,
                "--deep needs the Manifold kernel, and this rayshade was built without it \
                 (feature `csg`): the CSG objects were not checked deeply",
                span,
                "not checked",
            )
            .with_severity(crate::diagnostic::Severity::Info);
        self.push(d);
    }

    /// The text of a unit span.
    pub fn text(&self, span: Span) -> &'a str {
        self.scene.text(span)
    }

    /// True if the node's primary file is the unit's main file (names
    /// defined in included files are a library for others).
    pub fn in_main_file(&self, span: Span) -> bool {
        self.map
            .resolve(span)
            .is_some_and(|r| r.span.file.0 == 0 && r.expansions.is_empty())
    }
}

/// The number of a code: `RS101` → 101.
fn code_number(code: &str) -> Option<usize> {
    match code.as_bytes() {
        [b'R', b'S', d @ ..] if d.len() == 3 && d.iter().all(u8::is_ascii_digit) => {
            Some(d.iter().fold(0, |n, &b| n * 10 + (b - b'0') as usize))
        }
        _ => None,
    }
}

/// Parent of the World's entries in the reachability walk.
const WORLD: u32 = u32::MAX;
/// Parent of the named objects' roots (instanced, not members).
const NO_PARENT: u32 = u32::MAX - 1;

/// What the nodes of the arena use, for `RS301`, `RS302` and `RS308`:
/// noted in the checker's one pass over the arena (every node, reachable or
/// not, as each rule's own pass did), not in a pass of each rule's own (a
/// million-node arena is 128 MB: each pass cost 10-15 ms).
pub(crate) struct Uses {
    /// Objects instanced by some node (`RS301`).
    pub instanced: Vec<bool>,
    /// Surfaces bound to a node or used by a texture (`RS302`; copies of
    /// surfaces are the rule's).
    pub surfaces: Vec<bool>,
    /// A height field without a surface (`RS308` looks further only then).
    pub unbound_heightfield: bool,
}

impl Uses {
    /// What every node of the arena uses.
    pub(crate) fn of(scene: &Scene) -> Uses {
        let mut uses = Uses::new(scene);
        for node in &scene.nodes {
            uses.note(node);
        }
        uses
    }

    fn new(scene: &Scene) -> Uses {
        Uses {
            instanced: vec![false; scene.objects.len()],
            surfaces: vec![false; scene.surfaces.len()],
            unbound_heightfield: false,
        }
    }

    fn surface(&mut self, id: crate::scene::SurfaceId) {
        if let Some(u) = self.surfaces.get_mut(id.0 as usize) {
            *u = true;
        }
    }

    pub(super) fn note(&mut self, node: &Node) {
        match node.kind {
            NodeKind::Instance { object } => {
                if let Some(u) = self.instanced.get_mut(object.0 as usize) {
                    *u = true;
                }
            }
            NodeKind::Heightfield(_) if node.surface == Binding::None => {
                self.unbound_heightfield = true
            }
            _ => {}
        }
        if let Binding::Explicit(s) | Binding::Applied(s) = node.surface {
            self.surface(s);
        }
        for t in node.textures.iter() {
            match &t.kind {
                TextureKind::Checker { surface }
                | TextureKind::Blotch { surface, .. }
                | TextureKind::Stripe { surface, .. } => self.surface(*surface),
                TextureKind::Image(img) => {
                    if let Some(s) = img.textsurf {
                        self.surface(s);
                    }
                }
                _ => {}
            }
        }
    }

    /// True if some node instances the object.
    pub fn is_instanced(&self, object: ObjectId) -> bool {
        self.instanced
            .get(object.0 as usize)
            .copied()
            .unwrap_or(false)
    }
}

/// The kinds of primitive `RS202` and `RS203` build meshes and tubes of
/// (`inconsistent_winding::members` skips the others).
pub(crate) fn is_face_member(kind: &NodeKind) -> bool {
    matches!(
        kind,
        NodeKind::Triangle(_)
            | NodeKind::Poly(_)
            | NodeKind::Disc { .. }
            | NodeKind::Cylinder { .. }
            | NodeKind::Cone { .. }
    )
}

/// "left" / "right" for a CSG operand index.
pub(crate) fn side(i: usize) -> &'static str {
    if i == 0 {
        "left"
    } else {
        "right"
    }
}
