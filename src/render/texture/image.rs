//! Image files for the `image` texture: the reference's mtv format, and
//! PNG (EXACT.md §6.9). Row 0 is the top row of the picture.

use std::path::Path;

use crate::limits::{checked_image_len, MAX_MTV_HEADER_LINE};

/// An 8-bit image, rows top to bottom.
#[derive(Clone, Debug)]
pub struct Image {
    pub w: usize,
    pub h: usize,
    /// 1 (grey) or 3 (RGB).
    pub channels: usize,
    pub data: Vec<u8>,
}

impl Image {
    /// `byte/255.0` of channel `c` at (x, y).
    #[inline]
    pub fn value(&self, x: usize, y: usize, c: usize) -> f64 {
        let c = c.min(self.channels - 1);
        let i = (y.min(self.h - 1) * self.w + x.min(self.w - 1)) * self.channels + c;
        self.data[i] as f64 / 255.0
    }
}

/// Reads an mtv (`W H\n` then RGB bytes) or PNG image.
pub fn load_image(path: &Path) -> Result<Image, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    if bytes.starts_with(b"\x89PNG") {
        return load_png(&bytes);
    }
    parse_mtv(&bytes)
}

/// Where an mtv file's pixels are, read from its header as the original
/// reads it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MtvHeader {
    pub width: usize,
    pub height: usize,
    /// The offset of the first pixel byte: just after the header's newline.
    pub pixels_at: usize,
}

/// The header of an mtv file as the original 4.0.6 reads it (checked
/// against `../shared/anchor/rayshade`, tests/hardening.rs): the first
/// line, up to its newline, holds two integers as C's `sscanf("%d %d")`
/// scans them (white space before each, an optional sign, digits), and
/// the rest of the line is ignored, so `2 1 \n`, `2 1\r\n` and `2\t1\n`
/// are headers and `2\n1\n` is not. The pixels start right after the
/// newline, even where their first bytes are white space or digits.
pub fn mtv_header(bytes: &[u8]) -> Result<MtvHeader, String> {
    let within = &bytes[..bytes.len().min(MAX_MTV_HEADER_LINE)];
    let nl = memchr::memchr(b'\n', within).ok_or("no header line")?;
    let line = &bytes[..nl];
    let (width, rest) = scan_c_int(line).ok_or("the header does not start with the width")?;
    let (height, _) = scan_c_int(rest).ok_or("the header has no height after the width")?;
    if width < 1 || height < 1 {
        return Err(format!("a {width}×{height} image is empty"));
    }
    Ok(MtvHeader {
        width: usize::try_from(width).map_err(|_| "width too large")?,
        height: usize::try_from(height).map_err(|_| "height too large")?,
        pixels_at: nl + 1,
    })
}

/// One integer as C's `%d` scans it, within a line: white space, an
/// optional sign, one or more digits. `None` without digits or when the
/// value does not fit an `i64` (C's would be undefined there).
fn scan_c_int(s: &[u8]) -> Option<(i64, &[u8])> {
    let start = s
        .iter()
        .position(|b| !matches!(b, b' ' | b'\t' | b'\r' | 0x0b | 0x0c))?;
    let mut end = start;
    if matches!(s[end], b'+' | b'-') {
        end += 1;
    }
    let digits = end;
    while end < s.len() && s[end].is_ascii_digit() {
        end += 1;
    }
    if end == digits {
        return None;
    }
    let value = std::str::from_utf8(&s[start..end]).ok()?.parse().ok()?;
    Some((value, &s[end..]))
}

/// The mtv format: a header line (see [`mtv_header`]), then `w·h` pixels.
pub fn parse_mtv(bytes: &[u8]) -> Result<Image, String> {
    let MtvHeader {
        width: w,
        height: h,
        pixels_at,
    } = mtv_header(bytes)?;
    let len = checked_image_len(w, h, 3)?;
    let data = &bytes[pixels_at..];
    if data.len() < len {
        return Err(format!(
            "short image data: {} bytes for {w}×{h}",
            data.len()
        ));
    }
    Ok(Image {
        w,
        h,
        channels: 3,
        data: data[..len].to_vec(),
    })
}

fn load_png(bytes: &[u8]) -> Result<Image, String> {
    let mut dec = png::Decoder::new(std::io::Cursor::new(bytes));
    dec.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = dec.read_info().map_err(|e| e.to_string())?;
    let (w, h) = reader.info().size();
    checked_image_len(w as usize, h as usize, 4)?;
    let size = reader.output_buffer_size().ok_or("image too large")?;
    let mut buf = vec![0; size];
    let info = reader.next_frame(&mut buf).map_err(|e| e.to_string())?;
    let (w, h) = (info.width as usize, info.height as usize);
    let src_ch = info.color_type.samples();
    let channels = match info.color_type {
        png::ColorType::Grayscale | png::ColorType::GrayscaleAlpha => 1,
        _ => 3,
    };
    let mut data = Vec::with_capacity(w * h * channels);
    for y in 0..h {
        let row = &buf[y * info.line_size..];
        for x in 0..w {
            for c in 0..channels {
                data.push(row[x * src_ch + c]);
            }
        }
    }
    Ok(Image {
        w,
        h,
        channels,
        data,
    })
}
