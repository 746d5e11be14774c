//! Surfaces (LANGUAGE.md §10) and `applysurf` (§13).

use super::names::{suggest, SurfEntry};
use super::Lowerer;
use crate::diagnostic::{codes, Severity};
use crate::scene::{Surface, SurfaceId, SurfaceOrigin};
use crate::span::Span;
use crate::syntax::ast::{Component, ComponentKind, Name, SurfaceBase, SurfaceSpec};

/// What a surface specification resolves to.
pub(super) enum Resolved {
    /// A bare name or a bare `cursurf`: the existing surface, shared.
    Shared(SurfaceId),
    /// A new surface value (not yet in the arena).
    Built(Box<Surface>),
    /// The base could not be resolved (reported, or poisoned).
    Failed,
}

impl Lowerer {
    /// Resolves a specification without adding anything to the arena.
    pub(super) fn resolve_surface(&mut self, spec: &SurfaceSpec) -> Resolved {
        let base = match spec.base {
            SurfaceBase::New => None,
            SurfaceBase::Named(name) => match self.lookup_surface(name) {
                Some(id) => Some(id),
                None => return Resolved::Failed,
            },
            // `cursurf` is the current applysurf surface, or the default
            // surface when there is none.
            SurfaceBase::Cursurf(_) => Some(self.applied().unwrap_or(SurfaceId::DEFAULT)),
        };
        match base {
            Some(id) if spec.components.is_empty() => Resolved::Shared(id),
            Some(id) => {
                let mut s = self.scene.surface(id).clone();
                s.name = None;
                s.origin = SurfaceOrigin::CopyOf(id);
                s.span = spec.span;
                self.apply_components(&mut s, &spec.components);
                Resolved::Built(Box::new(s))
            }
            None => {
                let mut s = Surface::new_surface(spec.span);
                self.apply_components(&mut s, &spec.components);
                Resolved::Built(Box::new(s))
            }
        }
    }

    /// Resolves a specification to an arena entry (a modified or new
    /// surface is added); `None` if it failed.
    pub(super) fn surface_id(&mut self, spec: &SurfaceSpec) -> Option<SurfaceId> {
        match self.resolve_surface(spec) {
            Resolved::Shared(id) => Some(id),
            Resolved::Built(s) => Some(self.add_surface(*s)),
            Resolved::Failed => None,
        }
    }

    pub(super) fn add_surface(&mut self, s: Surface) -> SurfaceId {
        self.scene.surfaces.push(s);
        SurfaceId(self.scene.surfaces.len() as u32 - 1)
    }

    /// The surface of the last name looked up, if `name` is spelled the
    /// same: a scene of a million primitives names one surface a million
    /// times. Compares bytes (no character-boundary checks, no call), so it
    /// is cheap enough to try before [`Lowerer::lookup_surface`].
    #[inline]
    pub(super) fn remembered_surface(&self, name: Name) -> Option<SurfaceId> {
        let (last, id) = self.last_surface.as_ref()?;
        let text = self.unit.text.as_bytes().get(name.span.range())?;
        let last = last.as_bytes();
        (last.len() == text.len() && last.iter().zip(text).all(|(x, y)| x == y)).then_some(*id)
    }

    /// Looks a surface name up, reporting RS020 if it is not defined.
    pub(super) fn lookup_surface(&mut self, name: Name) -> Option<SurfaceId> {
        let text = self.text(name.span);
        if let Some((last, id)) = &self.last_surface {
            // Names are short: a byte loop beats a call to `memcmp`.
            let (a, b) = (last.as_bytes(), text.as_bytes());
            if a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x == y) {
                return Some(*id);
            }
        }
        match self.surfaces.get(text) {
            Some(SurfEntry::Defined { id, .. }) => {
                let id = *id;
                self.last_surface = Some((text.into(), id));
                return Some(id);
            }
            Some(SurfEntry::Poisoned) => return None,
            None => {}
        }
        let text = text.to_string();
        if self.mute(codes::UNDEFINED_SURFACE, Severity::Error) {
            return None;
        }
        let mut d = self.diag(
            codes::UNDEFINED_SURFACE,
            format!("undefined surface `{text}`"),
            name.span,
            "no surface of this name is defined before this point",
        );
        if self.vars.contains_key(text.as_str())
            || super::names::Predefined::lookup(&text).is_some()
        {
            // `sphere r 0 0 0` reads `r` as a surface name (LANGUAGE.md §4.1).
            d = d.with_help(format!(
                "`{text}` is a variable: variables must be written in parentheses: `({text})`"
            ));
        } else if let Some(s) = suggest(&text, self.surfaces.keys().map(|k| &**k)) {
            d = d.with_help(format!("did you mean `{s}`?"));
            self.scene.names_in_errors.insert(s.into());
        } else {
            d = d.with_help(format!("define it first: `surface {text} diffuse …`"));
        }
        self.emit(d);
        None
    }

    /// Applies surface components in order (repeats overwrite). A component
    /// whose numbers could not be computed is skipped.
    fn apply_components(&mut self, s: &mut Surface, components: &[Component]) {
        // A value that could not be computed leaves the field as it was.
        fn set<T>(field: &mut T, value: Option<T>) {
            if let Some(v) = value {
                *field = v;
            }
        }
        for c in components {
            match &c.kind {
                ComponentKind::Ambient(v) => set(&mut s.ambient, self.color(v)),
                ComponentKind::Diffuse(v) => set(&mut s.diffuse, self.color(v)),
                ComponentKind::Specular(v) => set(&mut s.specular, self.color(v)),
                ComponentKind::Body(v) => set(&mut s.body, self.color(v)),
                ComponentKind::Specpow(e) => set(&mut s.specpow, self.num(e)),
                ComponentKind::Extinct(e) => set(&mut s.extinct, self.num(e)),
                ComponentKind::Reflect(e) => set(&mut s.reflect, self.num(e)),
                ComponentKind::Transp(e) => set(&mut s.transp, self.num(e)),
                ComponentKind::Index(e) => set(&mut s.index, self.num(e)),
                ComponentKind::Translu {
                    strength,
                    color,
                    exponent,
                } => {
                    let k = self.num(strength);
                    let c = self.color(color);
                    let x = self.num(exponent);
                    if let (Some(k), Some(c), Some(x)) = (k, c, x) {
                        s.translucency = k;
                        s.translu_color = c;
                        s.translu_exponent = x;
                    }
                }
                ComponentKind::Noshadow => s.noshadow = true,
            }
        }
    }

    /// `surface NAME [Surface]`: a named copy, global even inside an
    /// aggregate.
    pub(super) fn surface_def(&mut self, name: Name, spec: Option<&SurfaceSpec>, span: Span) {
        let text: Box<str> = self.text(name.span).into();
        let mut surface = match spec {
            // `surface NAME` alone: a new all-default ("black") surface.
            None => Surface::new_surface(span),
            Some(spec) => match self.resolve_surface(spec) {
                Resolved::Shared(id) => {
                    let mut s = self.scene.surface(id).clone();
                    s.origin = SurfaceOrigin::CopyOf(id);
                    s
                }
                Resolved::Built(s) => *s,
                Resolved::Failed => {
                    self.last_surface = None;
                    self.surfaces.insert(text, SurfEntry::Poisoned);
                    return;
                }
            },
        };
        surface.name = Some(text.clone());
        surface.span = span;
        if let Some(spec) = spec {
            self.check_index(&surface, spec);
        }
        let first = match self.surfaces.get(&*text) {
            Some(SurfEntry::Defined { first, .. }) => {
                let first = *first;
                self.surface_redefined(&text, name.span, first);
                first
            }
            _ => name.span,
        };
        let id = self.add_surface(surface);
        self.last_surface = None;
        self.surfaces.insert(text, SurfEntry::Defined { id, first });
    }

    fn surface_redefined(&mut self, text: &str, at: Span, first: Span) {
        if self.mute(codes::SURFACE_REDEFINED, Severity::Warning) {
            return;
        }
        let d = self
            .diag(
                codes::SURFACE_REDEFINED,
                format!("surface `{text}` is defined again"),
                at,
                "redefined here; later uses get this definition",
            )
            .with_help("the reference warns \"Redefinition of surface\"; rename one of them if both are meant");
        let d = self.note(d, "first defined here", first);
        self.emit(d);
    }

    /// A surface definition with transp > 0 and index ≤ 0 is fatal in the
    /// reference (LANGUAGE.md §10.3).
    fn check_index(&mut self, s: &Surface, spec: &SurfaceSpec) {
        if !(s.transp > 0.0 && s.index <= 0.0) || self.mute(codes::INVALID_SURFACE, Severity::Error)
        {
            return;
        }
        let find = |want: fn(&ComponentKind) -> bool| {
            spec.components
                .iter()
                .rev()
                .find(|c| want(&c.kind))
                .map(|c| c.span)
        };
        let index = find(|k| matches!(k, ComponentKind::Index(_)));
        let transp = find(|k| matches!(k, ComponentKind::Transp(_)));
        let at = index.or(transp).unwrap_or(spec.span);
        let mut d = self
            .diag(
                codes::INVALID_SURFACE,
                format!(
                    "a transparent surface needs a positive index of refraction, not {}",
                    super::expr::show(s.index)
                ),
                at,
                "index of refraction ≤ 0",
            )
            .with_help("the reference stops here; ordinary glass has index 1.5");
        if let (Some(t), Some(_)) = (transp, index) {
            d = self.label(d, t, "transparent");
        }
        self.emit(d);
    }

    /// `applysurf Surface`: the current surface for the rest of the scope.
    pub(super) fn applysurf(&mut self, spec: &SurfaceSpec) {
        if let Some(id) = self.surface_id(spec) {
            self.frame().applied = Some(id);
        }
    }
}
