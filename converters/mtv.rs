//! The reference's "mtv" image files, the only images (besides Utah RLE)
//! the original rayshade 4.0 reads for `texture image`: an ASCII line
//! `W H`, a newline, then W·H pixels of three bytes (R, G, B), the top row
//! of the picture first (EXACT.md §6.9, the layout `src/render` reads).
//!
//! PNG rows are stored top first too, so a PNG becomes an mtv file row for
//! row: the texture's `scale 1 -1 1 translate 0 1 0` stays the same for
//! both formats and the picture is not turned over twice.

/// An mtv file made from a PNG, with what the conversion could not keep.
pub struct Converted {
    pub width: u32,
    pub height: u32,
    pub bytes: Vec<u8>,
    /// What was lost or changed (alpha dropped, 16-bit samples reduced),
    /// one sentence each; empty when the picture is exact.
    pub notes: Vec<String>,
}

/// Decodes a JPEG and writes it as an mtv file; a grey JPEG becomes grey
/// RGB. Nothing is lost that the renderer would show: it decodes the same
/// JPEG to the same bytes.
pub fn from_jpeg(jpeg_bytes: &[u8]) -> Result<Converted, String> {
    let image = crate::render::texture::image::decode_image(jpeg_bytes)?;
    let mut bytes = format!("{} {}\n", image.w, image.h).into_bytes();
    bytes.reserve(image.w * image.h * 3);
    for px in image.data.chunks_exact(image.channels) {
        match image.channels {
            1 => bytes.extend([px[0]; 3]),
            _ => bytes.extend(&px[..3]),
        }
    }
    Ok(Converted {
        width: image.w as u32,
        height: image.h as u32,
        bytes,
        notes: Vec::new(),
    })
}

/// Decodes a PNG and writes it as an mtv file. Grey and palette images
/// are expanded to RGB (mtv has three channels); 16-bit samples keep
/// their high byte and an alpha channel is dropped, as our renderer reads
/// the PNG itself, so both formats render alike.
pub fn from_png(png_bytes: &[u8]) -> Result<Converted, String> {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().map_err(|e| e.to_string())?;
    let (bit_depth, has_trns) = {
        let info = reader.info();
        (info.bit_depth, info.trns.is_some())
    };
    let (w, h) = reader.info().size();
    crate::limits::checked_image_len(w as usize, h as usize, 4)?;
    let size = reader
        .output_buffer_size()
        .ok_or("the image is too large")?;
    let mut buf = vec![0; size];
    let frame = reader.next_frame(&mut buf).map_err(|e| e.to_string())?;
    let (w, h) = (frame.width as usize, frame.height as usize);
    let channels = frame.color_type.samples();
    let has_alpha = matches!(
        frame.color_type,
        png::ColorType::Rgba | png::ColorType::GrayscaleAlpha
    );
    let mut bytes = format!("{w} {h}\n").into_bytes();
    bytes.reserve(w * h * 3);
    let mut translucent = 0usize;
    for y in 0..h {
        let row = &buf[y * frame.line_size..][..w * channels];
        for px in row.chunks_exact(channels) {
            match channels {
                1 | 2 => bytes.extend([px[0]; 3]),
                _ => bytes.extend(&px[..3]),
            }
            if has_alpha && px[channels - 1] < 255 {
                translucent += 1;
            }
        }
    }
    let mut notes = Vec::new();
    if bit_depth == png::BitDepth::Sixteen {
        notes.push("its 16-bit samples are reduced to 8 bits (rayshade reads bytes)".to_string());
    }
    if has_alpha || has_trns {
        notes.push(if translucent == 0 {
            "its alpha channel is dropped (mtv images have none; every pixel was opaque, so nothing is lost)".to_string()
        } else {
            format!(
                "its alpha channel is dropped (mtv images have none), so the {translucent} {} not opaque {} applied as opaque",
                if translucent == 1 { "pixel that was" } else { "pixels that were" },
                if translucent == 1 { "is" } else { "are" }
            )
        });
    }
    Ok(Converted {
        width: w as u32,
        height: h as u32,
        bytes,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn encode(w: u32, h: u32, color: png::ColorType, depth: png::BitDepth, data: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut e = png::Encoder::new(&mut out, w, h);
            e.set_color(color);
            e.set_depth(depth);
            let mut wr = e.write_header().expect("header");
            wr.write_image_data(data).expect("data");
        }
        out
    }

    #[test]
    fn rgb_rows_are_kept_top_first() {
        let png = encode(
            2,
            2,
            png::ColorType::Rgb,
            png::BitDepth::Eight,
            &[255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255],
        );
        let c = from_png(&png).expect("converts");
        assert_eq!((c.width, c.height), (2, 2));
        assert_eq!(
            c.bytes,
            b"2 2\n\xff\x00\x00\x00\xff\x00\x00\x00\xff\xff\xff\xff".to_vec()
        );
        assert!(c.notes.is_empty());
        let back = crate::render::texture::image::parse_mtv(&c.bytes).expect("mtv");
        assert_eq!((back.w, back.h, back.value(1, 0, 1)), (2, 2, 1.0));
    }

    #[test]
    fn grey_alpha_and_sixteen_bits_are_converted_with_notes() {
        let png = encode(
            2,
            1,
            png::ColorType::GrayscaleAlpha,
            png::BitDepth::Sixteen,
            &[0x80, 0x01, 0xff, 0xff, 0x10, 0x00, 0x00, 0x00],
        );
        let c = from_png(&png).expect("converts");
        assert_eq!(c.bytes, b"2 1\n\x80\x80\x80\x10\x10\x10".to_vec());
        assert_eq!(c.notes.len(), 2, "{:?}", c.notes);
        assert!(c.notes[0].contains("16-bit"));
        assert!(
            c.notes[1].contains("1 pixel that was not opaque"),
            "{:?}",
            c.notes
        );
        let opaque = encode(
            1,
            1,
            png::ColorType::Rgba,
            png::BitDepth::Eight,
            &[1, 2, 3, 255],
        );
        let c = from_png(&opaque).expect("converts");
        assert_eq!(c.bytes, b"1 1\n\x01\x02\x03".to_vec());
        assert!(c.notes[0].contains("nothing is lost"), "{:?}", c.notes);
    }

    #[test]
    fn a_damaged_png_is_an_error() {
        let mut png = encode(1, 1, png::ColorType::Rgb, png::BitDepth::Eight, &[1, 2, 3]);
        png.truncate(png.len() - 20);
        assert!(from_png(&png).is_err());
    }
}
