//! Surfaces as the shader uses them, and blending (EXACT.md §4.2, §6.10).

use super::math::*;
use crate::scene::Surface;

/// A surface (a copy is modified by textures at every hit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surf {
    pub amb: Rgb,
    pub diff: Rgb,
    pub spec: Rgb,
    pub translu_color: Rgb,
    pub body: Rgb,
    pub specpow: f64,
    /// Transmitted-highlight exponent.
    pub stexp: f64,
    pub reflect: f64,
    pub transp: f64,
    pub translucency: f64,
    pub extinct: f64,
    pub index: f64,
    pub noshadow: bool,
}

impl Surf {
    pub fn from_scene(s: &Surface) -> Surf {
        Surf {
            amb: rgb(s.ambient),
            diff: rgb(s.diffuse),
            spec: rgb(s.specular),
            translu_color: rgb(s.translu_color),
            body: rgb(s.body),
            specpow: s.specpow,
            stexp: s.translu_exponent,
            reflect: s.reflect,
            transp: s.transp,
            translucency: s.translucency,
            extinct: s.extinct,
            index: s.index,
            noshadow: s.noshadow,
        }
    }

    /// The scene surface `base` with this one's values (its name and span
    /// kept).
    pub fn to_scene(&self, base: &Surface) -> Surface {
        let color = |c: Rgb| crate::scene::Color::new(c[0], c[1], c[2]);
        Surface {
            ambient: color(self.amb),
            diffuse: color(self.diff),
            specular: color(self.spec),
            translu_color: color(self.translu_color),
            body: color(self.body),
            specpow: self.specpow,
            translu_exponent: self.stexp,
            reflect: self.reflect,
            transp: self.transp,
            translucency: self.translucency,
            extinct: self.extinct,
            index: self.index,
            noshadow: self.noshadow,
            ..base.clone()
        }
    }

    /// `blend(self, other, p1, p2)`.
    pub fn blend(&mut self, o: &Surf, p1: f64, p2: f64) {
        if p2 < EPS {
            return;
        }
        let mix = |a: f64, b: f64| a * p1 + b * p2;
        let mixc = |a: Rgb, b: Rgb| [mix(a[0], b[0]), mix(a[1], b[1]), mix(a[2], b[2])];
        self.amb = mixc(self.amb, o.amb);
        self.diff = mixc(self.diff, o.diff);
        self.spec = mixc(self.spec, o.spec);
        self.translu_color = mixc(self.translu_color, o.translu_color);
        self.body = mixc(self.body, o.body);
        self.specpow = mix(self.specpow, o.specpow);
        self.stexp = mix(self.stexp, o.stexp);
        self.reflect = mix(self.reflect, o.reflect);
        self.transp = mix(self.transp, o.transp);
        self.translucency = mix(self.translucency, o.translucency);
        self.extinct = mix(self.extinct, o.extinct);
        self.index = mix(self.index, o.index);
        self.noshadow = if p1 < EPS {
            o.noshadow
        } else {
            self.noshadow && o.noshadow
        };
    }
}
