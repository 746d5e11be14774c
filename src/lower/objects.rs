//! Objects (LANGUAGE.md §12): primitives, aggregates, named objects and
//! instances, with their transforms (§14), textures (§15) and surface
//! bindings (§13).

use glam::{DVec2, DVec3};

use super::expr::show;
use super::files::DataKind;
use super::names::{suggest, ObjEntry};
use super::Lowerer;
use crate::diagnostic::{codes, Code, Severity};
use crate::scene::geometry::{Blob, Heightfield, Metaball, Triangle};
use crate::scene::texture::{ImageComponent, ImageTexture, MapKind, Mapping};
use crate::scene::transform::{normalize_like_reference, Xform, XformError, EPSILON};
use crate::scene::{
    Aggregate, AggregateKind, Binding, Dropped, NamedObject, Node, NodeId, NodeKind, ObjectId,
    SurfaceId, Texture, TextureKind, Transform, TransformOp,
};
use crate::span::Span;
use crate::syntax::ast::{self, AggregateHead, AggregateTail, NameDef, Object, Shape};
use crate::syntax::parser::PlainPrimitive;
use crate::syntax::token::Keyword;

pub(super) use crate::limits::MAX_NESTING_HEIGHT as MAX_HEIGHT;

/// An open scope: the top level or an aggregate being read.
pub(super) struct Frame {
    /// `None` for the top level.
    head: Option<AggregateHead>,
    kind: AggregateKind,
    /// Instances in the order written.
    pub(super) children: Vec<NodeId>,
    /// The current `applysurf` surface; entering an aggregate starts with
    /// none (§13).
    pub(super) applied: Option<SurfaceId>,
    /// Something in the scope was lost to an error that is already
    /// reported: "empty aggregate" and operand counts are not reported then.
    pub(super) tainted: bool,
    /// Members dropped as degenerate.
    dropped: u32,
    /// Height of the highest child (nodes from it down to a primitive).
    max_height: u32,
    /// Arena sizes when the scope opened, to discard its nodes if it fails.
    nodes_at_start: usize,
    objects_at_start: usize,
}

impl Frame {
    pub(super) fn top() -> Frame {
        Frame {
            head: None,
            kind: AggregateKind::List,
            children: Vec::new(),
            applied: None,
            tainted: false,
            dropped: 0,
            max_height: 0,
            nodes_at_start: 0,
            objects_at_start: 0,
        }
    }
}

/// The outcome of building an object.
enum Built {
    /// A node and its height.
    Node(NodeId, u32),
    /// Dropped as degenerate (reported as the reference does).
    Dropped,
    /// Could not be built because of an error that is already reported.
    Poisoned,
}

/// Why a primitive was not built.
enum Fail {
    Poisoned,
    Degenerate { code: Code, reason: String },
}

fn degenerate(reason: impl Into<String>) -> Fail {
    Fail::Degenerate {
        code: codes::DEGENERATE_PRIMITIVE,
        reason: reason.into(),
    }
}

/// `cross` exactly as EXACT.md §0.4 writes it.
pub(super) fn cross(a: DVec3, b: DVec3) -> DVec3 {
    DVec3::new(
        a.y * b.z - a.z * b.y,
        a.z * b.x - a.x * b.z,
        a.x * b.y - a.y * b.x,
    )
}

fn dot(a: DVec3, b: DVec3) -> f64 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// The reference's `normalize` returns 0 for vectors shorter than ε.
fn is_zero(v: DVec3) -> bool {
    normalize_like_reference(v).1 == 0.0
}

impl Lowerer {
    // ------------------------------------------------------------ instances

    /// An instance item: a primitive or `object` reference with its
    /// transforms and textures, possibly named.
    pub(super) fn instance_item(&mut self, mut inst: ast::Instance, span: Span) {
        if let Object::Aggregate(agg) = &mut inst.object {
            // `Aggregate` has a custom `Drop`, so its parts are taken out.
            let agg = ast::Aggregate {
                head: agg.head.clone(),
                items: std::mem::take(&mut agg.items),
                end_span: agg.end_span,
            };
            let (transforms, textures) = (
                std::mem::take(&mut inst.transforms),
                std::mem::take(&mut inst.textures),
            );
            self.replay(agg, inst.name, transforms, textures, span);
        } else {
            self.instance_ref(&inst, span);
        }
    }

    /// A primitive or `object` instance, by reference: items are large and
    /// a million of them go through here.
    pub(super) fn instance_ref(&mut self, inst: &ast::Instance, span: Span) {
        let built = match &inst.object {
            Object::Primitive(p) => {
                let node_span = Span::new(p.keyword_span.start, span.end);
                self.primitive(p, node_span, &inst.transforms, &inst.textures)
            }
            Object::Reference {
                keyword_span,
                surface,
                name,
            } => {
                let node_span = Span::new(keyword_span.start, span.end);
                self.reference(
                    *keyword_span,
                    surface.as_ref(),
                    *name,
                    node_span,
                    &inst.transforms,
                    &inst.textures,
                )
            }
            Object::Aggregate(_) => return,
        };
        self.place(inst.name, built, span);
    }

    /// Lowers an aggregate assembled by `TreeBuilder` by replaying it as
    /// parser events, with an explicit stack (no recursion per level).
    fn replay(
        &mut self,
        agg: ast::Aggregate,
        name: Option<NameDef>,
        transforms: Vec<ast::Transform>,
        textures: Vec<ast::Texture>,
        span: Span,
    ) {
        let open = |agg: ast::Aggregate,
                    name: Option<NameDef>,
                    transforms: Vec<ast::Transform>,
                    textures: Vec<ast::Texture>,
                    span: Span| {
            let mut agg = agg;
            let mut head = agg.head.clone();
            if head.name.is_none() {
                head.name = name;
            }
            let tail = AggregateTail {
                end_span: agg.end_span,
                transforms,
                textures,
                span,
            };
            // `Aggregate` has a custom `Drop`, so its parts are taken out.
            let items = std::mem::take(&mut agg.items);
            (head, items.into_iter(), tail)
        };
        let (head, items, tail) = open(agg, name, transforms, textures, span);
        self.begin(head);
        let mut stack = vec![(items, tail)];
        while let Some((items, _)) = stack.last_mut() {
            match items.next() {
                Some(ast::Item {
                    kind: ast::ItemKind::Instance(inst),
                    span,
                }) if matches!(inst.object, Object::Aggregate(_)) => {
                    if let Object::Aggregate(agg) = inst.object {
                        let (head, items, tail) =
                            open(*agg, inst.name, inst.transforms, inst.textures, span);
                        self.begin(head);
                        stack.push((items, tail));
                    }
                }
                Some(item) => crate::syntax::parser::Sink::item(self, item),
                None => {
                    if let Some((_, tail)) = stack.pop() {
                        self.end(tail);
                    }
                }
            }
        }
    }

    /// Adds a built object to the current scope, or stores it under its name.
    fn place(&mut self, name: Option<NameDef>, built: Built, span: Span) {
        match name {
            Some(def) => {
                let text: Box<str> = self.text(def.name.span).into();
                // `name light sphere …`: the parser reported the keyword
                // (RS017); no `object` can name it, so it is kept out.
                let built = if Keyword::from_word(text.as_bytes()).is_some() {
                    Built::Poisoned
                } else {
                    built
                };
                let entry = match built {
                    Built::Node(root, height) => {
                        let id = ObjectId(self.scene.objects.len() as u32);
                        self.scene.objects.push(NamedObject {
                            name: text.clone(),
                            root,
                            span,
                            name_span: def.name.span,
                        });
                        ObjEntry::Defined { id, height }
                    }
                    Built::Dropped => ObjEntry::Dropped(span),
                    Built::Poisoned => ObjEntry::Poisoned,
                };
                // Redefinition is silent; later `object`s get the new one.
                self.objects.insert(text, entry);
            }
            None => match built {
                Built::Node(id, height) => {
                    let f = self.frame();
                    f.children.push(id);
                    f.max_height = f.max_height.max(height);
                }
                Built::Dropped => self.frame().dropped += 1,
                Built::Poisoned => self.taint(),
            },
        }
    }

    fn push_node(&mut self, node: Node) -> NodeId {
        self.scene.nodes.push(node);
        NodeId(self.scene.nodes.len() as u32 - 1)
    }

    /// The binding of a primitive or `object`: the explicit surface, else
    /// the current `applysurf` surface (heightfields: explicit only).
    fn binding(&mut self, spec: Option<&ast::SurfaceSpec>, explicit_only: bool) -> Binding {
        match spec {
            Some(spec) => match self.surface_id(spec) {
                Some(id) => Binding::Explicit(id),
                None => Binding::None,
            },
            None if explicit_only => Binding::None,
            None => match self.applied() {
                Some(id) => Binding::Applied(id),
                None => Binding::None,
            },
        }
    }

    fn drop_object(&mut self, kind: &'static str, code: Code, reason: String, span: Span) {
        if !self.mute(code, code.severity) {
            let what = if code == codes::DEGENERATE_TRIANGLE {
                "degenerate triangle dropped".to_string()
            } else {
                format!("degenerate {kind} dropped")
            };
            let d = self
                .diag(code, what, span, reason.clone())
                .with_help("the reference leaves it out of the scene");
            self.emit(d);
        }
        self.scene.dropped.push(Dropped { kind, reason, span });
    }

    // ------------------------------------------------------------ primitives

    fn primitive(
        &mut self,
        p: &ast::Primitive,
        node_span: Span,
        transforms: &[ast::Transform],
        textures: &[ast::Texture],
    ) -> Built {
        let heightfield = matches!(p.shape, Shape::Heightfield { .. });
        // A heightfield does not pick up the applysurf surface (§12.3).
        let surface = self.binding(p.surface.as_ref(), heightfield);
        let kind = match &p.shape {
            Shape::Heightfield { file } => {
                let file = self.data_file(file, DataKind::Heightfield);
                Ok(NodeKind::Heightfield(Box::new(Heightfield { file })))
            }
            shape => {
                let mut args = std::mem::take(&mut self.args);
                let kind = if self.shape_args(shape, &mut args) {
                    self.build_shape(p.keyword, &args)
                } else {
                    Err(Fail::Poisoned)
                };
                self.args = args;
                kind
            }
        };
        // Transforms and textures are read (and checked) even when the
        // primitive itself is dropped, as in the reference.
        let transforms = self.transforms(transforms);
        let textures = self.textures(textures);
        self.primitive_node(p.keyword, kind, surface, transforms, textures, node_span)
    }

    /// A primitive from the parser's fast lane: plain surface name, plain
    /// numbers, no transforms or textures. Built by the same code as the
    /// general path, so the scene is the same.
    pub(super) fn plain_primitive(&mut self, p: &PlainPrimitive<'_>) {
        let surface = match p.surface {
            Some(name) => match self.remembered_surface(name) {
                Some(id) => Binding::Explicit(id),
                None => match self.lookup_surface(name) {
                    Some(id) => Binding::Explicit(id),
                    None => Binding::None,
                },
            },
            None => match self.applied() {
                Some(id) => Binding::Applied(id),
                None => Binding::None,
            },
        };
        match self.build_shape(p.keyword, p.numbers) {
            // The common case, straight into the current scope: what
            // `primitive_node` and `place` do for a built node.
            Ok(kind) => {
                let id = self.push_node(Node {
                    kind,
                    surface,
                    transforms: Box::default(),
                    textures: Box::default(),
                    span: p.span,
                });
                let f = self.frame();
                f.children.push(id);
                f.max_height = f.max_height.max(1);
            }
            failed => {
                let built = self.primitive_node(
                    p.keyword,
                    failed,
                    surface,
                    Box::default(),
                    Box::default(),
                    p.span,
                );
                self.place(None, built, p.span);
            }
        }
    }

    fn primitive_node(
        &mut self,
        keyword: Keyword,
        kind: Result<NodeKind, Fail>,
        surface: Binding,
        transforms: Box<[Transform]>,
        textures: Box<[Texture]>,
        node_span: Span,
    ) -> Built {
        match kind {
            Ok(kind) => {
                let id = self.push_node(Node {
                    kind,
                    surface,
                    transforms,
                    textures,
                    span: node_span,
                });
                Built::Node(id, 1)
            }
            Err(Fail::Poisoned) => Built::Poisoned,
            Err(Fail::Degenerate { code, reason }) => {
                self.drop_object(keyword_name(keyword), code, reason, node_span);
                Built::Dropped
            }
        }
    }

    /// Evaluates a primitive's numbers into `out`, in written order (the
    /// order [`Lowerer::build_shape`] reads them). False if one is poisoned.
    fn shape_args(&mut self, shape: &Shape, out: &mut Vec<(f64, Span)>) -> bool {
        out.clear();
        let mut ok = true;
        let mut push = |l: &mut Lowerer, e: &ast::Expr| match l.num(e) {
            Some(v) => out.push((v, e.span)),
            None => ok = false,
        };
        match shape {
            Shape::Sphere { radius, center } => {
                push(self, radius);
                center.iter().for_each(|e| push(self, e));
            }
            Shape::Box { corner1, corner2 } => {
                corner1.iter().chain(corner2).for_each(|e| push(self, e));
            }
            Shape::Torus {
                major,
                minor,
                center,
                axis,
            } => {
                push(self, major);
                push(self, minor);
                center.iter().chain(axis).for_each(|e| push(self, e));
            }
            Shape::Blob { threshold, balls } => {
                push(self, threshold);
                for b in balls {
                    push(self, &b.strength);
                    push(self, &b.radius);
                    b.center.iter().for_each(|e| push(self, e));
                }
            }
            Shape::Cylinder { radius, base, top } => {
                push(self, radius);
                base.iter().chain(top).for_each(|e| push(self, e));
            }
            Shape::Cone {
                base_radius,
                base,
                top_radius,
                top,
            } => {
                push(self, base_radius);
                base.iter().for_each(|e| push(self, e));
                push(self, top_radius);
                top.iter().for_each(|e| push(self, e));
            }
            Shape::Disc {
                radius,
                center,
                normal,
            } => {
                push(self, radius);
                center.iter().chain(normal).for_each(|e| push(self, e));
            }
            Shape::Plane { point, normal } => {
                point.iter().chain(normal).for_each(|e| push(self, e));
            }
            Shape::Triangle(vertices) => {
                // Only complete forms: all three with normals (and uvs), or
                // none (the parser guarantees it).
                let phong = vertices.iter().all(|v| v.normal.is_some());
                let with_uv = phong && vertices.iter().all(|v| v.uv.is_some());
                for v in vertices.iter() {
                    v.point.iter().for_each(|e| push(self, e));
                    if let Some(n) = v.normal.as_ref().filter(|_| phong) {
                        n.iter().for_each(|e| push(self, e));
                    }
                    if let Some(uv) = v.uv.as_ref().filter(|_| with_uv) {
                        uv.iter().for_each(|e| push(self, e));
                    }
                }
            }
            Shape::Poly { vertices } => {
                vertices.iter().flatten().for_each(|e| push(self, e));
            }
            Shape::Heightfield { .. } => {}
        }
        ok
    }

    /// Builds a primitive from its evaluated numbers and applies the
    /// reference's degeneracy tests (EXACT.md §7, LANGUAGE.md §12.2).
    fn build_shape(&mut self, keyword: Keyword, args: &[(f64, Span)]) -> Result<NodeKind, Fail> {
        use Keyword as K;
        let v = |i: usize| args.get(i).map_or(0.0, |a| a.0);
        let v3 = |i: usize| DVec3::new(v(i), v(i + 1), v(i + 2));
        Ok(match keyword {
            K::Sphere => {
                let r = v(0);
                if r < EPSILON {
                    return Err(degenerate(format!("radius {} is below 1e-5", show(r))));
                }
                NodeKind::Sphere {
                    radius: r,
                    center: v3(1),
                }
            }
            K::Box => {
                let (a, b) = (v3(0), v3(3));
                for (axis, d) in [("x", a.x - b.x), ("y", a.y - b.y), ("z", a.z - b.z)] {
                    if d.abs() < EPSILON {
                        return Err(degenerate(format!(
                            "the corners have the same {axis}: the box is flat"
                        )));
                    }
                }
                NodeKind::Box {
                    corner1: a,
                    corner2: b,
                }
            }
            K::Torus => {
                let (a, b, n) = (v(0), v(1), v3(5));
                if a < EPSILON {
                    return Err(degenerate(format!(
                        "swept radius {} is below 1e-5",
                        show(a)
                    )));
                }
                if b < EPSILON {
                    return Err(degenerate(format!("tube radius {} is below 1e-5", show(b))));
                }
                if is_zero(n) {
                    return Err(degenerate("the axis is a zero vector"));
                }
                NodeKind::Torus {
                    major: a,
                    minor: b,
                    center: v3(2),
                    axis: n,
                }
            }
            K::Blob => {
                let balls: Vec<Metaball> = (0..args.len().saturating_sub(1) / 5)
                    .map(|k| Metaball {
                        strength: v(1 + 5 * k),
                        radius: v(2 + 5 * k),
                        center: v3(3 + 5 * k),
                    })
                    .collect();
                if balls.is_empty() {
                    return Err(degenerate("a blob needs at least one metaball"));
                }
                // One bad metaball drops the whole blob (EXACT.md §7.10).
                for (i, m) in balls.iter().enumerate() {
                    if m.strength < EPSILON {
                        return Err(degenerate(format!(
                            "metaball {} has strength {} (below 1e-5)",
                            i + 1,
                            show(m.strength)
                        )));
                    }
                    if m.radius < EPSILON {
                        return Err(degenerate(format!(
                            "metaball {} has radius {} (below 1e-5)",
                            i + 1,
                            show(m.radius)
                        )));
                    }
                }
                NodeKind::Blob(Box::new(Blob {
                    threshold: v(0),
                    balls,
                }))
            }
            K::Cylinder => cylinder(v(0), v3(1), v3(4), "")?,
            K::Cone => {
                let (rb, b, rt, t) = (v(0), v3(1), v(4), v3(5));
                // Equal radii: the parser builds a cylinder (EXACT.md §7.6).
                if (rb - rt).abs() < EPSILON {
                    cylinder(rb, b, t, " (a cone with equal radii is a cylinder)")?
                } else {
                    if is_zero(t - b) {
                        return Err(degenerate("the two ends are the same point"));
                    }
                    NodeKind::Cone {
                        base_radius: rb,
                        base: b,
                        top_radius: rt,
                        top: t,
                    }
                }
            }
            K::Disc => {
                let (r, n) = (v(0), v3(4));
                if r < EPSILON {
                    return Err(degenerate(format!("radius {} is below 1e-5", show(r))));
                }
                if is_zero(n) {
                    return Err(degenerate("the normal is a zero vector"));
                }
                NodeKind::Disc {
                    radius: r,
                    center: v3(1),
                    normal: n,
                }
            }
            K::Plane => {
                let n = v3(3);
                if is_zero(n) {
                    return Err(degenerate("the normal is a zero vector"));
                }
                NodeKind::Plane {
                    point: v3(0),
                    normal: n,
                }
            }
            K::Triangle | K::Triangleuv => self.triangle(args)?,
            _ => {
                let points: Vec<DVec3> = (0..args.len() / 3).map(|k| v3(3 * k)).collect();
                if points.len() < 3 {
                    return Err(degenerate(format!(
                        "a polygon needs at least 3 vertices, not {}",
                        points.len()
                    )));
                }
                if is_zero(crate::proc::newell_normal(&points)) {
                    return Err(degenerate(
                        "the vertices do not span a plane (zero Newell normal)",
                    ));
                }
                NodeKind::Poly(points.into_boxed_slice())
            }
        })
    }

    /// The three triangle forms (EXACT.md §7.11), from 9 numbers (points),
    /// 18 (point, normal per vertex) or 24 (point, normal, uv per vertex).
    fn triangle(&mut self, args: &[(f64, Span)]) -> Result<NodeKind, Fail> {
        let phong = args.len() >= 18;
        let with_uv = args.len() >= 24;
        let stride = if with_uv {
            8
        } else if phong {
            6
        } else {
            3
        };
        let v = |i: usize| args.get(i).map_or(0.0, |a| a.0);
        let v3 = |i: usize| DVec3::new(v(i), v(i + 1), v(i + 2));
        let points = [v3(0), v3(stride), v3(2 * stride)];
        let normals = [v3(3), v3(3 + stride), v3(3 + 2 * stride)];
        let uvs = [
            DVec2::new(v(6), v(7)),
            DVec2::new(v(6 + stride), v(7 + stride)),
            DVec2::new(v(6 + 2 * stride), v(7 + 2 * stride)),
        ];
        let g = cross(points[1] - points[0], points[2] - points[1]);
        let (nrm, len) = normalize_like_reference(g);
        if len == 0.0 {
            // The reference only prints an advisory for this one.
            return Err(Fail::Degenerate {
                code: codes::DEGENERATE_TRIANGLE,
                reason: "the three points are collinear".into(),
            });
        }
        if phong {
            for (i, n) in normals.iter().enumerate() {
                if is_zero(*n) {
                    return Err(degenerate(format!(
                        "vertex normal {} is a zero vector",
                        i + 1
                    )));
                }
            }
            let n0 = normalize_like_reference(normals[0]).0;
            if dot(n0, nrm) < 0.0 && !self.mute(codes::REVERSED_PHONG_NORMAL, Severity::Info) {
                if let (Some(a), Some(b)) = (args.get(3), args.get(5)) {
                    let d = self
                        .diag(
                            codes::REVERSED_PHONG_NORMAL,
                            "the vertex normals point against the triangle's winding",
                            a.1.to(b.1),
                            "this normal faces away from (p2 − p1) × (p3 − p2)",
                        )
                        .with_help(
                            "the reference reverses the triangle's geometric normal to match; list the vertices \
                             counter-clockwise as seen from the side the normals point to",
                        );
                    self.emit(d);
                }
            }
        }
        Ok(NodeKind::Triangle(Triangle::new(
            points,
            phong.then_some(normals),
            with_uv.then_some(uvs),
        )))
    }

    // ------------------------------------------------------------ object refs

    /// `object [Surface] NAME`.
    fn reference(
        &mut self,
        keyword_span: Span,
        surface: Option<&ast::SurfaceSpec>,
        name: ast::Name,
        node_span: Span,
        transforms: &[ast::Transform],
        textures: &[ast::Texture],
    ) -> Built {
        let binding = self.binding(surface, false);
        let text = self.text(name.span);
        let target = match self.objects.get(text) {
            Some(ObjEntry::Defined { id, height }) => Ok((*id, *height)),
            Some(ObjEntry::Dropped(at)) => Err(Some(*at)),
            Some(ObjEntry::Poisoned) => Err(None),
            None => {
                let text = text.to_string();
                self.undefined_object(&text, name.span);
                Err(None)
            }
        };
        let transforms = self.transforms(transforms);
        let textures = self.textures(textures);
        match target {
            Ok((object, height)) => {
                let height = height.saturating_add(1);
                let id = self.push_node(Node {
                    kind: NodeKind::Instance { object },
                    surface: binding,
                    transforms,
                    textures,
                    span: node_span,
                });
                self.check_height(height, height - 1, keyword_span);
                Built::Node(id, height)
            }
            Err(Some(defined_at)) => {
                let text = self.text(name.span).to_string();
                let reason = format!("`{text}` names an object that was dropped as degenerate");
                if !self.mute(codes::DEGENERATE_PRIMITIVE, Severity::Warning) {
                    let d = self.diag(
                        codes::DEGENERATE_PRIMITIVE,
                        format!("instance of the dropped object `{text}`"),
                        name.span,
                        reason.clone(),
                    );
                    let d = self.note(d, "the named object was dropped here", defined_at);
                    self.emit(d);
                }
                self.scene.dropped.push(Dropped {
                    kind: "object",
                    reason,
                    span: node_span,
                });
                Built::Dropped
            }
            Err(None) => Built::Poisoned,
        }
    }

    fn undefined_object(&mut self, text: &str, span: Span) {
        if self.mute(codes::UNDEFINED_OBJECT, Severity::Error) {
            return;
        }
        let mut d = self.diag(
            codes::UNDEFINED_OBJECT,
            format!("undefined object `{text}`"),
            span,
            "no object of this name is defined before this point",
        );
        if let Some(s) = suggest(text, self.objects.keys().map(|k| &**k)) {
            d = d.with_help(format!("did you mean `{s}`?"));
            self.scene.names_in_errors.insert(s.into());
        } else {
            d = d.with_help(format!("name an object first: `name {text} sphere …` (the reference stops with \"there is no object named\")"));
        }
        self.emit(d);
    }

    /// Reports RS031 once per chain: at the innermost node whose height
    /// crosses the limit.
    fn check_height(&mut self, height: u32, child_height: u32, at: Span) {
        if height > MAX_HEIGHT
            && child_height <= MAX_HEIGHT
            && !self.mute(codes::NESTING_TOO_DEEP, Severity::Error)
        {
            let d = self
                .diag(
                    codes::NESTING_TOO_DEEP,
                    "objects nested deeper than 32 levels",
                    at,
                    "the 32nd level below the World starts here",
                )
                .with_help(
                    "the reference's hit path holds 32 nodes (the World, every list, grid, CSG and `object` \
                     instance on the way, and the primitive); deeper nesting overruns it. Flatten the nesting.",
                );
            self.emit(d);
        }
    }

    // ------------------------------------------------------------ aggregates

    pub(super) fn begin(&mut self, head: AggregateHead) {
        let kind = match &head.kind {
            ast::AggregateKind::List => AggregateKind::List,
            ast::AggregateKind::Union => AggregateKind::Union,
            ast::AggregateKind::Intersect => AggregateKind::Intersect,
            ast::AggregateKind::Difference => AggregateKind::Difference,
            ast::AggregateKind::Grid(sizes) => {
                let mut n = [1i32; 3];
                for (slot, e) in n.iter_mut().zip(sizes.iter()) {
                    if let Some(v) = self.int(e) {
                        if v < 1 {
                            if !self.mute(codes::INVALID_OPTION, Severity::Error) {
                                let d = self
                                    .diag(codes::INVALID_OPTION, format!("grid size {v} is less than 1"), e.span, "must be at least 1")
                                    .with_help("the reference crashes on grid sizes below 1; a size of 1 on an axis means no subdivision");
                                self.emit(d);
                            }
                        } else {
                            *slot = v;
                        }
                    }
                }
                AggregateKind::Grid {
                    nx: n[0],
                    ny: n[1],
                    nz: n[2],
                }
            }
        };
        self.frames.push(Frame {
            head: Some(head),
            kind,
            children: Vec::new(),
            applied: None,
            tainted: false,
            dropped: 0,
            max_height: 0,
            nodes_at_start: self.scene.nodes.len(),
            objects_at_start: self.scene.objects.len(),
        });
    }

    pub(super) fn end(&mut self, tail: AggregateTail) {
        if self.frames.len() < 2 {
            // An `end` without an open aggregate is the parser's to report.
            return;
        }
        let Some(frame) = self.frames.pop() else {
            return;
        };
        let Some(head) = frame.head else { return };
        let transforms = self.transforms(&tail.transforms);
        let textures = self.textures(&tail.textures);
        let keyword = head.keyword_span;
        let node_span = Span::new(keyword.start, tail.span.end);
        let item_span = Span::new(head.span.start.min(keyword.start), tail.span.end);
        // An aggregate the file ended inside was reported by the parser.
        let excused = frame.tainted || tail.end_span.is_none();
        let end_span = tail.end_span.unwrap_or(Span::point(tail.span.end));
        let n = frame.children.len();
        let mut failed = false;
        if n == 0 {
            failed = true;
            if !excused {
                self.empty_aggregate(frame.kind, keyword, frame.dropped);
            }
        } else if frame.kind.is_csg() && n != 2 {
            failed = true;
            if !(excused && n < 2) {
                self.csg_count(
                    frame.kind,
                    keyword,
                    end_span,
                    &frame.children,
                    frame.dropped,
                );
            }
        } else if frame.kind.is_csg() {
            self.check_open_operands(frame.kind, keyword, &frame.children);
        }
        let built = if failed {
            // Keep the graph free of unreachable nodes: the members of a
            // failed aggregate are discarded, unless named objects defined
            // inside it hold on to some of them.
            if self.scene.objects.len() == frame.objects_at_start {
                self.scene.nodes.truncate(frame.nodes_at_start);
            }
            Built::Poisoned
        } else {
            let surface = match self.applied() {
                Some(id) => Binding::Applied(id),
                None => Binding::None,
            };
            let mut children = frame.children;
            children.shrink_to_fit();
            let id = self.push_node(Node {
                kind: NodeKind::Aggregate(Box::new(Aggregate {
                    kind: frame.kind,
                    children,
                    end_span,
                })),
                surface,
                transforms,
                textures,
                span: node_span,
            });
            let height = frame.max_height.saturating_add(1);
            self.check_height(height, frame.max_height, keyword);
            Built::Node(id, height)
        };
        self.place(head.name, built, item_span);
    }

    fn empty_aggregate(&mut self, kind: AggregateKind, keyword: Span, dropped: u32) {
        if self.mute(codes::EMPTY_AGGREGATE, Severity::Error) {
            return;
        }
        let label = if dropped > 0 {
            format!(
                "this {} has no objects left: {dropped} member{} dropped as degenerate",
                kind.keyword(),
                if dropped == 1 { " was" } else { "s were" }
            )
        } else {
            format!("this {} has no objects", kind.keyword())
        };
        let d = self
            .diag(codes::EMPTY_AGGREGATE, format!("empty {}", kind.keyword()), keyword, label)
            .with_help("the reference reports \"null object\" and then crashes; remove it or put objects in it");
        self.emit(d);
    }

    fn csg_count(
        &mut self,
        kind: AggregateKind,
        keyword: Span,
        end_span: Span,
        children: &[NodeId],
        dropped: u32,
    ) {
        if self.mute(codes::CSG_OPERAND_COUNT, Severity::Error) {
            return;
        }
        let n = children.len();
        let mut d = self
            .diag(
                codes::CSG_OPERAND_COUNT,
                format!("`{}` needs exactly two operands, found {n}", kind.keyword()),
                keyword,
                format!("{} of {n} object{}", kind.keyword(), if n == 1 { "" } else { "s" }),
            )
            .with_help(match kind {
                AggregateKind::Difference => {
                    "the reference warns and then crashes; to subtract several objects, group them: \
                     `difference A union B C end end` (or a `list`)"
                }
                _ => "the reference warns and then crashes; combine more objects by nesting: `union A union B C end end`",
            });
        if n < 2 {
            d = self.label(d, end_span, "the second operand is missing");
        } else {
            for (i, &c) in children.iter().enumerate().skip(2) {
                let span = self.scene.node(c).span;
                d = self.label(d, span, format!("operand {}", i + 1));
            }
        }
        if dropped > 0 {
            d = d.with_note(
                format!(
                    "{dropped} operand{} dropped as degenerate",
                    if dropped == 1 { " was" } else { "s were" }
                ),
                None,
            );
        }
        self.emit(d);
    }

    /// The reference's advisory for CSG operands that do not enclose a
    /// volume (LANGUAGE.md §12.5); aggregates count as closed.
    fn check_open_operands(&mut self, kind: AggregateKind, keyword: Span, children: &[NodeId]) {
        let open: Vec<(Span, &'static str)> = children
            .iter()
            .filter_map(|&c| {
                let root = self.follow_instances(c);
                let k = &self.scene.node(root).kind;
                (k.is_primitive() && !k.is_closed_primitive())
                    .then(|| (self.scene.node(c).span, k.name()))
            })
            .collect();
        if open.is_empty() || self.mute(codes::OPEN_CSG_OPERAND, Severity::Info) {
            return;
        }
        let mut d = self
            .diag(
                codes::OPEN_CSG_OPERAND,
                format!("an operand of `{}` does not enclose a volume", kind.keyword()),
                open[0].0,
                format!("a {} is an open surface", open[0].1),
            )
            .with_help("CSG needs closed objects; open surfaces give meaningful results only if together they bound a volume with outward normals");
        for &(span, name) in &open[1..] {
            d = self.label(d, span, format!("a {name} is an open surface"));
        }
        d = self.label(d, keyword, "in this CSG object");
        self.emit(d);
    }

    /// The node an instance (chain) finally refers to.
    fn follow_instances(&self, mut id: NodeId) -> NodeId {
        for _ in 0..=self.scene.objects.len() {
            match self.scene.node(id).kind {
                NodeKind::Instance { object } => id = self.scene.object(object).root,
                _ => break,
            }
        }
        id
    }

    // ------------------------------------------------------------ transforms

    /// Lowers a transform list. Constant steps are checked as the reference
    /// builds them; a step whose numbers could not be computed is left out.
    pub(super) fn transforms(&mut self, list: &[ast::Transform]) -> Box<[Transform]> {
        if list.is_empty() {
            return Box::default();
        }
        let mut out = Vec::with_capacity(list.len());
        for t in list {
            if let Some(op) = self.transform_op(t) {
                out.push(Transform { op, span: t.span });
            }
        }
        out.into_boxed_slice()
    }

    fn transform_op(&mut self, t: &ast::Transform) -> Option<TransformOp> {
        match &t.kind {
            ast::TransformKind::Translate(v) => Some(TransformOp::Translate { by: self.avec3(v)? }),
            ast::TransformKind::Scale(v) => {
                let by = self.avec3(v)?;
                // Every constant component must be non-zero, at any time.
                for (i, n) in by.0.iter().enumerate() {
                    if let Some(s) = n.constant() {
                        if s.abs() < EPSILON && !self.mute(codes::ZERO_SCALE, Severity::Error) {
                            let d = self
                                .diag(codes::ZERO_SCALE, "scale by zero", v[i].span, format!("scale component {}", show(s)))
                                .with_help("every scale component must be non-zero (|s| ≥ 1e-5); the reference stops here. To flatten an object use a small value such as 0.001");
                            self.emit(d);
                        }
                    }
                }
                Some(TransformOp::Scale { by })
            }
            ast::TransformKind::Rotate { axis, degrees } => {
                let a = self.avec3(axis);
                let deg = self.anum(degrees);
                let (a, deg) = (a?, deg?);
                if let Some(av) = a.constant() {
                    if is_zero(av) && !self.mute(codes::ZERO_ROTATION_AXIS, Severity::Warning) {
                        let d = self
                            .diag(codes::ZERO_ROTATION_AXIS, "rotation about a zero axis", axis[0].span.to(axis[2].span), "zero vector")
                            .with_help("the reference only warns and uses the axis as it is, which is not a rotation");
                        self.emit(d);
                    }
                    if let Some(dg) = deg.constant() {
                        if Xform::rotate(av, dg) == Err(XformError::Singular) {
                            self.singular(t.span);
                        }
                    }
                }
                Some(TransformOp::Rotate {
                    axis: a,
                    degrees: deg,
                })
            }
            ast::TransformKind::Matrix { rows, translate } => {
                let r0 = self.avec3(&rows[0]);
                let r1 = self.avec3(&rows[1]);
                let r2 = self.avec3(&rows[2]);
                let tr = match translate {
                    Some(v) => self.avec3(v),
                    None => Some(crate::scene::AVec3([crate::scene::ANum::Const(0.0); 3])),
                };
                let (r0, r1, r2, tr) = (r0?, r1?, r2?, tr?);
                if let (Some(a), Some(b), Some(c), Some(d)) =
                    (r0.constant(), r1.constant(), r2.constant(), tr.constant())
                {
                    if Xform::matrix([a, b, c], d) == Err(XformError::Singular) {
                        self.singular(t.span);
                    }
                }
                Some(TransformOp::Matrix {
                    rows: Box::new([r0, r1, r2]),
                    translate: tr,
                })
            }
        }
    }

    fn singular(&mut self, span: Span) {
        if self.mute(codes::SINGULAR_TRANSFORM, Severity::Error) {
            return;
        }
        let d = self
            .diag(codes::SINGULAR_TRANSFORM, "singular transform", span, "this matrix cannot be inverted")
            .with_help("the three axis images must be independent (|determinant| ≥ 1e-10); the reference stops here");
        self.emit(d);
    }

    // ------------------------------------------------------------ textures

    pub(super) fn textures(&mut self, list: &[ast::Texture]) -> Box<[Texture]> {
        if list.is_empty() {
            return Box::default();
        }
        let mut out = Vec::with_capacity(list.len());
        for t in list {
            let kind = self.texture_kind(&t.kind);
            let transforms = self.transforms(&t.transforms);
            if let Some(kind) = kind {
                out.push(Texture {
                    kind,
                    transforms,
                    span: t.span,
                });
            }
        }
        out.into_boxed_slice()
    }

    fn texture_kind(&mut self, kind: &ast::TextureKind) -> Option<TextureKind> {
        use ast::TextureKind as T;
        // `lowered!(self, Kind: field, …)`: each number lowered in the order
        // written (as a Number or an Integer, as the field's type asks), so
        // that every mistake in them is reported, then the texture if none
        // failed.
        macro_rules! lowered {
            ($lowerer:expr, $kind:ident: $($field:ident),* $(,)?) => {{
                $(let $field = $lowerer.value($field);)*
                TextureKind::$kind { $($field: $field?),* }
            }};
        }
        Some(match kind {
            T::Checker(spec) => TextureKind::Checker {
                surface: self.surface_id(spec)?,
            },
            T::Blotch { mix, surface } => {
                let mix = self.num(mix);
                let surface = self.surface_id(surface);
                TextureKind::Blotch {
                    mix: mix?,
                    surface: surface?,
                }
            }
            T::Bump(e) => TextureKind::Bump {
                scale: self.num(e)?,
            },
            T::Marble(file) => TextureKind::Marble {
                colormap: file.as_ref().map(|f| self.data_file(f, DataKind::Colormap)),
            },
            T::Fbm {
                offset,
                scale,
                h,
                lambda,
                octaves,
                threshold,
                colormap,
            } => {
                let v = [
                    self.num(offset),
                    self.num(scale),
                    self.num(h),
                    self.num(lambda),
                ];
                let oct = self.int(octaves);
                let th = self.num(threshold);
                let colormap = colormap
                    .as_ref()
                    .map(|f| self.data_file(f, DataKind::Colormap));
                TextureKind::Fbm {
                    offset: v[0]?,
                    scale: v[1]?,
                    h: v[2]?,
                    lambda: v[3]?,
                    octaves: oct?,
                    threshold: th?,
                    colormap,
                }
            }
            T::Fbmbump {
                offset,
                scale,
                h,
                lambda,
                octaves,
            } => lowered!(self, Fbmbump: offset, scale, h, lambda, octaves),
            T::Wood => TextureKind::Wood,
            T::Gloss(e) => TextureKind::Gloss {
                glossiness: self.num(e)?,
            },
            T::Cloud {
                scale,
                h,
                lambda,
                octaves,
                cthresh,
                lthresh,
                transcale,
            } => lowered!(self, Cloud: scale, h, lambda, octaves, cthresh, lthresh, transcale),
            T::Sky {
                scale,
                h,
                lambda,
                octaves,
                cthresh,
                lthresh,
            } => lowered!(self, Sky: scale, h, lambda, octaves, cthresh, lthresh),
            T::Stripe {
                surface,
                width,
                bump,
                mapping,
            } => {
                let surface = self.surface_id(surface);
                let width = self.num(width);
                let bump = self.num(bump);
                let mapping = match mapping {
                    Some(m) => self.mapping(m),
                    None => Some(Mapping::uv()),
                };
                TextureKind::Stripe {
                    surface: surface?,
                    width: width?,
                    bump: bump?,
                    mapping: mapping?,
                }
            }
            T::Windy {
                scale,
                windscale,
                chaoscale,
                bumpscale,
                octaves,
                tscale,
                hscale,
                offset,
            } => {
                lowered!(self, Windy: scale, windscale, chaoscale, bumpscale, octaves, tscale, hscale, offset)
            }
            T::Mount {
                colormap,
                turbulence,
                slope,
            } => {
                let colormap = self.data_file(colormap, DataKind::Colormap);
                let turbulence = self.num(turbulence);
                let slope = self.num(slope);
                TextureKind::Mount {
                    colormap,
                    turbulence: turbulence?,
                    slope: slope?,
                }
            }
            T::Image { file, options } => return self.image_texture(file, options),
        })
    }

    fn image_texture(
        &mut self,
        file: &ast::FileName,
        options: &[ast::ImageOption],
    ) -> Option<TextureKind> {
        let (file_ref, channels) = self.image_file(file);
        let mut tex = ImageTexture::new(file_ref, ImageComponent::Color);
        let mut ok = true;
        let mut component_span = None;
        for opt in options {
            match opt {
                ast::ImageOption::Component(k, span) => {
                    component_span = Some(*span);
                    tex.component = match k.canonical() {
                        Keyword::Ambient => ImageComponent::Ambient,
                        Keyword::Diffuse => ImageComponent::Diffuse,
                        Keyword::Specular => ImageComponent::Specular,
                        Keyword::Body => ImageComponent::Body,
                        Keyword::Reflect => ImageComponent::Reflect,
                        Keyword::Transp => ImageComponent::Transp,
                        Keyword::Specpow => ImageComponent::Specpow,
                        Keyword::Index => ImageComponent::Index,
                        Keyword::Bump => ImageComponent::Bump,
                        _ => ImageComponent::Color,
                    };
                }
                ast::ImageOption::Tile(u, v) => {
                    let u = self.num(u);
                    let v = self.num(v);
                    match (u, v) {
                        (Some(u), Some(v)) => tex.tile = [u, v],
                        _ => ok = false,
                    }
                }
                ast::ImageOption::Textsurf(spec) => match self.surface_id(spec) {
                    Some(id) => tex.textsurf = Some(id),
                    None => ok = false,
                },
                ast::ImageOption::Range(hi, lo) => {
                    let hi = self.num(hi);
                    let lo = self.num(lo);
                    match (hi, lo) {
                        (Some(hi), Some(lo)) => {
                            tex.range_hi = hi;
                            tex.range_lo = lo;
                        }
                        _ => ok = false,
                    }
                }
                ast::ImageOption::Smooth(_) => tex.smooth = true,
                ast::ImageOption::Map(m) => match self.mapping(m) {
                    Some(m) => tex.mapping = m,
                    None => ok = false,
                },
            }
        }
        let single = matches!(
            tex.component,
            ImageComponent::Reflect
                | ImageComponent::Transp
                | ImageComponent::Specpow
                | ImageComponent::Index
                | ImageComponent::Bump
        );
        if let (true, Some(3), Some(span)) = (single, channels, component_span) {
            self.image_channels(&tex.file, span);
        }
        ok.then(|| TextureKind::Image(Box::new(tex)))
    }

    /// `map uv|planar|cylindrical|spherical [origin axis axis]`, with the
    /// reference's "degenerate mapping vectors" test (EXACT.md §6.8).
    fn mapping(&mut self, m: &ast::Mapping) -> Option<Mapping> {
        let kind = match m.kind {
            ast::MapKind::Uv => MapKind::Uv,
            ast::MapKind::Planar => MapKind::Planar,
            ast::MapKind::Cylindrical => MapKind::Cylindrical,
            ast::MapKind::Spherical => MapKind::Spherical,
        };
        let vectors = match &m.vectors {
            None => None,
            Some(v) => {
                let a = self.vec3(&v[0]);
                let b = self.vec3(&v[1]);
                let c = self.vec3(&v[2]);
                Some([a?, b?, c?])
            }
        };
        if let Some([origin, a, b]) = vectors {
            let degenerate = match kind {
                // Rows u axis, v axis, u × v must be invertible (v axis first
                // in the text).
                MapKind::Planar => {
                    let (vaxis, uaxis) = (a, b);
                    Xform::matrix([uaxis, vaxis, cross(uaxis, vaxis)], origin).is_err()
                }
                MapKind::Cylindrical | MapKind::Spherical => {
                    let (axis, uaxis) = (a, b);
                    let v = cross(axis, uaxis);
                    is_zero(axis)
                        || is_zero(v)
                        || is_zero(cross(normalize_like_reference(v).0, axis))
                }
                MapKind::Uv => false,
            };
            if degenerate && !self.mute(codes::INVALID_TEXTURE, Severity::Error) {
                let d = self
                    .diag(codes::INVALID_TEXTURE, "degenerate mapping vectors", m.span, "these axes do not span a frame")
                    .with_help(match kind {
                        MapKind::Planar => "`map planar origin vaxis uaxis`: the two axes must be non-zero and not parallel",
                        _ => "`map cylindrical|spherical origin axis uaxis`: the axes must be non-zero and not parallel",
                    });
                self.emit(d);
            }
        }
        Some(Mapping {
            kind,
            vectors,
            span: Some(m.span),
        })
    }
}

/// The cylinder tests (EXACT.md §7.6): radius > 0, length ≥ ε.
fn cylinder(r: f64, base: DVec3, top: DVec3, note: &str) -> Result<NodeKind, Fail> {
    if r <= 0.0 {
        return Err(degenerate(format!(
            "radius {} is not positive{note}",
            show(r)
        )));
    }
    if is_zero(top - base) {
        return Err(degenerate(format!("the two ends are the same point{note}")));
    }
    Ok(NodeKind::Cylinder {
        radius: r,
        base,
        top,
    })
}

/// The primitive keyword's name (aliases folded).
fn keyword_name(k: Keyword) -> &'static str {
    k.canonical().as_str()
}
