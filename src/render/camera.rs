//! The camera in the mtv build's convention (EXACT.md §3).

use glam::DVec3;

use super::math::*;

/// Which eye to render (`-l` / `-r`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Eye {
    #[default]
    Center,
    Left,
    Right,
}

/// The set-up camera.
#[derive(Clone, Debug)]
pub struct Camera {
    pub eye: DVec3,
    /// Screen "right" (unit).
    pub r: DVec3,
    /// Screen "up" (unit, not negated).
    pub s: DVec3,
    /// Per-pixel steps (`sy` negated: v grows downward).
    pub sx: DVec3,
    pub sy: DVec3,
    /// Direction to the top-left corner, `F0`.
    pub f0: DVec3,
    pub aperture: f64,
    pub focaldist: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum CameraError {
    /// "view and up directions identical".
    ViewUpParallel,
    /// Stereo without `eyesep`.
    NoEyesep,
}

pub struct CameraInput {
    pub eye: DVec3,
    pub look: DVec3,
    pub up: DVec3,
    pub hfov: f64,
    /// `None` = derived.
    pub vfov: Option<f64>,
    pub xres: i32,
    pub yres: i32,
    pub aperture: f64,
    pub focaldist: Option<f64>,
    pub eyesep: Option<f64>,
    pub stereo: Eye,
}

impl Camera {
    /// EXACT.md §3.1.
    pub fn new(c: &CameraInput) -> Result<Camera, CameraError> {
        let (xres, yres) = (c.xres as f64, c.yres as f64);
        let hfov = c.hfov;
        let vfov = c.vfov.unwrap_or(hfov * yres / xres);
        let mut e = c.eye;
        let mut d0 = c.look - e;
        let mut f = d0;
        let mut lookdist = normalize(&mut f);
        let mut r = cross(f, c.up);
        if normalize(&mut r) == 0.0 {
            return Err(CameraError::ViewUpParallel);
        }
        let mut s = normcross(r, f);
        if c.stereo != Eye::Center {
            let sep = c.eyesep.ok_or(CameraError::NoEyesep)?;
            let m = if c.stereo == Eye::Left {
                -0.5 * sep
            } else {
                0.5 * sep
            };
            e = DVec3::new(e.x + m * r.x, e.y + m * r.y, e.z + m * r.z);
            d0 = c.look - e;
            f = d0;
            lookdist = normalize(&mut f);
            r = normcross(f, c.up);
            s = normcross(r, f);
        }
        let ax = 2.0 * lookdist * ((0.5 * hfov * PI) / 180.0).tan() / xres;
        let sx = scale(ax, r);
        let mut ay = 2.0 * lookdist * ((0.5 * vfov * PI) / 180.0).tan() / yres;
        // mtv build: the vertical step is negated (rows top to bottom).
        ay = -ay;
        let sy = scale(ay, s);
        let f0 = DVec3::new(
            d0.x - (0.5 * yres * sy.x + 0.5 * xres * sx.x),
            d0.y - (0.5 * yres * sy.y + 0.5 * xres * sx.y),
            d0.z - (0.5 * yres * sy.z + 0.5 * xres * sx.z),
        );
        Ok(Camera {
            eye: e,
            r,
            s,
            sx,
            sy,
            f0,
            aperture: c.aperture,
            focaldist: c.focaldist.unwrap_or(lookdist),
        })
    }

    /// The pinhole direction through screen position (u, v), normalized
    /// (EXACT.md §3.3).
    #[inline]
    pub fn direction(&self, u: f64, v: f64) -> DVec3 {
        let mut d = DVec3::new(
            self.f0.x + u * self.sx.x + v * self.sy.x,
            self.f0.y + u * self.sx.y + v * self.sy.y,
            self.f0.z + u * self.sx.z + v * self.sy.z,
        );
        normalize(&mut d);
        d
    }

    /// Depth of field (EXACT.md §3.5): the lens point from the sample
    /// number and two draws (x first), then origin and direction.
    pub fn lens(&self, d: DVec3, sample: u32, n: usize, spacing: f64, r1: f64, r2: f64) -> Ray {
        let jit = 2.0 * spacing;
        let (sm, sd) = ((sample as usize % n) as f64, (sample as usize / n) as f64);
        let cx = r1 * jit - 1.0 + sm * jit;
        let cy = r2 * jit - 1.0 + sd * jit;
        let (ax, ay) = (self.aperture * cx, self.aperture * cy);
        let inc = DVec3::new(
            ax * self.r.x + ay * self.s.x,
            ax * self.r.y + ay * self.s.y,
            ax * self.r.z + ay * self.s.z,
        );
        let o = inc + self.eye;
        let mut dd = scale(self.focaldist, d) - inc;
        normalize(&mut dd);
        Ray { o, d: dd }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worked_example_of_exact_md() {
        let c = Camera::new(&CameraInput {
            eye: DVec3::new(0.0, -10.0, 0.0),
            look: DVec3::ZERO,
            up: DVec3::Z,
            hfov: 45.0,
            vfov: None,
            xres: 512,
            yres: 512,
            aperture: 0.0,
            focaldist: None,
            eyesep: None,
            stereo: Eye::Center,
        })
        .unwrap();
        assert_eq!(c.sx, DVec3::new(0.016180217280199024, 0.0, 0.0));
        assert_eq!(c.sy, DVec3::new(0.0, 0.0, -0.016180217280199024));
        assert_eq!(c.f0, DVec3::new(-4.14213562373095, 10.0, 4.14213562373095));
        assert_eq!(
            c.direction(-0.5, -0.5),
            DVec3::new(-0.3579260756615912, 0.8624255612648467, 0.3579260756615912)
        );
        assert_eq!(c.direction(256.0, 256.0), DVec3::new(0.0, 1.0, 0.0));
    }
}
