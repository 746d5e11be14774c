//! The adaptive supersampling driver of the mtv build (EXACT.md §2.4–§2.7):
//! rows top to bottom, the extra row below the window, the exact order of
//! every draw. [`render_sequential`] is the reference's procedure;
//! [`render_rows_parallel`] renders rows on all cores at their exact
//! stream positions when that position does not depend on the image.

use rayon::prelude::*;

use super::camera::Camera;
use super::ctx::Ctx;
use super::integrator::Shader;
use super::math::*;
use super::rng::Drand48;
use super::sampling::Sampling;

/// The pixel rectangle rendered: first column/row and size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    pub minx: i32,
    pub miny: i32,
    pub w: usize,
    pub h: usize,
}

/// Everything fixed for one frame.
pub struct FrameSetup<'a> {
    pub shader: Shader<'a>,
    pub camera: &'a Camera,
    pub sampling: &'a Sampling,
    pub window: Window,
    pub contrast: Rgb,
    pub framestart: f64,
    pub shutter: f64,
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum State {
    Unsampled,
    Single(usize),
    Full,
}

#[derive(Clone, Copy)]
struct Px {
    c: Rgb,
    s: State,
}

impl FrameSetup<'_> {
    /// Traces one eye sample at (u, v) with sample number `s` (§2.7, §3).
    #[inline]
    fn sample(&self, u: f64, v: f64, s: u32, ctx: &mut Ctx) -> Rgb {
        let sm = self.sampling;
        if self.shutter > 0.0 {
            let xi = if sm.jitter { ctx.rng.next() } else { 0.0 };
            ctx.time = self.framestart + (self.shutter / (sm.n * sm.n) as f64) * (s as f64 + xi);
        } else {
            ctx.time = self.framestart;
        }
        let d = self.camera.direction(u, v);
        let ray = if self.camera.aperture > 0.0 {
            let r1 = ctx.rng.next();
            let r2 = ctx.rng.next();
            self.camera.lens(d, s, sm.n, sm.spacing, r1, r2)
        } else {
            Ray {
                o: self.camera.eye,
                d,
            }
        };
        ctx.stats.eye_rays += 1;
        self.shader.shade(&ray, 0, s, None, [1.0; 3], ctx).0
    }

    /// The single-sample pass of one pixel.
    #[inline]
    fn single(&self, x: usize, row: i32, ctx: &mut Ctx) -> Px {
        let sm = self.sampling;
        let nn = sm.n * sm.n;
        let k = ((ctx.rng.next() * nn as f64) as usize).min(nn - 1);
        let (i, j) = (k % sm.n, k / sm.n);
        let fw = sm.fw;
        let mut v = ((row + self.window.miny) as f64 - 0.5 * fw) + j as f64 * sm.delta;
        let mut u = ((x as i32 + self.window.minx) as f64 - 0.5 * fw) + i as f64 * sm.delta;
        if sm.jitter {
            v += ctx.rng.next() * sm.delta;
            u += ctx.rng.next() * sm.delta;
        }
        let c = self.sample(u, v, sm.table[k], ctx);
        Px {
            c,
            s: State::Single(k),
        }
    }

    /// Full sampling of a pixel (F of §2.5); returns whether it changed.
    fn full(&self, px: &mut Px, x: usize, row: i32, ctx: &mut Ctx) -> bool {
        let sm = self.sampling;
        let skip = match px.s {
            State::Full => return false,
            State::Unsampled => {
                px.c = [0.0; 3];
                None
            }
            State::Single(k0) => {
                if sm.n == 1 {
                    px.s = State::Full;
                    return true;
                }
                let f = sm.filter[k0 % sm.n][k0 / sm.n];
                px.c = cscale(f, px.c);
                Some(k0)
            }
        };
        ctx.stats.supersampled += 1;
        let fw = sm.fw;
        let mut vc = (self.window.miny + row) as f64 - 0.5 * fw;
        for j in 0..sm.n {
            let mut uc = (x as i32 + self.window.minx) as f64 - 0.5 * fw;
            for i in 0..sm.n {
                let k = j * sm.n + i;
                if Some(k) != skip {
                    let (u, v) = if sm.jitter {
                        let a = uc + ctx.rng.next() * sm.delta;
                        let b = vc + ctx.rng.next() * sm.delta;
                        (a, b)
                    } else {
                        (uc, vc)
                    };
                    let c = self.sample(u, v, sm.table[k], ctx);
                    let f = sm.filter[i][j];
                    for ch in 0..3 {
                        px.c[ch] += c[ch] * f;
                    }
                }
                uc += sm.delta;
            }
            vc += sm.delta;
        }
        px.s = State::Full;
        true
    }
}

fn contrast(rows: &[Vec<Px>], x: usize, y: usize, thr: &Rgb) -> bool {
    for ch in 0..3 {
        let a = rows[y - 1][x].c[ch];
        let b = rows[y][x - 1].c[ch];
        let c = rows[y][x].c[ch];
        let d = rows[y][x + 1].c[ch];
        let e = rows[y + 1][x].c[ch];
        let mut mx = if a > b { a } else { b };
        let mut mn = if a < b { a } else { b };
        for v in [c, d, e] {
            if v > mx {
                mx = v;
            }
            if v < mn {
                mn = v;
            }
        }
        let diff = mx - mn;
        let sum = mx + mn;
        if sum > EPS && diff / sum > thr[ch] {
            return true;
        }
    }
    false
}

/// The reference's driver (§2.6), one frame, in one thread. Returns the
/// window's pixels, rows top to bottom.
pub fn render_sequential(f: &FrameSetup, ctx: &mut Ctx, progress: &dyn Fn(usize)) -> Vec<Rgb> {
    render_sequential_until(f, ctx, None, f.window.h, progress)
}

/// Tracing in parallel the parts of the driver whose stream positions are
/// known in advance (nothing draws while tracing): row 0 (every pixel fully
/// sampled, `N·k` draws each) and every single-sample pass (`1 + k` draws
/// per pixel). Each worker gets a context made from the stream at its
/// pixel's position; the refinement stays sequential.
pub struct RowParallel<'a> {
    pub make_ctx: &'a (dyn Fn(Drand48, &Ctx) -> Ctx + Sync),
}

/// Pixels `0..w` of one row traced in parallel, pixel `x` starting at
/// `x·per` draws past `ctx.rng`; advances `ctx.rng` past the row.
fn par_row(
    w: usize,
    per: u64,
    ctx: &mut Ctx,
    par: &RowParallel,
    pixel: &(dyn Fn(usize, &mut Ctx) -> Px + Sync),
) -> Vec<Px> {
    const CHUNK: usize = 16;
    let base = ctx.rng;
    let main: &Ctx = ctx;
    let parts: Vec<(Vec<Px>, super::stats::Stats)> = (0..w.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let x0 = c * CHUNK;
            let mut local = (par.make_ctx)(base.skipped(x0 as u64 * per), main);
            let px = (x0..(x0 + CHUNK).min(w))
                .map(|x| pixel(x, &mut local))
                .collect();
            (px, local.stats)
        })
        .collect();
    let mut out = Vec::with_capacity(w);
    for (p, s) in parts {
        out.extend(p);
        ctx.stats.add(&s);
    }
    ctx.rng.skip(w as u64 * per);
    out
}

/// The reference's driver, stopped as soon as the first `needed` rows are
/// final (a tile's: row y−1 is final once row y is refined, §2.6), on all
/// cores where `par` is given. Returns those rows; the stream is left where
/// the driver stopped, so only the last frame of a run may stop early
/// (`needed` the window's height: the whole frame).
pub fn render_sequential_until(
    f: &FrameSetup,
    ctx: &mut Ctx,
    par: Option<&RowParallel>,
    needed: usize,
    progress: &dyn Fn(usize),
) -> Vec<Rgb> {
    let (w, h) = (f.window.w, f.window.h);
    let blank = Px {
        c: [0.0; 3],
        s: State::Unsampled,
    };
    let k = draws_per_sample(f);
    let nn = (f.sampling.n * f.sampling.n) as u64;
    let mut rows: Vec<Vec<Px>> = vec![vec![blank; w]; h + 1];
    let single_row = |rows: &mut Vec<Vec<Px>>, l: usize, ctx: &mut Ctx| {
        match par {
            Some(par) => {
                rows[l] = par_row(w, 1 + k, ctx, par, &|x, c| f.single(x, l as i32, c));
            }
            None => {
                for x in 0..w {
                    rows[l][x] = f.single(x, l as i32, ctx);
                }
            }
        }
        let mut p = rows[l][0];
        f.full(&mut p, 0, l as i32, ctx);
        rows[l][0] = p;
        let mut p = rows[l][w - 1];
        f.full(&mut p, w - 1, l as i32, ctx);
        rows[l][w - 1] = p;
    };
    match par {
        Some(par) => {
            rows[0] = par_row(w, nn * k, ctx, par, &|x, c| {
                let mut p = blank;
                f.full(&mut p, x, 0, c);
                p
            });
        }
        None => {
            for x in 0..w {
                let mut p = rows[0][x];
                f.full(&mut p, x, 0, ctx);
                rows[0][x] = p;
            }
        }
    }
    single_row(&mut rows, 1, ctx);
    for y in 1..h {
        single_row(&mut rows, y + 1, ctx);
        if f.sampling.n > 1 && w >= 3 {
            loop {
                let mut changed = false;
                if let Some(par) = par {
                    if !refine_pass_speculative(f, &mut rows, y, ctx, par, (nn - 1) * k) {
                        break;
                    }
                    continue;
                }
                for x in 1..w - 1 {
                    if contrast(&rows, x, y, &f.contrast) {
                        for (xx, yy) in [(x - 1, y), (x, y - 1), (x + 1, y), (x, y + 1), (x, y)] {
                            let mut p = rows[yy][xx];
                            changed |= f.full(&mut p, xx, yy as i32, ctx);
                            rows[yy][xx] = p;
                        }
                    }
                }
                if !changed {
                    break;
                }
            }
        }
        progress(y);
        if y == needed && needed < h {
            // Rows 0…y−1 are final; step 4 touches only row h−1.
            rows.truncate(needed);
            return rows.into_iter().flatten().map(|p| p.c).collect();
        }
    }
    if w >= 2 {
        for x in 1..w - 1 {
            let mut p = rows[h - 1][x];
            f.full(&mut p, x, h as i32 - 1, ctx);
            rows[h - 1][x] = p;
        }
    }
    progress(h);
    rows.truncate(h);
    rows.into_iter().flatten().map(|p| p.c).collect()
}

/// Predicted full samplings traced per batch.
const SPECULATE: usize = 48;

/// One refinement pass of row `y` (§2.6 step 3.2) with speculation: the
/// calls the pass will make are predicted from the current values (as if
/// full sampling changed no colour), traced in parallel at the stream
/// positions they would have, then the pass is replayed exactly, taking
/// the traced result of every call that was predicted right. The first
/// wrong prediction ends the batch (that call is traced in order) and a
/// new prediction starts after it. `per` = draws of one full sampling of
/// a single-sampled pixel. Returns whether the pass made a call.
fn refine_pass_speculative(
    f: &FrameSetup,
    rows: &mut [Vec<Px>],
    y: usize,
    ctx: &mut Ctx,
    par: &RowParallel,
    per: u64,
) -> bool {
    let w = rows[y].len();
    let mut changed = false;
    let mut x = 1;
    let five = |x: usize| [(x - 1, y), (x, y - 1), (x + 1, y), (x, y + 1), (x, y)];
    while x < w - 1 {
        // Predict.
        let mut pred: Vec<(usize, usize)> = Vec::new();
        let mut px = x;
        while px < w - 1 && pred.len() < SPECULATE {
            if contrast(rows, px, y, &f.contrast) {
                for c in five(px) {
                    if rows[c.1][c.0].s != State::Full && !pred.contains(&c) {
                        pred.push(c);
                    }
                }
            }
            px += 1;
        }
        if pred.is_empty() {
            // No call from here on changes a value: the prediction is exact.
            break;
        }
        let base = ctx.rng;
        let main: &Ctx = ctx;
        let snapshot: &[Vec<Px>] = rows;
        let results: Vec<(Px, super::stats::Stats)> = pred
            .par_iter()
            .enumerate()
            .map(|(i, &(xx, yy))| {
                let mut c = (par.make_ctx)(base.skipped(i as u64 * per), main);
                let mut p = snapshot[yy][xx];
                f.full(&mut p, xx, yy as i32, &mut c);
                (p, c.stats)
            })
            .collect();
        // Replay.
        let mut used = 0;
        let mut wrong = false;
        while x < w - 1 && !wrong {
            if contrast(rows, x, y, &f.contrast) {
                for (xx, yy) in five(x) {
                    if rows[yy][xx].s == State::Full {
                        continue;
                    }
                    changed = true;
                    if !wrong && used < pred.len() && pred[used] == (xx, yy) {
                        rows[yy][xx] = results[used].0;
                        ctx.stats.add(&results[used].1);
                        ctx.rng.skip(per);
                        used += 1;
                    } else {
                        wrong = true;
                        let mut p = rows[yy][xx];
                        f.full(&mut p, xx, yy as i32, ctx);
                        rows[yy][xx] = p;
                    }
                }
            }
            x += 1;
            if used == pred.len() && !wrong {
                // Every predicted call made: predict again from here.
                break;
            }
        }
    }
    changed
}

/// Draws per eye sample when nothing draws while tracing: jitter 2, time
/// 1 (shutter and jitter), lens 2 (aperture).
pub fn draws_per_sample(f: &FrameSetup) -> u64 {
    let mut k = 0;
    if f.sampling.jitter {
        k += 2;
        if f.shutter > 0.0 {
            k += 1;
        }
    }
    if f.camera.aperture > 0.0 {
        k += 2;
    }
    k
}

/// Total draws of a frame with `n = 1` and no draws while tracing.
pub fn frame_draws_n1(f: &FrameSetup) -> u64 {
    let (w, h) = (f.window.w as u64, f.window.h as u64);
    let k = draws_per_sample(f);
    w * k + h * w * (1 + k)
}

/// `n = 1`, no draws while tracing: every row's stream position is known
/// in advance, so rows render in parallel with the exact numbers; `only`
/// picks the rows of the window rendered (a tile's band), each exactly as
/// in the whole frame. The caller advances its stream by
/// [`frame_draws_n1`] afterwards.
pub fn render_rows_parallel(
    f: &FrameSetup,
    only: std::ops::Range<usize>,
    base: &Drand48,
    make_ctx: &(dyn Fn(Drand48) -> Ctx + Sync),
    progress: &(dyn Fn(usize) + Sync),
) -> (Vec<Rgb>, super::stats::Stats) {
    let w = f.window.w;
    let h = only.len();
    let k = draws_per_sample(f);
    // One buffer written in place by the rows (no per-row vectors to copy
    // together), on huge pages where the system gives them: a 512² image
    // is 6 MiB, 1,500 page faults in 4 KiB pages.
    let mut img: Vec<Rgb> = Vec::with_capacity(w * h);
    crate::huge_pages::advise_vec(&img);
    img.resize(w * h, [0.0; 3]);
    let stats = img
        .par_chunks_mut(w.max(1))
        .enumerate()
        .map(|(i, row)| {
            let l = only.start + i;
            let offset = if l == 0 {
                0
            } else {
                w as u64 * k + (l as u64 - 1) * w as u64 * (1 + k)
            };
            let mut ctx = make_ctx(base.skipped(offset));
            for (x, px) in row.iter_mut().enumerate() {
                *px = if l == 0 {
                    let mut p = Px {
                        c: [0.0; 3],
                        s: State::Unsampled,
                    };
                    f.full(&mut p, x, 0, &mut ctx);
                    p.c
                } else {
                    f.single(x, l as i32, &mut ctx).c
                };
            }
            progress(1);
            ctx.stats
        })
        .reduce(super::stats::Stats::default, |mut a, b| {
            a.add(&b);
            a
        });
    (img, stats)
}
