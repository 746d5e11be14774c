//! Rendering across machines (docs/distributed.md): `render --tile I/N`
//! renders band I of N of the image's rows, and [`assemble`] stitches the
//! bands back into the image a single render gives, pixel for pixel.
//!
//! Every tile is a PNG that describes itself in a tEXt chunk
//! ([`KEYWORD`], a JSON [`TileInfo`]): the digest of the scene's text, the
//! render's settings, the full image size, the band and the number of
//! bands, the frame and the random stream. `assemble` stitches only a set
//! of tiles that agree on all of them and hold every band exactly once.
//!
//! Which tiles can be exact is the random stream's business (EXACT.md §1,
//! docs/render.md): see [`crate::render::render`].

use std::ops::Range;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::output::Samples;
use crate::diagnostic::{codes, Diagnostic};

/// The tEXt keyword of a tile's description.
pub const KEYWORD: &str = "rayshade-tile";

/// The version of [`TileInfo`]'s layout.
pub const LAYOUT: u32 = 1;

/// Band `index` (1-based) of `count` bands of rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Band {
    pub index: usize,
    pub count: usize,
}

impl Band {
    /// `I/N` with 1 ≤ I ≤ N.
    pub fn parse(s: &str) -> Result<Band, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}` is not I/N (band I of N, e.g. `2/4`)"))?;
        let number = |t: &str| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| format!("`{t}` in `{s}` is not a whole number"))
        };
        let (index, count) = (number(i)?, number(n)?);
        if count == 0 || index == 0 || index > count {
            return Err(format!(
                "band {index} of {count}: I/N counts bands from 1 to N (N at least 1)"
            ));
        }
        Ok(Band { index, count })
    }

    /// The rows of a `height`-row image this band holds: the image split
    /// as evenly as whole rows allow, band 1 at the top.
    pub fn rows(self, height: usize) -> Range<usize> {
        let at = |i: usize| i * height / self.count;
        at(self.index - 1)..at(self.index)
    }
}

impl std::fmt::Display for Band {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What a tile says about itself.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TileInfo {
    /// [`LAYOUT`].
    pub layout: u32,
    /// The version of rayshade that rendered it.
    pub rayshade: String,
    /// The scene file's name, for messages.
    pub scene_name: String,
    /// SHA-256 of the scene as rendered: its text after preprocessing
    /// (includes and macros expanded), or a mesh file's bytes.
    pub scene: String,
    /// The settings that decide the pixels (resolution, samples, window,
    /// gamma, stream …), as text: equal settings, equal text.
    pub settings: String,
    /// The whole image (the window) in pixels.
    pub width: usize,
    pub height: usize,
    /// Band `band` of `bands`.
    pub band: usize,
    pub bands: usize,
    /// The band's rows, `first..end`.
    pub rows: [usize; 2],
    /// The frame number.
    pub frame: i32,
    /// `exact` (the reference's random stream) or `fast` (`--fast`'s).
    pub stream: String,
    /// Bits per channel.
    pub depth: u8,
}

impl TileInfo {
    /// The tEXt chunk's `(keyword, text)`.
    pub fn text_chunk(&self) -> (String, String) {
        // A struct of strings and numbers always serialises.
        let text = serde_json::to_string(self).unwrap_or_default();
        (KEYWORD.to_string(), text)
    }
}

/// SHA-256 of `parts` (each one length-prefixed, so that no two lists of
/// parts give the same bytes), in hex.
pub fn digest<'a>(parts: impl IntoIterator<Item = &'a [u8]>) -> String {
    let mut h = Sha256::new();
    for p in parts {
        h.update((p.len() as u64).to_le_bytes());
        h.update(p);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// A tile read back: its description and pixels.
#[derive(Clone, Debug)]
pub struct TileFile {
    /// The file's name, for messages.
    pub name: String,
    pub info: TileInfo,
    pub width: usize,
    pub height: usize,
    pub samples: Samples,
}

/// Reads a tile from a PNG file's bytes; the diagnostic says why it is no
/// tile of rayshade's.
pub fn read_tile(name: &str, bytes: &[u8]) -> Result<TileFile, Box<Diagnostic>> {
    let not_a_tile = |why: String| {
        Box::new(
            Diagnostic::new(codes::NOT_A_TILE, format!("`{name}` is not a tile: {why}")).with_help(
                "pass the PNG files written by `rayshade render … --tile I/N -O FILE.png`",
            ),
        )
    };
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder
        .read_info()
        .map_err(|e| not_a_tile(format!("not a readable PNG ({e})")))?;
    let text = reader
        .info()
        .uncompressed_latin1_text
        .iter()
        .find(|t| t.keyword == KEYWORD)
        .map(|t| t.text.clone())
        .ok_or_else(|| {
            not_a_tile(format!(
                "a PNG without the `{KEYWORD}` description (a whole image, or a tile \
                 whose metadata was stripped)"
            ))
        })?;
    let info: TileInfo = serde_json::from_str(&text)
        .map_err(|e| not_a_tile(format!("its `{KEYWORD}` description does not read ({e})")))?;
    if info.layout != LAYOUT {
        return Err(not_a_tile(format!(
            "its description has layout {} (this rayshade reads layout {LAYOUT}); \
             render it again with this version",
            info.layout
        )));
    }
    let (color, depth) = reader.output_color_type();
    let mut buf = vec![0; reader.output_buffer_size().unwrap_or(0)];
    let frame = reader
        .next_frame(&mut buf)
        .map_err(|e| not_a_tile(format!("its pixels do not read ({e})")))?;
    buf.truncate(frame.buffer_size());
    let (width, height) = (frame.width as usize, frame.height as usize);
    let samples = match (color, depth) {
        (png::ColorType::Rgb, png::BitDepth::Eight) if info.depth == 8 => Samples::Eight(buf),
        (png::ColorType::Rgb, png::BitDepth::Sixteen) if info.depth == 16 => Samples::Sixteen(
            buf.chunks_exact(2)
                .map(|b| u16::from_be_bytes([b[0], b[1]]))
                .collect(),
        ),
        _ => {
            return Err(not_a_tile(format!(
                "its pixels are {color:?} at {depth:?} bits, its description says RGB at {}",
                info.depth
            )))
        }
    };
    let rows = Band {
        index: info.band.max(1),
        count: info.bands.max(1),
    }
    .rows(info.height);
    if info.band == 0
        || info.band > info.bands
        || info.rows != [rows.start, rows.end]
        || width != info.width
        || height != rows.len()
    {
        return Err(not_a_tile(format!(
            "its description (band {} of {}, rows {}..{} of a {}×{} image) does not fit \
             its {width}×{height} pixels; the file was changed after rendering",
            info.band, info.bands, info.rows[0], info.rows[1], info.width, info.height
        )));
    }
    Ok(TileFile {
        name: name.to_string(),
        info,
        width,
        height,
        samples,
    })
}

/// The image the tiles make.
#[derive(Clone, Debug)]
pub struct Assembled {
    /// The description they share (that of band 1).
    pub info: TileInfo,
    pub width: usize,
    pub height: usize,
    pub samples: Samples,
}

/// The fields two tiles of one image must share, with their names.
fn shared_fields(i: &TileInfo) -> [(&'static str, String); 9] {
    [
        (
            "scene",
            format!("{} (scene digest {})", i.scene_name, short(&i.scene)),
        ),
        ("settings", i.settings.clone()),
        ("image size", format!("{}×{}", i.width, i.height)),
        ("number of bands", i.bands.to_string()),
        ("frame", i.frame.to_string()),
        ("random stream", i.stream.clone()),
        ("bits per channel", i.depth.to_string()),
        ("rayshade version", i.rayshade.clone()),
        ("scene digest", i.scene.clone()),
    ]
}

/// The lines of `a` not in `b` and those of `b` not in `a`, each joined
/// with `; `.
fn differing_lines(a: &str, b: &str) -> (String, String) {
    let only = |x: &str, y: &str| {
        x.lines()
            .filter(|l| !y.lines().any(|m| m == *l))
            .collect::<Vec<_>>()
            .join("; ")
    };
    (only(a, b), only(b, a))
}

fn short(digest: &str) -> &str {
    digest.get(..12).unwrap_or(digest)
}

/// Stitches tiles into the image: they must describe one image (one
/// scene, settings, size, frame and stream) and hold each of its bands
/// once. Every problem found is reported.
pub fn assemble(tiles: &[TileFile]) -> Result<Assembled, Vec<Diagnostic>> {
    let Some(first) = tiles.first() else {
        return Err(vec![Diagnostic::new(
            codes::TILE_MISSING,
            "no tiles to assemble",
        )
        .with_help(
            "name the tiles: `rayshade assemble t1.png t2.png … -O image.png`",
        )]);
    };
    let mut problems = Vec::new();
    let reference = shared_fields(&first.info);
    for t in &tiles[1..] {
        let fields = shared_fields(&t.info);
        for ((what, a), (_, b)) in reference.iter().zip(&fields) {
            if a != b {
                let (a, b) = if *what == "settings" {
                    differing_lines(a, b)
                } else {
                    (a.clone(), b.clone())
                };
                let help = match *what {
                    "scene" | "scene digest" => {
                        "render every tile from the same scene file (and the files it includes)"
                    }
                    "frame" => "assemble the tiles of one frame at a time",
                    "rayshade version" => "render every tile with the same rayshade",
                    _ => "render every tile with the same options, only --tile's I changing",
                };
                problems.push(
                    Diagnostic::new(
                        codes::TILE_MISMATCH,
                        format!(
                            "`{}` and `{}` are tiles of different images: they differ in their {what}",
                            first.name, t.name
                        ),
                    )
                    .with_note(format!("`{}`: {a}", first.name), None)
                    .with_note(format!("`{}`: {b}", t.name), None)
                    .with_help(help),
                );
                // The first difference says it; the scene digest repeats
                // the scene's.
                break;
            }
        }
    }
    if !problems.is_empty() {
        return Err(problems);
    }
    let bands = first.info.bands;
    let mut holder: Vec<Option<&TileFile>> = vec![None; bands];
    for t in tiles {
        let slot = &mut holder[t.info.band - 1];
        match slot {
            Some(other) => problems.push(
                Diagnostic::new(
                    codes::TILE_OVERLAP,
                    format!(
                        "`{}` and `{}` both hold band {} of {bands} (rows {}..{})",
                        other.name, t.name, t.info.band, t.info.rows[0], t.info.rows[1]
                    ),
                )
                .with_help("pass each band once"),
            ),
            None => *slot = Some(t),
        }
    }
    let missing: Vec<String> = (1..=bands)
        .filter(|&i| holder[i - 1].is_none())
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        let list = missing.join(", ");
        let band = if missing.len() == 1 { "band" } else { "bands" };
        problems.push(
            Diagnostic::new(
                codes::TILE_MISSING,
                format!(
                    "{band} {list} of {bands} missing: the tiles do not cover the {}×{} image",
                    first.info.width, first.info.height
                ),
            )
            .with_help(format!(
                "render the missing {band} with `rayshade render {} --tile I/{bands} …` \
                 (the same options as the others) and pass every tile",
                first.info.scene_name
            )),
        );
    }
    if !problems.is_empty() {
        return Err(problems);
    }
    let ordered: Vec<&TileFile> = holder.into_iter().flatten().collect();
    let samples = match &first.samples {
        Samples::Eight(_) => Samples::Eight(
            ordered
                .iter()
                .flat_map(|t| match &t.samples {
                    Samples::Eight(v) => v.as_slice(),
                    Samples::Sixteen(_) => &[],
                })
                .copied()
                .collect(),
        ),
        Samples::Sixteen(_) => Samples::Sixteen(
            ordered
                .iter()
                .flat_map(|t| match &t.samples {
                    Samples::Sixteen(v) => v.as_slice(),
                    Samples::Eight(_) => &[],
                })
                .copied()
                .collect(),
        ),
    };
    Ok(Assembled {
        info: ordered[0].info.clone(),
        width: first.info.width,
        height: first.info.height,
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_cover_the_rows_once() {
        for h in [1, 2, 7, 16, 100, 257] {
            for n in 1..=h.min(9) {
                let mut next = 0;
                for i in 1..=n {
                    let r = Band { index: i, count: n }.rows(h);
                    assert_eq!(r.start, next);
                    assert!(!r.is_empty(), "band {i}/{n} of {h} rows");
                    next = r.end;
                }
                assert_eq!(next, h);
            }
        }
    }

    #[test]
    fn band_syntax() {
        assert_eq!(Band::parse("2/4"), Ok(Band { index: 2, count: 4 }));
        assert!(Band::parse("0/4").is_err());
        assert!(Band::parse("5/4").is_err());
        assert!(Band::parse("1/0").is_err());
        assert!(Band::parse("3").is_err());
        assert!(Band::parse("a/4").is_err());
    }

    #[test]
    fn digests_separate_parts() {
        assert_ne!(digest([&b"ab"[..], b"c"]), digest([&b"a"[..], b"bc"]));
        assert_eq!(digest([&b"x"[..]]).len(), 64);
    }
}
