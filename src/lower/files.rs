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

use super::Lowerer;
use crate::diagnostic::codes;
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
    /// Where a data file is: the working directory, then the scene's folder.
    fn resolve_data(&self, written: &str) -> Option<PathBuf> {
        let p = Path::new(written);
        if is_file(p) {
            return Some(p.to_path_buf());
        }
        let dir = self.options.scene_dir.as_ref()?;
        let q = dir.join(p);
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

    fn file_missing(&mut self, written: &str, span: Span, kind: DataKind) {
        let severity = self.options.data_file_severity;
        if self.mute(codes::DATA_FILE_MISSING, severity) {
            return;
        }
        let cwd = std::env::current_dir()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|_| ".".into());
        let mut places = format!("looked in the working directory ({cwd})");
        if let Some(dir) = &self.options.scene_dir {
            places.push_str(&format!(" and in the scene's folder ({})", dir.display()));
        }
        let d = self
            .diag(
                codes::DATA_FILE_MISSING,
                format!("cannot find {} file `{written}`", kind.what()),
                span,
                "not found",
            )
            .with_severity(severity)
            .with_help(format!(
                "{places}; the reference opens data files relative to the directory it runs in"
            ));
        self.emit(d);
    }

    fn file_invalid(&mut self, written: &str, span: Span, kind: DataKind, problem: &str) {
        let severity = self.options.data_file_severity;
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
            .with_help(match kind {
                DataKind::Heightfield => "a height field is a 32-bit integer N ≥ 2 followed by N·N 32-bit floats (4 + 4·N² bytes)",
                DataKind::Colormap => "a colormap has up to 256 lines, each starting with three integers 0–255 (red green blue)",
                DataKind::Image => "images are read in the \"mtv\" format (a line `width height`, then 3·width·height bytes of RGB) or as PNG",
            });
        self.emit(d);
    }

    /// A one-channel component (`reflect`, `transp`, `specpow`, `index`,
    /// `bump`) of a three-channel image: an error in the reference.
    pub(super) fn image_channels(&mut self, file: &FileRef, component: Span) {
        let severity = self.options.data_file_severity;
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
            check_heightfield(&h, size).map(|_| None)
        }
        DataKind::Colormap => {
            // Up to 256 lines are read; a colormap is small, but do not read
            // a huge file whole.
            let h = head(path, 1 << 20).map_err(|e| e.to_string())?;
            check_colormap(&h).map(|_| None)
        }
        DataKind::Image => {
            let h = head(path, 64).map_err(|e| e.to_string())?;
            check_image(&h, size).map(Some)
        }
    }
}

/// A height field is 4 + 4·N² bytes with N ≥ 2 (either byte order).
fn check_heightfield(h: &[u8], size: u64) -> Result<(), String> {
    let Some(first) = h.get(0..4) else {
        return Err(format!("only {size} bytes long"));
    };
    let bytes = [first[0], first[1], first[2], first[3]];
    let fits = |n: i32| n >= 2 && 4 + 4 * (n as u64) * (n as u64) == size;
    let (le, be) = (i32::from_le_bytes(bytes), i32::from_be_bytes(bytes));
    if fits(le) || fits(be) {
        Ok(())
    } else if le >= 2 && (le as u64) < 1 << 20 {
        Err(format!(
            "size {le} needs {} bytes, the file has {size}",
            4 + 4 * (le as u64) * (le as u64)
        ))
    } else {
        Err(format!(
            "the size field does not match the file's {size} bytes"
        ))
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
        // IHDR colour type: 0 grey, 4 grey + alpha; the others have colour.
        return Ok(match h.get(25) {
            Some(0) | Some(4) => 1,
            _ => 3,
        });
    }
    let bad =
        || "neither an mtv image (a line `width height`, then RGB bytes) nor a PNG".to_string();
    let (w, rest) = scan_int(h).ok_or_else(bad)?;
    let (hh, rest) = scan_int(rest).ok_or_else(bad)?;
    if rest.first() != Some(&b'\n') || w < 1 || hh < 1 {
        return Err(bad());
    }
    let header = (h.len() - rest.len() + 1) as u64;
    let need = 3 * (w as u64) * (hh as u64);
    if size < header + need {
        return Err(format!(
            "a {w}×{hh} mtv image needs {need} bytes of pixels, the file has {}",
            size.saturating_sub(header)
        ));
    }
    Ok(3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heightfield_sizes() {
        assert!(check_heightfield(&32i32.to_le_bytes(), 4100).is_ok());
        assert!(check_heightfield(&32i32.to_be_bytes(), 4100).is_ok());
        assert!(check_heightfield(&32i32.to_le_bytes(), 4000).is_err());
        assert!(check_heightfield(&1i32.to_le_bytes(), 8).is_err());
        assert!(check_heightfield(&[1, 2], 2).is_err());
    }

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
