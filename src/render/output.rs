//! Quantisation (EXACT.md §2.8) and image files: PNG (8 or 16 bit), PPM
//! and the reference's mtv format (written through [`crate::safe_write`]).

use std::path::Path;

use super::math::Rgb;

/// `-G g`: the exponent is `1/g` (1e14 for |g| ≤ ε).
pub fn gamma_exponent(g: f64) -> f64 {
    if g.abs() > super::math::EPS {
        1.0 / g
    } else {
        1e14
    }
}

/// One channel to a byte: gamma, clamp, `int(y·255)` (truncation).
#[inline]
pub fn quantize(x: f64, exp: f64) -> u8 {
    let y = if exp == 1.0 { x } else { x.powf(exp) };
    if y < 0.0 {
        0
    } else if y > 1.0 {
        255
    } else if y.is_nan() {
        0
    } else {
        (y * 255.0) as u8
    }
}

/// One channel to 16 bits (same gamma and clamp, `int(y·65535)`).
#[inline]
pub fn quantize16(x: f64, exp: f64) -> u16 {
    let y = if exp == 1.0 { x } else { x.powf(exp) };
    if y.is_nan() || y < 0.0 {
        0
    } else if y > 1.0 {
        65535
    } else {
        (y * 65535.0) as u16
    }
}

/// A rendered frame.
#[derive(Clone, Debug)]
pub struct Frame {
    pub number: i32,
    pub width: usize,
    pub height: usize,
    /// Rows top to bottom, unclamped colours.
    pub pixels: Vec<Rgb>,
}

impl Frame {
    pub fn to_rgb8(&self, gamma: f64) -> Vec<u8> {
        let e = gamma_exponent(gamma);
        let mut out = Vec::with_capacity(self.pixels.len() * 3);
        for p in &self.pixels {
            for &c in p {
                out.push(quantize(c, e));
            }
        }
        out
    }

    pub fn to_rgb16(&self, gamma: f64) -> Vec<u16> {
        let e = gamma_exponent(gamma);
        self.pixels
            .iter()
            .flat_map(|p| p.iter().map(move |&c| quantize16(c, e)))
            .collect()
    }
}

/// Output formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Png,
    Png16,
    Ppm,
    Mtv,
}

impl Format {
    /// The extensions [`Format::from_path`] knows, for messages.
    pub const EXTENSIONS: &'static str = ".png, .ppm or .mtv";

    /// By file extension: `.png` (16 bits if `sixteen`), `.ppm`/`.pnm`,
    /// `.mtv`/`.pic`/`.raw`; without an extension the original's mtv (as
    /// on standard output, `/dev/stdout`, a pipe). `None`: an extension that
    /// is no image format this program writes (`.jpg`, `.ray`).
    pub fn from_path(p: &Path, sixteen: bool) -> Option<Format> {
        let Some(ext) = p.extension() else {
            return Some(Format::Mtv);
        };
        match ext.to_str().map(|e| e.to_ascii_lowercase()).as_deref() {
            Some("ppm") | Some("pnm") => Some(Format::Ppm),
            Some("mtv") | Some("pic") | Some("raw") => Some(Format::Mtv),
            Some("png") if sixteen => Some(Format::Png16),
            Some("png") => Some(Format::Png),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Format::Png => "PNG",
            Format::Png16 => "16-bit PNG",
            Format::Ppm => "PPM",
            Format::Mtv => "mtv",
        }
    }
}

/// Encodes a frame.
pub fn encode(frame: &Frame, format: Format, gamma: f64) -> Result<Vec<u8>, String> {
    encode_with_text(frame, format, gamma, &[])
}

/// Encodes a frame; a PNG gets the `(keyword, text)` pairs as tEXt chunks
/// (a tile's description, [`super::tile`]).
pub fn encode_with_text(
    frame: &Frame,
    format: Format,
    gamma: f64,
    text: &[(String, String)],
) -> Result<Vec<u8>, String> {
    let samples = if format == Format::Png16 {
        Samples::Sixteen(frame.to_rgb16(gamma))
    } else {
        Samples::Eight(frame.to_rgb8(gamma))
    };
    encode_samples(frame.width, frame.height, &samples, format, text)
}

/// Quantised RGB samples, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Samples {
    Eight(Vec<u8>),
    Sixteen(Vec<u16>),
}

impl Samples {
    /// Bits per channel.
    pub fn depth(&self) -> u8 {
        match self {
            Samples::Eight(_) => 8,
            Samples::Sixteen(_) => 16,
        }
    }
}

/// Encodes quantised samples: 16-bit ones only as a 16-bit PNG, 8-bit
/// ones in any format but that one.
pub fn encode_samples(
    w: usize,
    h: usize,
    samples: &Samples,
    format: Format,
    text: &[(String, String)],
) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    match (format, samples) {
        (Format::Mtv, Samples::Eight(rgb)) => {
            out.extend_from_slice(format!("{w} {h}\n").as_bytes());
            out.extend_from_slice(rgb);
        }
        (Format::Ppm, Samples::Eight(rgb)) => {
            out.extend_from_slice(format!("P6\n{w} {h}\n255\n").as_bytes());
            out.extend_from_slice(rgb);
        }
        (Format::Png, Samples::Eight(_)) | (Format::Png16, Samples::Sixteen(_)) => {
            let mut enc = png::Encoder::new(&mut out, w as u32, h as u32);
            enc.set_color(png::ColorType::Rgb);
            // fdeflate: several times faster than the default zlib level
            // (the encoder was a tenth of a small render's time, all of it
            // serial), files a little larger.
            enc.set_compression(png::Compression::Fast);
            for (keyword, value) in text {
                enc.add_text_chunk(keyword.clone(), value.clone())
                    .map_err(|e| e.to_string())?;
            }
            let be: Vec<u8>;
            let data: &[u8] = match samples {
                Samples::Sixteen(v) => {
                    enc.set_depth(png::BitDepth::Sixteen);
                    be = v.iter().flat_map(|v| v.to_be_bytes()).collect();
                    &be
                }
                Samples::Eight(v) => {
                    enc.set_depth(png::BitDepth::Eight);
                    v
                }
            };
            let mut wr = enc.write_header().map_err(|e| e.to_string())?;
            wr.write_image_data(data).map_err(|e| e.to_string())?;
            wr.finish().map_err(|e| e.to_string())?;
        }
        (format, samples) => {
            return Err(format!(
                "{}-bit samples cannot be written as {}",
                samples.depth(),
                format.name()
            ))
        }
    }
    Ok(out)
}

/// `frame.png` → `frame.0007.png` for frame 7 of an animation.
pub fn numbered(path: &Path, number: i32) -> std::path::PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match path.extension() {
        Some(e) => format!("{stem}.{number:04}.{}", e.to_string_lossy()),
        None => format!("{stem}.{number:04}"),
    };
    path.with_file_name(name)
}

/// Reads an 8-bit PNG as RGB bytes (for comparisons).
pub fn read_png_rgb8(path: &Path) -> Result<(usize, usize, Vec<u8>), String> {
    let img = super::texture::image::load_image(path)?;
    let mut rgb = Vec::with_capacity(img.w * img.h * 3);
    for y in 0..img.h {
        for x in 0..img.w {
            for c in 0..3 {
                rgb.push(img.data[(y * img.w + x) * img.channels + c.min(img.channels - 1)]);
            }
        }
    }
    Ok((img.w, img.h, rgb))
}

/// PSNR in dB of two equally sized RGB8 images (∞ if identical) and the
/// number of pixels that differ.
pub fn psnr(a: &[u8], b: &[u8]) -> (f64, usize) {
    let mut se = 0.0;
    let mut differ = 0;
    for (pa, pb) in a.chunks(3).zip(b.chunks(3)) {
        let mut d = false;
        for (x, y) in pa.iter().zip(pb) {
            let e = *x as f64 - *y as f64;
            se += e * e;
            d |= x != y;
        }
        differ += d as usize;
    }
    let mse = se / a.len().max(1) as f64;
    let p = if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0 * 255.0 / mse).log10()
    };
    (p, differ)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantisation_truncates() {
        assert_eq!(quantize(1.0, 1.0), 255);
        assert_eq!(quantize(0.999, 1.0), 254);
        assert_eq!(quantize(-0.1, 1.0), 0);
        assert_eq!(quantize(7.0, 1.0), 255);
        assert_eq!(quantize(f64::NAN, 1.0), 0);
        assert_eq!(gamma_exponent(0.0), 1e14);
    }

    #[test]
    fn formats_by_extension() {
        let f = |p: &str, sixteen| Format::from_path(Path::new(p), sixteen);
        assert_eq!(f("a.png", false), Some(Format::Png));
        assert_eq!(f("a.PNG", true), Some(Format::Png16));
        assert_eq!(f("a.ppm", true), Some(Format::Ppm));
        assert_eq!(f("a.pic", false), Some(Format::Mtv));
        assert_eq!(f("dir/a", false), Some(Format::Mtv));
        assert_eq!(f("a.jpg", false), None);
        assert_eq!(f("scene.ray", false), None);
    }

    #[test]
    fn numbered_names() {
        assert_eq!(
            numbered(Path::new("a/b.png"), 7),
            std::path::PathBuf::from("a/b.0007.png")
        );
    }
}
