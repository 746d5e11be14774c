//! Lights and the atmosphere.

use glam::DVec3;
use serde::Serialize;

use super::surface::Color;
use crate::span::Span;

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Light {
    pub color: Color,
    pub kind: LightKind,
    pub noshadow: bool,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SpotAngles {
    /// Half-angle in degrees inside which the spot is at full strength.
    pub inner: f64,
    /// Half-angle in degrees outside which it gives no light.
    pub outer: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "type")]
pub enum LightKind {
    Point {
        position: DVec3,
    },
    /// Light arriving from `direction` (pointing toward the light).
    Directional {
        direction: DVec3,
    },
    Extended {
        radius: f64,
        position: DVec3,
    },
    Spot {
        position: DVec3,
        at: DVec3,
        coef: f64,
        /// `None` when the angles were not written: the reference then stores
        /// 0 and 0 and the light gives no light at all (LANGUAGE.md §9).
        angles: Option<SpotAngles>,
    },
    /// Parallelogram light: corner, and the two *points* ending its edges.
    Area {
        corner: DVec3,
        u_end: DVec3,
        u_samples: i32,
        v_end: DVec3,
        v_samples: i32,
    },
}

impl LightKind {
    pub fn name(&self) -> &'static str {
        match self {
            LightKind::Point { .. } => "point",
            LightKind::Directional { .. } => "directional",
            LightKind::Extended { .. } => "extended",
            LightKind::Spot { .. } => "spot",
            LightKind::Area { .. } => "area",
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Effect {
    pub kind: EffectKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "type")]
pub enum EffectKind {
    Fog {
        color: Color,
        thinness: Color,
    },
    Mist {
        color: Color,
        thinness: Color,
        zero: f64,
        scale: f64,
    },
    Fogdeck {
        altitude: f64,
        offset: f64,
        scale: DVec3,
        chaoscale: f64,
        octaves: i32,
        color: Color,
        thinness: Color,
    },
}

/// The medium around the camera: `atmosphere [index] effects…`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Atmosphere {
    /// Index of refraction of the air, truncated to an integer as the
    /// reference does (`atmosphere 1.33` gives 1).
    pub index: f64,
    /// The index as written, before truncation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub written_index: Option<f64>,
    /// In the order written (the reference applies them in reverse).
    pub effects: Vec<Effect>,
}

impl Default for Atmosphere {
    fn default() -> Self {
        Atmosphere {
            index: 1.0,
            written_index: None,
            effects: Vec::new(),
        }
    }
}
