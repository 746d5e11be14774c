//! Objects: instances, `object` references, primitives and their shapes.

use crate::syntax::ast::*;
use crate::syntax::token::{Keyword, Token, TokenKind};

use super::cursor::Parser;
use super::keywords::{is_component, is_transform, starts_item};
use super::{Abort, PResult};

impl<'a> Parser<'a> {
    pub(super) fn instance(&mut self, name: Option<NameDef>, k: Keyword) -> PResult<Instance> {
        let object = if k == Keyword::Object {
            self.object_reference()?
        } else {
            Object::Primitive(self.primitive(k)?)
        };
        let (transforms, textures) = self.instance_tail();
        Ok(Instance {
            name,
            object,
            transforms,
            textures,
        })
    }

    /// Transforms then textures after an object. Errors inside are reported
    /// and the broken transform or texture is skipped.
    pub(super) fn instance_tail(&mut self) -> (Vec<Transform>, Vec<Texture>) {
        let transforms = self.transforms().unwrap_or_default();
        let mut textures = Vec::new();
        while self.at_keyword(Keyword::Texture) {
            match self.texture() {
                Ok(t) => textures.push(t),
                Err(Abort) => {
                    // Skip the rest of the broken texture.
                    loop {
                        let t = self.peek();
                        match t.kind {
                            TokenKind::Eof => break,
                            TokenKind::Keyword(k)
                                if starts_item(k) || k == Keyword::End || k == Keyword::Texture =>
                            {
                                break
                            }
                            _ => {
                                self.bump();
                            }
                        }
                    }
                }
            }
        }
        (transforms, textures)
    }

    pub(super) fn object_reference(&mut self) -> PResult<Object> {
        let kw = self.bump();
        // `object NAME` or `object SURFACE NAME`: an identifier followed by
        // another identifier or a component keyword is a surface.
        let surface = if self.surface_before_name() {
            Some(self.surface_spec()?)
        } else {
            None
        };
        // `object sphere` at the end of a line: a keyword meant as the name.
        let ends_reference = |p: &Parser, t: Token| match t.kind {
            TokenKind::Eof => true,
            TokenKind::Keyword(k) => {
                is_transform(k) || k == Keyword::Texture || p.starts_line(t.span)
            }
            _ => p.starts_line(t.span),
        };
        let next = self.peek_n(1);
        if ends_reference(self, next) && self.keyword_as_name("an object name", |_| true).is_some()
        {
            // Reported; no object can have that name, so the reference
            // is dropped rather than reported as undefined too.
            return Err(Abort);
        }
        let name = self.name("an object name")?;
        Ok(Object::Reference {
            keyword_span: kw.span,
            surface,
            name,
        })
    }

    /// For `object` and `heightfield`: does a surface come before the name?
    pub(super) fn surface_before_name(&mut self) -> bool {
        let t = self.peek();
        match t.kind {
            TokenKind::Keyword(Keyword::Cursurf) => true,
            TokenKind::Keyword(k) if is_component(k) => true,
            TokenKind::Ident => {
                let next = self.peek_n(1);
                match next.kind {
                    TokenKind::Ident | TokenKind::Path => true,
                    TokenKind::Keyword(k) => is_component(k),
                    _ => false,
                }
            }
            _ => false,
        }
    }

    pub(super) fn primitive(&mut self, k: Keyword) -> PResult<Primitive> {
        let kw = self.bump();
        let surface = if k == Keyword::Heightfield {
            if self.surface_before_name() {
                Some(self.surface_spec()?)
            } else {
                None
            }
        } else if self.at_surface_start() {
            Some(self.surface_spec()?)
        } else {
            None
        };
        let shape = self.shape(k, kw)?;
        Ok(Primitive {
            keyword: k,
            keyword_span: kw.span,
            surface,
            shape,
        })
    }

    pub(super) fn shape(&mut self, k: Keyword, kw: Token) -> PResult<Shape> {
        use Keyword as K;
        Ok(match k {
            K::Sphere => {
                let [radius, x, y, z] = self.numbers_exact::<4>(kw, "radius and centre")?;
                Shape::Sphere {
                    radius,
                    center: [x, y, z],
                }
            }
            K::Box => {
                let n = self.numbers_exact::<6>(kw, "two opposite corners")?;
                let [a, b, c, d, e, f] = n;
                Shape::Box {
                    corner1: [a, b, c],
                    corner2: [d, e, f],
                }
            }
            K::Torus => {
                let [major, minor, cx, cy, cz, ax, ay, az] =
                    self.numbers_exact::<8>(kw, "two radii, centre and axis")?;
                Shape::Torus {
                    major,
                    minor,
                    center: [cx, cy, cz],
                    axis: [ax, ay, az],
                }
            }
            K::Blob => {
                let numbers = self.numbers_greedy();
                if numbers.len() < 6 || (numbers.len() - 1) % 5 != 0 {
                    self.arity_error(
                        kw,
                        &numbers,
                        "a threshold and then 5 numbers (strength, radius, x y z) per metaball",
                    );
                    return Err(Abort);
                }
                let mut it = numbers.into_iter();
                let threshold = it.next().ok_or(Abort)?;
                let mut balls = Vec::new();
                while let (Some(strength), Some(radius), Some(x), Some(y), Some(z)) =
                    (it.next(), it.next(), it.next(), it.next(), it.next())
                {
                    balls.push(Metaball {
                        strength,
                        radius,
                        center: [x, y, z],
                    });
                }
                Shape::Blob { threshold, balls }
            }
            K::Cylinder => {
                let [r, bx, by, bz, tx, ty, tz] =
                    self.numbers_exact::<7>(kw, "radius, base and top")?;
                Shape::Cylinder {
                    radius: r,
                    base: [bx, by, bz],
                    top: [tx, ty, tz],
                }
            }
            K::Cone => {
                let [rb, bx, by, bz, rt, tx, ty, tz] =
                    self.numbers_exact::<8>(kw, "base radius and point, top radius and point")?;
                Shape::Cone {
                    base_radius: rb,
                    base: [bx, by, bz],
                    top_radius: rt,
                    top: [tx, ty, tz],
                }
            }
            K::Disc => {
                let [r, cx, cy, cz, nx, ny, nz] =
                    self.numbers_exact::<7>(kw, "radius, centre and normal")?;
                Shape::Disc {
                    radius: r,
                    center: [cx, cy, cz],
                    normal: [nx, ny, nz],
                }
            }
            K::Plane => {
                let [px, py, pz, nx, ny, nz] =
                    self.numbers_exact::<6>(kw, "a point and a normal")?;
                Shape::Plane {
                    point: [px, py, pz],
                    normal: [nx, ny, nz],
                }
            }
            K::Triangle => {
                let numbers = self.numbers_greedy();
                let mut it = numbers.iter().cloned();
                let mut take3 = || -> Option<Vec3> { Some([it.next()?, it.next()?, it.next()?]) };
                let vertices = match numbers.len() {
                    9 => {
                        let (a, b, c) = (take3(), take3(), take3());
                        match (a, b, c) {
                            (Some(a), Some(b), Some(c)) => [
                                Vertex {
                                    point: a,
                                    normal: None,
                                    uv: None,
                                },
                                Vertex {
                                    point: b,
                                    normal: None,
                                    uv: None,
                                },
                                Vertex {
                                    point: c,
                                    normal: None,
                                    uv: None,
                                },
                            ],
                            _ => return Err(Abort),
                        }
                    }
                    18 => {
                        let mut v = Vec::with_capacity(3);
                        for _ in 0..3 {
                            match (take3(), take3()) {
                                (Some(p), Some(n)) => v.push(Vertex {
                                    point: p,
                                    normal: Some(n),
                                    uv: None,
                                }),
                                _ => return Err(Abort),
                            }
                        }
                        let [a, b, c]: [Vertex; 3] = v.try_into().map_err(|_| Abort)?;
                        [a, b, c]
                    }
                    _ => {
                        self.arity_error(kw, &numbers, "9 numbers (three vertices) or 18 (vertex, normal, vertex, normal, vertex, normal)");
                        return Err(Abort);
                    }
                };
                Shape::Triangle(Box::new(vertices))
            }
            K::Triangleuv => {
                let numbers = self.numbers_greedy();
                if numbers.len() != 24 {
                    self.arity_error(
                        kw,
                        &numbers,
                        "24 numbers: for each of the three vertices its position, normal and u v",
                    );
                    return Err(Abort);
                }
                let mut it = numbers.into_iter();
                let mut vertices = Vec::with_capacity(3);
                for _ in 0..3 {
                    let mut next = || it.next().ok_or(Abort);
                    let point = [next()?, next()?, next()?];
                    let normal = [next()?, next()?, next()?];
                    let uv = [next()?, next()?];
                    vertices.push(Vertex {
                        point,
                        normal: Some(normal),
                        uv: Some(uv),
                    });
                }
                let [a, b, c]: [Vertex; 3] = vertices.try_into().map_err(|_| Abort)?;
                Shape::Triangle(Box::new([a, b, c]))
            }
            K::Poly | K::Polygon => {
                let numbers = self.numbers_greedy();
                if numbers.len() < 9 || numbers.len() % 3 != 0 {
                    self.arity_error(kw, &numbers, "3 or more vertices of 3 numbers each");
                    return Err(Abort);
                }
                let mut vertices = Vec::with_capacity(numbers.len() / 3);
                let mut it = numbers.into_iter();
                while let (Some(x), Some(y), Some(z)) = (it.next(), it.next(), it.next()) {
                    vertices.push([x, y, z]);
                }
                Shape::Poly { vertices }
            }
            K::Heightfield => Shape::Heightfield {
                file: self.file_name("a height field file name")?,
            },
            _ => return Err(self.expected("a primitive")),
        })
    }
}
