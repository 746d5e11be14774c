//! Image files for the `image` texture: the reference's mtv format, and
//! PNG (EXACT.md §6.9). Row 0 is the top row of the picture.

use std::path::Path;

use crate::limits::checked_image_len;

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

/// The mtv format: an ASCII line with two integers, then `w·h` pixels.
pub fn parse_mtv(bytes: &[u8]) -> Result<Image, String> {
    let nl = bytes
        .iter()
        .position(|&b| b == b'\n')
        .ok_or("no header line")?;
    let head = std::str::from_utf8(&bytes[..nl]).map_err(|_| "bad header")?;
    let mut it = head.split_whitespace();
    let w: usize = it.next().and_then(|s| s.parse().ok()).ok_or("bad width")?;
    let h: usize = it.next().and_then(|s| s.parse().ok()).ok_or("bad height")?;
    if w == 0 || h == 0 {
        return Err("empty image".into());
    }
    let len = checked_image_len(w, h, 3)?;
    let data = &bytes[nl + 1..];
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
