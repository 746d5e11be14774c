//! Camera, image and animation settings, with the reference's defaults.

use glam::DVec3;
use serde::Serialize;

use super::surface::Color;
use super::FileRef;
use crate::span::Span;

/// A setting: its value, where it was set (`None` = the default), and the
/// other occurrences that did not take effect (earlier ones for "last wins"
/// settings, later ones for "first wins").
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Setting<T> {
    pub value: T,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub span: Option<Span>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub overridden: Vec<Span>,
}

impl<T> Setting<T> {
    pub fn new(value: T) -> Setting<T> {
        Setting {
            value,
            span: None,
            overridden: Vec::new(),
        }
    }

    /// A later occurrence replaces the value ("last wins").
    pub fn set(&mut self, value: T, span: Span) {
        if let Some(old) = self.span.replace(span) {
            self.overridden.push(old);
        }
        self.value = value;
    }

    /// A later occurrence is ignored ("first wins"); returns false then.
    pub fn set_first(&mut self, value: T, span: Span) -> bool {
        if self.span.is_some() {
            self.overridden.push(span);
            return false;
        }
        self.span = Some(span);
        self.value = value;
        true
    }

    pub fn is_set(&self) -> bool {
        self.span.is_some()
    }
}

/// Horizontal and (optional) vertical field of view, full angles in degrees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Fov {
    pub horizontal: f64,
    /// `None`: derived after parsing as `horizontal · yres / xres` (a linear
    /// ratio of angles, as the reference does). A written −1 also means this.
    pub vertical: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Camera {
    /// Default (0, −10, 0) (the guide's −8 is wrong).
    pub eye: Setting<DVec3>,
    pub look: Setting<DVec3>,
    pub up: Setting<DVec3>,
    pub fov: Setting<Fov>,
    /// Half-width of the square lens; 0 = pinhole.
    pub aperture: Setting<f64>,
    /// `None`: the eye–look distance (a written −1 also means this).
    pub focaldist: Setting<Option<f64>>,
    /// Required for stereo rendering only.
    pub eyesep: Setting<Option<f64>>,
    /// Transforms written after `eyep`: parsed and ignored by the reference.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub eyep_transforms: Vec<Span>,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            eye: Setting::new(DVec3::new(0.0, -10.0, 0.0)),
            look: Setting::new(DVec3::ZERO),
            up: Setting::new(DVec3::Z),
            fov: Setting::new(Fov {
                horizontal: 45.0,
                vertical: None,
            }),
            aperture: Setting::new(0.0),
            focaldist: Setting::new(None),
            eyesep: Setting::new(None),
            eyep_transforms: Vec::new(),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FilterKind {
    Box,
    Gauss,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Filter {
    pub kind: FilterKind,
    /// `None`: the kind's default (box 1.0, gauss 1.8).
    pub width: Option<f64>,
}

impl Filter {
    pub fn effective_width(&self) -> f64 {
        self.width.unwrap_or(match self.kind {
            FilterKind::Box => 1.0,
            FilterKind::Gauss => 1.8,
        })
    }
}

/// `report [verbose] [quiet] [freq] [file]`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    pub verbose: bool,
    pub quiet: bool,
    /// Progress line every `frequency` scanlines (≥ 1).
    pub frequency: i32,
    /// Only the first file name counts.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<FileRef>,
}

impl Default for Report {
    fn default() -> Self {
        Report {
            verbose: false,
            quiet: false,
            frequency: 10,
            file: None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Resolution {
    pub x: i32,
    pub y: i32,
}

/// Image and quality options (LANGUAGE.md §7), with the program's defaults.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Options {
    /// `screen`/`resolution`, default 512 × 512.
    pub screen: Setting<Resolution>,
    /// `window minx maxx miny maxy`; first wins; `None` = the whole screen.
    pub window: Setting<Option<[i32; 4]>>,
    /// `crop left right bottom top`, default 0 1 0 1.
    pub crop: Setting<[f64; 4]>,
    /// `sample N`: 1…8, default 3.
    pub samples: Setting<i32>,
    /// Default on; only `jitter`/`nojitter` after `sample` change it.
    pub jitter: Setting<bool>,
    pub filter: Setting<Filter>,
    /// Default 0.2 0.15 0.3 (the guide's 0.25 0.2 0.4 is wrong).
    pub contrast: Setting<Color>,
    /// Default 0.002 (the quick reference's 0.001 is wrong).
    pub cutoff: Setting<Color>,
    /// Default 5 (the guide's 15 is wrong); negative values become 0.
    pub maxdepth: Setting<i32>,
    pub background: Setting<Color>,
    /// First wins.
    pub outfile: Setting<Option<FileRef>>,
    pub report: Setting<Report>,
    /// Every `shadowtransp` keyword, in order. Each one toggles; shadows
    /// through transparent objects are attenuated (on) when the count is
    /// even.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub shadowtransp: Vec<Span>,
}

impl Options {
    /// Whether transparent objects attenuate shadows (before any `-o`).
    pub fn shadow_transparency(&self) -> bool {
        self.shadowtransp.len() % 2 == 0
    }
}

impl Default for Options {
    fn default() -> Self {
        Options {
            screen: Setting::new(Resolution { x: 512, y: 512 }),
            window: Setting::new(None),
            crop: Setting::new([0.0, 1.0, 0.0, 1.0]),
            samples: Setting::new(3),
            jitter: Setting::new(true),
            filter: Setting::new(Filter {
                kind: FilterKind::Box,
                width: None,
            }),
            contrast: Setting::new(Color::new(0.2, 0.15, 0.3)),
            cutoff: Setting::new(Color::gray(0.002)),
            maxdepth: Setting::new(5),
            background: Setting::new(Color::BLACK),
            outfile: Setting::new(None),
            report: Setting::new(Report::default()),
            shadowtransp: Vec::new(),
        }
    }
}

/// `frames`, `starttime`, `shutter`, `framelength`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Animation {
    pub frames: Setting<i32>,
    pub starttime: Setting<f64>,
    pub shutter: Setting<f64>,
    pub framelength: Setting<f64>,
}

impl Default for Animation {
    fn default() -> Self {
        Animation {
            frames: Setting::new(1),
            starttime: Setting::new(0.0),
            shutter: Setting::new(0.0),
            framelength: Setting::new(1.0),
        }
    }
}
