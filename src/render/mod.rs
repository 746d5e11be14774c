//! The reference tracer: renders a [`crate::scene::Scene`] as the original
//! rayshade 4.0.6 does, pixel for pixel (`shared/spec/EXACT.md` is the
//! blueprint; sections are cited throughout), and fast: a BVH over every
//! aggregate and all cores where the random stream allows it (see
//! `docs/render.md`).
//!
//! Layout (pbrt-like): [`camera`], [`shapes`] (one file per primitive),
//! [`accel`] (graph traversal, lists, CSG, [`accel::bvh`]), [`material`],
//! [`light`], [`texture`], [`integrator`] (shading, shadows, refraction,
//! atmosphere), [`driver`] (the adaptive sampling driver), [`build`]
//! (scene model → render scene), [`output`] (quantisation, files).

// The code follows the reference's arithmetic literally: comparisons are
// written out in its order (not as ranges or clamps, which could reorder
// NaN handling), branches mirror its rule lists even where two give the
// same value, check values keep all the digits EXACT.md prints, and
// channels are indexed in their order.
#![allow(
    clippy::manual_range_contains,
    clippy::if_same_then_else,
    clippy::excessive_precision,
    clippy::needless_range_loop,
    clippy::manual_clamp
)]

pub mod accel;
pub mod build;
pub mod camera;
pub mod ctx;
pub mod driver;
pub mod footprint;
pub mod integrator;
pub mod light;
pub mod material;
pub mod math;
pub mod output;
pub mod rng;
pub mod sampling;
pub mod shapes;
pub mod stats;
pub mod texture;
pub mod tile;
pub mod verify;
pub mod world;

#[cfg(test)]
mod tests;

use std::time::Instant;

use crate::scene::options::FilterKind;
use crate::scene::Scene;
use camera::{Camera, CameraInput, Eye};
use ctx::Ctx;
use driver::{FrameSetup, Window};
use integrator::{ShadeOptions, Shader};
use math::Rgb;
pub use output::Frame;
use rng::Drand48;
use sampling::Sampling;
use stats::Stats;

/// How the random stream is handled (see `docs/render.md`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// Exact; parallel when every row's stream position is known in
    /// advance, the reference's sequential procedure otherwise.
    #[default]
    Auto,
    /// Always the reference's sequential procedure.
    Exact,
    /// Parallel always: where the exact stream would need the sequential
    /// procedure, bands of rows are rendered independently, each with its
    /// own position in the stream (the same sampling, other noise).
    Fast,
}

/// Command-line settings; `Some` values are "protected": they win over the
/// file (LANGUAGE.md §18).
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    pub resolution: Option<(i32, i32)>,
    pub samples: Option<i32>,
    /// Number of `-j` toggles.
    pub jitter_toggles: u32,
    /// `-p`: no shadows, depth 0, 1 jittered sample.
    pub preview: bool,
    pub maxdepth: Option<i32>,
    pub cutoff: Option<Rgb>,
    pub contrast: Option<Rgb>,
    pub window: Option<[i32; 4]>,
    pub crop: Option<[f64; 4]>,
    /// `-G` (default 1).
    pub gamma: Option<f64>,
    pub no_shadows: bool,
    /// Number of `-o` toggles.
    pub shadowtransp_toggles: u32,
    /// Number of `-s` toggles.
    pub cache_toggles: u32,
    /// Number of `-g` toggles.
    pub gauss_toggles: u32,
    pub flip: bool,
    pub eye: Eye,
    pub eyesep: Option<f64>,
    pub frames: Option<i32>,
    pub first_frame: i32,
    pub mode: Mode,
    /// `--tile I/N`: only band I of N of the window's rows, each pixel as
    /// the whole render gives it.
    pub tile: Option<tile::Band>,
}

/// Why a scene cannot be rendered.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderError {
    pub message: String,
    /// The command line's settings are at fault (a `-W` window outside the
    /// screen, `-l` without an eye separation), not the scene: a usage
    /// error.
    pub usage: bool,
    /// The diagnostic code, where it is not the generic invalid option,
    /// and what to do.
    pub code: Option<crate::diagnostic::codes::Code>,
    pub help: Option<String>,
}

impl RenderError {
    /// A problem of the scene.
    pub fn scene(message: impl Into<String>) -> RenderError {
        RenderError {
            message: message.into(),
            usage: false,
            code: None,
            help: None,
        }
    }

    /// A problem of the command line's settings.
    pub fn usage(message: impl Into<String>) -> RenderError {
        RenderError {
            message: message.into(),
            usage: true,
            code: None,
            help: None,
        }
    }
}

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for RenderError {}

/// The result of a run.
pub struct Rendered {
    pub frames: Vec<Frame>,
    pub stats: Stats,
    pub seconds: f64,
    /// Of `seconds`, the part spent building the world (the scene graph
    /// and its acceleration structures) before the first ray.
    pub build_seconds: f64,
    /// Whether the stream was reproduced exactly.
    pub exact: bool,
    /// Gamma to quantise with.
    pub gamma: f64,
    /// The whole image (the window) in pixels, width and height; the frames
    /// hold the rows `rows` of it (all of them but with `--tile`).
    pub window: (usize, usize),
    pub rows: std::ops::Range<usize>,
}

/// Progress callbacks: total rows, then one call per finished row.
pub trait Progress: Sync {
    fn start(&self, _rows: u64) {}
    fn rows(&self, _n: u64) {}
}

/// No progress reporting.
pub struct NoProgress;
impl Progress for NoProgress {}

/// The settings after merging file and command line.
struct Settings {
    xres: i32,
    yres: i32,
    n: usize,
    jitter: bool,
    filter: FilterKind,
    fw: f64,
    contrast: Rgb,
    cutoff: Rgb,
    maxdepth: u32,
    window: Window,
    no_shadows: bool,
    shadow_transp: bool,
    cache: bool,
}

fn settings(scene: &Scene, o: &RenderOptions) -> Result<Settings, RenderError> {
    let so = &scene.options;
    let (xres, yres) = o
        .resolution
        .unwrap_or((so.screen.value.x, so.screen.value.y));
    if xres < 1 || yres < 1 {
        let message = format!("invalid resolution {xres}×{yres}");
        return Err(if o.resolution.is_some() {
            RenderError::usage(message)
        } else {
            RenderError::scene(message)
        });
    }
    let mut n = o.samples.unwrap_or(so.samples.value);
    let mut jitter = if o.jitter_toggles > 0 {
        o.jitter_toggles % 2 == 0
    } else {
        so.jitter.value
    };
    let mut maxdepth = o.maxdepth.unwrap_or(so.maxdepth.value).max(0);
    let mut no_shadows = o.no_shadows;
    if o.preview {
        no_shadows = true;
        maxdepth = 0;
        n = 1;
        jitter = true;
    }
    if !(1..=8).contains(&n) {
        let message = format!("{n} samples per side is not supported: use 1 to 8");
        return Err(if o.samples.is_some() {
            RenderError::usage(message)
        } else {
            RenderError::scene(message)
        });
    }
    let mut filter = so.filter.value;
    if !so.filter.is_set() && o.gauss_toggles % 2 == 1 {
        filter.kind = FilterKind::Gauss;
    }
    let fw = filter.effective_width();
    // Window and crop (EXACT.md §3.4).
    let [wx0, wx1, wy0, wy1] = o
        .window
        .or(so.window.value)
        .unwrap_or([0, xres - 1, 0, yres - 1]);
    let mut crop = o.crop.unwrap_or(so.crop.value);
    for k in [0, 2] {
        if crop[k] > crop[k + 1] {
            crop.swap(k, k + 1);
        }
    }
    for c in crop.iter_mut() {
        *c = c.clamp(0.0, 1.0);
    }
    let (xw, yw) = (wx1 - wx0, wy1 - wy0);
    let minx = (wx0 as f64 + crop[0] * xw as f64) as i32;
    let maxx = (wx0 as f64 + crop[1] * xw as f64) as i32;
    let miny = (wy0 as f64 + crop[2] * yw as f64) as i32;
    let maxy = (wy0 as f64 + crop[3] * yw as f64) as i32;
    if minx < 0 || miny < 0 || maxx >= xres || maxy >= yres || maxx < minx || maxy < miny {
        let message = format!(
            "the window (columns {wx0} to {wx1}, rows {wy0} to {wy1}) lies outside the {xres}×{yres} screen"
        );
        // The command line's -W, or its -R against the file's window.
        return Err(if o.window.is_some() || o.resolution.is_some() {
            RenderError::usage(format!(
                "{message}: -W counts columns and rows from 0, below the resolution"
            ))
        } else {
            RenderError::scene(message)
        });
    }
    let c = |c: crate::scene::Color| [c.r, c.g, c.b];
    Ok(Settings {
        xres,
        yres,
        n: n as usize,
        jitter,
        filter: filter.kind,
        fw,
        contrast: o.contrast.unwrap_or(c(so.contrast.value)),
        cutoff: o.cutoff.unwrap_or(c(so.cutoff.value)),
        maxdepth: maxdepth as u32,
        window: Window {
            minx,
            miny,
            w: (maxx - minx + 1) as usize,
            h: (maxy - miny + 1) as usize,
        },
        no_shadows,
        shadow_transp: so.shadow_transparency() ^ (o.shadowtransp_toggles % 2 == 1),
        cache: o.cache_toggles % 2 == 0,
    })
}

/// How many frames [`render`] makes: `-N`, else the scene's `frames`.
pub fn frame_count(scene: &Scene, o: &RenderOptions) -> i32 {
    o.frames.unwrap_or(scene.animation.frames.value).max(1)
}

/// Renders every frame of a scene.
pub fn render(
    scene: &Scene,
    o: &RenderOptions,
    progress: &dyn Progress,
) -> Result<Rendered, RenderError> {
    let start = Instant::now();
    let st = settings(scene, o)?;
    let rows = match o.tile {
        Some(band) if band.count > st.window.h => {
            return Err(RenderError::usage(format!(
                "--tile {band}: the image has {} rows, fewer than {} bands: use at most {} bands",
                st.window.h, band.count, st.window.h
            )))
        }
        Some(band) => band.rows(st.window.h),
        None => 0..st.window.h,
    };
    // One stream for the whole run, seeded once (EXACT.md §1.2).
    let mut rng = Drand48::new(1);
    let mut world = build::build(scene, &build::BuildOptions { flip: o.flip }, &mut rng)
        .map_err(|e| RenderError::scene(e.0))?;
    let build_seconds = start.elapsed().as_secs_f64();
    let cam = &scene.camera;
    let camera = Camera::new(&CameraInput {
        eye: cam.eye.value,
        look: cam.look.value,
        up: cam.up.value,
        hfov: cam.fov.value.horizontal,
        vfov: cam.fov.value.vertical,
        xres: st.xres,
        yres: st.yres,
        aperture: cam.aperture.value,
        focaldist: cam.focaldist.value,
        eyesep: o.eyesep.or(cam.eyesep.value),
        stereo: o.eye,
    })
    .map_err(|e| match e {
        camera::CameraError::ViewUpParallel => {
            RenderError::scene("view and up directions are identical")
        }
        // Only -l and -r ask for stereo.
        camera::CameraError::NoEyesep => {
            RenderError::usage("stereo rendering needs an eye separation (eyesep or -E)")
        }
    })?;
    let sampling = Sampling::new(st.n, st.jitter, st.filter, st.fw);
    let anim = &scene.animation;
    let shutter = anim.shutter.value;
    let frames = frame_count(scene, o);
    let frame_times = |fi: i32| {
        let frame = o.first_frame + fi;
        build::FrameTimes {
            framestart: anim.starttime.value + frame as f64 * anim.framelength.value,
            shutter,
            nsamples: st.n * st.n,
            frame: frame as f64,
        }
    };
    let mut prev_times = vec![0.0; world.anim_slots];
    // The first frame's setup classifies every aggregate's members, which
    // tells whether the shadow cache's contents show.
    let mut first_anim = Some(build::setup_frame(
        &mut world,
        &frame_times(0),
        &mut rng,
        &prev_times,
        true,
    ));
    let cache_state_shows =
        st.cache && !st.no_shadows && world.cache_state_shows(shutter > 0.0, st.shadow_transp);
    let shade_opts = ShadeOptions {
        maxdepth: st.maxdepth,
        cutoff: st.cutoff,
        no_shadows: st.no_shadows,
        shadow_transp: st.shadow_transp,
        shadow_cache: st.cache,
        motion: shutter > 0.0,
        cache_state_shows,
        n: st.n,
        spacing: sampling.spacing,
    };
    let nl = world.lights.len();
    let md = st.maxdepth as usize;
    // Every row's stream position is known in advance (docs/render.md).
    // Rows render apart only if each can start from its own stream
    // position with an empty shadow cache.
    let rows_apart = !world.dynamic_draws && !cache_state_shows;
    let parallel_exact = rows_apart && st.n == 1;
    if let (Some(band), Mode::Auto, false) = (o.tile, o.mode, parallel_exact) {
        return Err(tile_stream_not_split(band, st.n, cache_state_shows));
    }
    progress.start(frames as u64 * rows.len() as u64);
    let mut out = Vec::new();
    let mut stats = Stats::default();
    let mut all_exact = true;
    for fi in 0..frames {
        let times = frame_times(fi);
        let (frame, framestart) = (o.first_frame + fi, times.framestart);
        let anim_state = match first_anim.take() {
            Some(first) => first,
            None => build::setup_frame(&mut world, &times, &mut rng, &prev_times, false),
        };
        let w = &world;
        let setup = FrameSetup {
            shader: Shader { w, o: &shade_opts },
            camera: &camera,
            sampling: &sampling,
            window: st.window,
            contrast: st.contrast,
            framestart,
            shutter,
        };
        let make_ctx = |r: Drand48| {
            let mut c = Ctx::new(r, anim_state.clone(), nl, md);
            c.frame = frame as f64;
            c
        };
        let pixels = if parallel_exact && o.mode != Mode::Exact {
            let (px, s) =
                driver::render_rows_parallel(&setup, rows.clone(), &rng, &make_ctx, &|n| {
                    progress.rows(n as u64)
                });
            rng.skip(driver::frame_draws_n1(&setup));
            stats.add(&s);
            px
        } else if o.mode == Mode::Fast {
            all_exact = false;
            let (px, s) = render_bands(&setup, rows.clone(), &rng, &make_ctx, progress);
            // Keep later frames' draws distinct.
            rng.skip(1 << 32);
            stats.add(&s);
            px
        } else {
            let mut ctx = make_ctx(rng);
            let last = std::cell::Cell::new(0usize);
            let report = |y: usize| {
                let d = y.saturating_sub(last.get());
                last.set(y);
                progress.rows(d as u64);
            };
            // Workers start from the main context's animation state.
            let worker = |r: Drand48, main: &Ctx| {
                let mut c = Ctx::new(r, main.anim.clone(), nl, md);
                c.frame = main.frame;
                c
            };
            let par = driver::RowParallel { make_ctx: &worker };
            let par = (rows_apart && o.mode != Mode::Exact).then_some(&par);
            // A tile's last frame stops once its rows are final; earlier
            // frames run to the end, where the next one's stream starts.
            let needed = if fi == frames - 1 {
                rows.end
            } else {
                st.window.h
            };
            let px = driver::render_sequential_until(&setup, &mut ctx, par, needed, &report);
            let px = if rows.len() == st.window.h {
                px
            } else {
                px[rows.start * st.window.w..rows.end * st.window.w].to_vec()
            };
            rng = ctx.rng;
            for (slot, a) in ctx.anim.iter().enumerate() {
                prev_times[slot] = a.time;
            }
            stats.add(&ctx.stats);
            px
        };
        out.push(Frame {
            number: frame,
            width: st.window.w,
            height: rows.len(),
            pixels,
        });
    }
    Ok(Rendered {
        frames: out,
        stats,
        seconds: start.elapsed().as_secs_f64(),
        build_seconds,
        exact: all_exact,
        gamma: o.gamma.unwrap_or(1.0),
        window: (st.window.w, st.window.h),
        rows,
    })
}

/// RS093: a tile of a scene whose exact stream is one sequence through
/// the whole image.
fn tile_stream_not_split(band: tile::Band, n: usize, cache_state_shows: bool) -> RenderError {
    let why = if cache_state_shows {
        "what the reference's shadow cache holds carries over from row to row (it can hold a \
         plane that a list's box clips, or a CSG object of transparent and opaque parts, whole)"
            .to_string()
    } else if n > 1 {
        format!(
            "with {n}×{n} adaptive supersampling the random numbers a row takes depend on \
             the image above it"
        )
    } else {
        "something in the scene draws random numbers while tracing (gloss, an area light, \
         an extended light casting shadows)"
            .to_string()
    };
    RenderError {
        message: format!(
            "--tile {band}: the reference's random stream cannot be split into bands here: \
             {why}, so a band's first number is known only once every row above it is rendered"
        ),
        usage: true,
        code: Some(crate::diagnostic::codes::TILE_STREAM_NOT_SPLIT),
        help: Some(
            "add --fast (each tile renders only its rows, with --fast's stream: the assembled \
             image is `render --fast`'s) or --exact (the reference's stream: each tile also \
             renders the rows above it, no time saved); see docs/distributed.md"
                .to_string(),
        ),
    }
}

/// The fast, inexact path: bands of rows rendered by the sequential driver
/// in parallel, each band with its own stream position.
///
/// Each band depends only on its place, so `only` (a tile's rows) renders
/// the bands that hold them and keeps those rows, as the whole frame has
/// them.
fn render_bands(
    f: &FrameSetup,
    only: std::ops::Range<usize>,
    base: &Drand48,
    make_ctx: &(dyn Fn(Drand48) -> Ctx + Sync),
    progress: &dyn Progress,
) -> (Vec<Rgb>, Stats) {
    use rayon::prelude::*;
    let h = f.window.h;
    let band = FAST_BAND_ROWS;
    let bands: Vec<usize> = (only.start / band..only.end.div_ceil(band)).collect();
    let parts: Vec<(Vec<Rgb>, Stats)> = bands
        .par_iter()
        .map(|&b| {
            let y0 = b * band;
            let rows = band.min(h - y0);
            let sub = FrameSetup {
                shader: Shader {
                    w: f.shader.w,
                    o: f.shader.o,
                },
                camera: f.camera,
                sampling: f.sampling,
                window: Window {
                    minx: f.window.minx,
                    miny: f.window.miny + y0 as i32,
                    w: f.window.w,
                    h: rows,
                },
                contrast: f.contrast,
                framestart: f.framestart,
                shutter: f.shutter,
            };
            let mut ctx = make_ctx(base.skipped((b as u64) << 40));
            let px = driver::render_sequential(&sub, &mut ctx, &|_| {});
            progress.rows(rows as u64);
            (px, ctx.stats)
        })
        .collect();
    let mut stats = Stats::default();
    let mut img = Vec::with_capacity(f.window.w * only.len());
    for (p, s) in parts {
        img.extend(p);
        stats.add(&s);
    }
    // The rendered bands start at row `bands[0]·band`.
    let w = f.window.w;
    let first = only.start - bands.first().map_or(0, |b| b * band);
    img.drain(..first * w);
    img.truncate(only.len() * w);
    (img, stats)
}

/// The rows of one band of `--fast`.
const FAST_BAND_ROWS: usize = 16;
