//! Data files named by the scene: height fields, images, colormaps.
//!
//! The reference opens them relative to the current working directory
//! (LANGUAGE.md §3); we look there first and then in the scene file's
//! folder, so that `rayshade check spd/sombrero.ray` finds `hf000.tga`
//! beside the scene. Only cheap content checks are made (sizes and
//! headers); nothing is decoded. Output files (`outfile`, `report`) are
//! never opened.

use std::io::Read;
use std::path::{Path, PathBuf};

use super::{ImageFiles, Lowerer};
use crate::diagnostic::{codes, Severity};
use crate::limits::checked_image_len;
use crate::scene::FileRef;
use crate::span::Span;
use crate::syntax::ast::FileName;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum DataKind {
    Heightfield,
    Image,
    Colormap,
}

impl DataKind {
    /// Whether a texture reads it (an image or a colormap).
    fn textures(self) -> bool {
        matches!(self, DataKind::Image | DataKind::Colormap)
    }

    fn what(self) -> &'static str {
        match self {
            DataKind::Heightfield => "height field",
            DataKind::Image => "image",
            DataKind::Colormap => "colormap",
        }
    }
}

fn is_file(p: &Path) -> bool {
    std::fs::metadata(p).map(|m| m.is_file()).unwrap_or(false)
}

impl Lowerer {
    /// Where a data file is: the working directory, then the scene's
    /// folder. Each place looked at is noted in `scene.data_paths`.
    fn resolve_data(&mut self, written: &str) -> Option<PathBuf> {
        let p = Path::new(written);
        self.scene.data_paths.push(p.to_path_buf());
        if is_file(p) {
            return Some(p.to_path_buf());
        }
        let dir = self.options.scene_dir.as_ref()?;
        let q = dir.join(p);
        self.scene.data_paths.push(q.clone());
        is_file(&q).then_some(q)
    }

    /// A data file reference, resolved and checked (RS060/RS061).
    pub(super) fn data_file(&mut self, f: &FileName, kind: DataKind) -> FileRef {
        self.checked_file(f, kind).0
    }

    /// An image file and its number of colour channels, if known.
    pub(super) fn image_file(&mut self, f: &FileName) -> (FileRef, Option<u8>) {
        self.checked_file(f, DataKind::Image)
    }

    fn checked_file(&mut self, f: &FileName, kind: DataKind) -> (FileRef, Option<u8>) {
        let written: Box<str> = self.text(f.span).into();
        let resolved = self.resolve_data(&written);
        let mut channels = None;
        match &resolved {
            None => self.file_missing(&written, f.span, kind),
            Some(path) => match check_contents(path, kind) {
                Ok(c) => channels = c,
                Err(problem) => self.file_invalid(&written, f.span, kind, &problem),
            },
        }
        (
            FileRef {
                written,
                resolved,
                span: f.span,
            },
            channels,
        )
    }

    /// An output file name (`outfile`, `report`): recorded, never opened.
    pub(super) fn output_file(&self, f: &FileName) -> FileRef {
        FileRef {
            written: self.text(f.span).into(),
            resolved: None,
            span: f.span,
        }
    }

    /// The severity of a data file problem, and what becomes of the
    /// texture when the command goes on without the file.
    fn data_severity(&self, kind: DataKind) -> (Severity, Option<&'static str>) {
        match (kind, self.options.image_files) {
            (DataKind::Image, ImageFiles::NotRead { outcome }) => {
                (Severity::Warning, Some(outcome))
            }
            _ => match self.options.texture_file_severity {
                Some(s) if kind.textures() => (s, None),
                _ => (self.options.data_file_severity, None),
            },
        }
    }

    fn file_missing(&mut self, written: &str, span: Span, kind: DataKind) {
        let (severity, outcome) = self.data_severity(kind);
        if self.mute(codes::DATA_FILE_MISSING, severity) {
            return;
        }
        let (mut help, there) = if Path::new(written).is_absolute() {
            ("nothing is at this absolute path".to_string(), "there")
        } else {
            let cwd = folder_name(Path::new("."));
            match self.options.scene_dir.as_deref().map(folder_name) {
                Some(dir) if dir != cwd => (
                    format!("looked in the working directory ({cwd}), where the reference looks, and in the scene's folder ({dir})"),
                    "in one of them",
                ),
                Some(_) => (
                    format!("looked in the working directory ({cwd}, the scene's folder), where the reference looks"),
                    "there",
                ),
                None => (
                    format!("looked in the working directory ({cwd}), where the reference looks"),
                    "there",
                ),
            }
        };
        help.push_str(&match self.outermost_macro(span) {
            Some(name) => format!(
                "; the name comes from the macro `{name}`: point it at the file with `--define {name}=PATH`"
            ),
            None => format!("; put the file {there} or correct the name"),
        });
        if let Some(outcome) = outcome {
            help.push_str(&format!("; {outcome}"));
        }
        let d = self
            .diag(
                codes::DATA_FILE_MISSING,
                format!("cannot find {} file `{written}`", kind.what()),
                span,
                "not found",
            )
            .with_severity(severity)
            .with_help(help);
        self.emit(d);
    }

    /// The macro whose call in the scene's text produced `span`, if any.
    fn outermost_macro(&self, span: Span) -> Option<std::sync::Arc<str>> {
        let map = &self.unit.map;
        let start = map.locate(span.start)?;
        let outer = *map.expansion_chain(start.expansion).last()?;
        Some(map.expansion(outer).macro_name.clone())
    }

    fn file_invalid(&mut self, written: &str, span: Span, kind: DataKind, problem: &str) {
        let (severity, outcome) = self.data_severity(kind);
        if self.mute(codes::DATA_FILE_INVALID, severity) {
            return;
        }
        let d = self
            .diag(
                codes::DATA_FILE_INVALID,
                format!("`{written}` is not a valid {} file", kind.what()),
                span,
                problem.to_string(),
            )
            .with_severity(severity)
            .with_help({
                let what = match kind {
                    DataKind::Heightfield => "a height field is a 32-bit integer N ≥ 2 followed by N·N 32-bit floats (4 + 4·N² bytes)",
                    DataKind::Colormap => "a colormap has up to 256 lines, each starting with three integers 0–255 (red green blue)",
                    DataKind::Image => "images are read in the \"mtv\" format (a line `width height`, then 3·width·height bytes of RGB) or as PNG or JPEG",
                };
                match outcome {
                    Some(outcome) => format!("{what}; {outcome}"),
                    None => what.to_string(),
                }
            });
        self.emit(d);
    }

    /// A one-channel component (`reflect`, `transp`, `specpow`, `index`,
    /// `bump`) of a three-channel image: an error in the reference.
    pub(super) fn image_channels(&mut self, file: &FileRef, component: Span) {
        let (severity, _) = self.data_severity(DataKind::Image);
        if self.mute(codes::DATA_FILE_INVALID, severity) {
            return;
        }
        let d = self
            .diag(
                codes::DATA_FILE_INVALID,
                format!("`{}` has three colour channels, but this component needs one", file.written),
                component,
                "needs a one-channel image",
            )
            .with_severity(severity)
            .with_help("`reflect`, `transp`, `specpow`, `index` and `bump` read a grey-scale image; mtv images always have three channels");
        let d = self.label(d, file.span, "a three-channel image");
        self.emit(d);
    }
}

/// A folder as the help names it: `.` for the empty parent of a bare
/// file name, the absolute path where it can be made.
fn folder_name(dir: &Path) -> String {
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    std::path::absolute(dir)
        .unwrap_or_else(|_| dir.to_path_buf())
        .display()
        .to_string()
}

/// Reads at most `limit` bytes of the start of a file.
fn head(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let mut buf = Vec::new();
    std::fs::File::open(path)?
        .take(limit)
        .read_to_end(&mut buf)?;
    Ok(buf)
}

/// Checks a file's contents; returns the number of colour channels of an
/// image when known.
fn check_contents(path: &Path, kind: DataKind) -> Result<Option<u8>, String> {
    let size = std::fs::metadata(path).map_err(|e| e.to_string())?.len();
    match kind {
        DataKind::Heightfield => {
            let h = head(path, 4).map_err(|e| e.to_string())?;
            crate::proc::heightfield::layout(&h, size)
                .map(|_| None)
                .map_err(|e| e.to_string())
        }
        DataKind::Colormap => {
            // Up to 256 lines are read; a colormap is small, but do not read
            // a huge file whole.
            let h = head(path, 1 << 20).map_err(|e| e.to_string())?;
            check_colormap(&h).map(|_| None)
        }
        DataKind::Image => {
            let h =
                head(path, crate::limits::MAX_MTV_HEADER_LINE as u64).map_err(|e| e.to_string())?;
            if h.starts_with(crate::render::texture::image::JPEG_SIGNATURE) {
                // A JPEG's size is in a frame header that may follow
                // any amount of metadata: read it whole.
                let whole = std::fs::read(path).map_err(|e| e.to_string())?;
                let (_, _, channels) = crate::render::texture::image::jpeg_info(&whole)?;
                return Ok(Some(channels as u8));
            }
            check_image(&h, size).map(Some)
        }
    }
}

/// Reads an optionally signed integer after optional blanks, like `%d`.
fn scan_int(s: &[u8]) -> Option<(i64, &[u8])> {
    let mut i = 0;
    while i < s.len()
        && (s[i] == b' ' || s[i] == b'\t' || s[i] == b'\r' || s[i] == 0x0b || s[i] == 0x0c)
    {
        i += 1;
    }
    let start = i;
    if i < s.len() && (s[i] == b'+' || s[i] == b'-') {
        i += 1;
    }
    let digits = i;
    while i < s.len() && s[i].is_ascii_digit() {
        i += 1;
    }
    if i == digits {
        return None;
    }
    let v = std::str::from_utf8(&s[start..i])
        .ok()?
        .parse::<i64>()
        .ok()?;
    Some((v, &s[i..]))
}

/// Each of the first 256 lines must start with three integers 0–255.
fn check_colormap(text: &[u8]) -> Result<(), String> {
    // The final newline does not start another line.
    let body = text.strip_suffix(b"\n").unwrap_or(text);
    if body.is_empty() {
        return Ok(());
    }
    for (i, line) in body.split(|&b| b == b'\n').take(256).enumerate() {
        let mut rest = line;
        for _ in 0..3 {
            match scan_int(rest) {
                Some((v, r)) if (0..=255).contains(&v) => rest = r,
                _ => {
                    return Err(format!(
                        "line {} does not start with three integers 0–255",
                        i + 1
                    ))
                }
            }
        }
    }
    Ok(())
}

/// An mtv image (`W H\n` then 3·W·H bytes) or a PNG.
fn check_image(h: &[u8], size: u64) -> Result<u8, String> {
    const PNG: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
    if h.starts_with(&PNG) {
        // IHDR: width and height (big-endian), then depth and colour type.
        let dim = |at: usize| {
            h.get(at..at + 4)
                .map_or(0, |b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as usize)
        };
        checked_image_len(dim(16), dim(20), 3)?;
        // Colour type: 0 grey, 4 grey + alpha; the others have colour.
        return Ok(match h.get(25) {
            Some(0) | Some(4) => 1,
            _ => 3,
        });
    }
    let header = crate::render::texture::image::mtv_header(h).map_err(|why| {
        format!(
            "neither an mtv image (a line `width height`, then RGB bytes: {why}) nor a PNG or JPEG"
        )
    })?;
    let (w, hh) = (header.width, header.height);
    let need = checked_image_len(w, hh, 3)? as u64;
    let pixels_at = header.pixels_at as u64;
    if size < pixels_at + need {
        return Err(format!(
            "a {w}×{hh} mtv image needs {need} bytes of pixels, the file has {}",
            size.saturating_sub(pixels_at)
        ));
    }
    Ok(3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colormaps() {
        assert!(check_colormap(b"0 0 0\n255 255 255\n").is_ok());
        assert!(check_colormap(b"0 0 0 extra\n  1\t2 3\n").is_ok());
        assert!(check_colormap(b"0 0\n").is_err());
        assert!(check_colormap(b"0 0 256\n").is_err());
        assert!(check_colormap(b"0 0 0\n\n1 1 1\n").is_err());
        assert!(check_colormap(b"").is_ok());
    }

    #[test]
    fn images() {
        let mut mtv = b"2 1\n".to_vec();
        mtv.extend_from_slice(&[0; 6]);
        assert_eq!(check_image(&mtv, mtv.len() as u64), Ok(3));
        assert!(check_image(&mtv, mtv.len() as u64 - 1).is_err());
        assert!(check_image(b"GIF89a", 100).is_err());
        let mut png = vec![0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
        png.resize(26, 0);
        png[25] = 0;
        assert_eq!(check_image(&png, 100), Ok(1));
    }
}
