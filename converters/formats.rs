//! The scene file formats, one line each in [`FORMATS`]: the extensions
//! that name a file of the format, its name in messages, its front end and
//! back end (if it has them), and whether it is a mesh or a 3D-printing
//! format. Everything else asks the table ([`Format::from_path`],
//! [`Format::can_write`], [`super::backend`], [`super::read_scene`]), so
//! adding a format is one folder (its reader and/or writer) and one line
//! here.

use std::path::Path;

use super::import::MeshReader;
use super::{gltf, nff, obj, print, ray, Backend, Frontend};

/// A file format, known by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// rayshade's own `.ray`.
    Ray,
    /// glTF 2.0 binary (`.glb`).
    Glb,
    /// glTF 2.0 JSON (`.gltf`, with an external `.bin` or embedded data).
    Gltf,
    /// Wavefront OBJ with an MTL material library.
    Obj,
    /// Eric Haines' Neutral File Format (the SPD's own output); read only.
    Nff,
    /// STL, binary or ASCII: the closed solids, for 3D printing; write only.
    Stl,
    /// 3MF Core: the closed solids with units and colours, for 3D
    /// printing; write only.
    ThreeMf,
}

/// One format's line in [`FORMATS`].
pub struct FormatEntry {
    pub format: Format,
    /// The extensions that name it, lower case; the first is the one
    /// [`Format::extension`] gives.
    pub extensions: &'static [&'static str],
    /// Its name in messages.
    pub name: &'static str,
    /// Its reader, if it is read.
    pub frontend: Option<&'static dyn Frontend>,
    /// Its writer, if it is written.
    pub backend: Option<&'static dyn Backend>,
    /// A mesh format read by an importer (the scene is framed for render
    /// when the file has no camera, and the file's own bytes describe it).
    pub is_mesh: bool,
    /// A 3D-printing format: only closed solids are written.
    pub is_print: bool,
}

/// Every format, in the order of [`Format`]'s variants (checked when the
/// crate is built).
#[rustfmt::skip]
pub const FORMATS: &[FormatEntry] = &[
    FormatEntry { format: Format::Ray, extensions: &["ray"], name: "rayshade (.ray)", frontend: Some(&ray::RayReader), backend: Some(&ray::RayWriter), is_mesh: false, is_print: false },
    FormatEntry { format: Format::Glb, extensions: &["glb"], name: "glTF binary (.glb)", frontend: Some(&MeshReader(gltf::read_bytes)), backend: Some(&gltf::back::GltfWriter { format: Format::Glb }), is_mesh: true, is_print: false },
    FormatEntry { format: Format::Gltf, extensions: &["gltf"], name: "glTF (.gltf)", frontend: Some(&MeshReader(gltf::read_bytes)), backend: Some(&gltf::back::GltfWriter { format: Format::Gltf }), is_mesh: true, is_print: false },
    FormatEntry { format: Format::Obj, extensions: &["obj"], name: "Wavefront OBJ (.obj)", frontend: Some(&MeshReader(obj::read::read_obj)), backend: Some(&obj::back::ObjWriter), is_mesh: true, is_print: false },
    FormatEntry { format: Format::Nff, extensions: &["nff"], name: "Neutral File Format (.nff)", frontend: Some(&MeshReader(nff::read::read_nff)), backend: None, is_mesh: true, is_print: false },
    FormatEntry { format: Format::Stl, extensions: &["stl"], name: "STL (.stl)", frontend: None, backend: Some(&print::stl::StlWriter), is_mesh: false, is_print: true },
    FormatEntry { format: Format::ThreeMf, extensions: &["3mf"], name: "3MF (.3mf)", frontend: None, backend: Some(&print::three_mf::ThreeMfWriter), is_mesh: false, is_print: true },
];

// `Format::entry` indexes the table by variant.
const _: () = {
    let mut i = 0;
    while i < FORMATS.len() {
        assert!(FORMATS[i].format as usize == i, "FORMATS is out of order");
        i += 1;
    }
};

impl Format {
    /// Its line in [`FORMATS`].
    pub fn entry(self) -> &'static FormatEntry {
        &FORMATS[self as usize]
    }

    /// The format of a path, by extension (case-insensitive).
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        FORMATS
            .iter()
            .find(|e| e.extensions.contains(&ext.as_str()))
            .map(|e| e.format)
    }

    /// Its name in messages ("Wavefront OBJ (.obj)").
    pub fn name(self) -> &'static str {
        self.entry().name
    }

    /// The extension its files are written with, without the dot.
    pub fn extension(self) -> &'static str {
        self.entry().extensions[0]
    }

    /// Whether it is a mesh format read by an importer.
    pub fn is_mesh(self) -> bool {
        self.entry().is_mesh
    }

    /// Whether there is a front end reading this format.
    pub fn can_read(self) -> bool {
        self.entry().frontend.is_some()
    }

    /// Whether there is a back end writing this format.
    pub fn can_write(self) -> bool {
        self.entry().backend.is_some()
    }

    /// Whether it is a 3D-printing format: only closed solids are written.
    pub fn is_print(self) -> bool {
        self.entry().is_print
    }

    /// Its front end, if it is read.
    pub fn frontend(self) -> Option<&'static dyn Frontend> {
        self.entry().frontend
    }

    /// Its back end, if it is written.
    pub fn backend(self) -> Option<&'static dyn Backend> {
        self.entry().backend
    }
}

/// The extensions of the formats `which` takes, for messages: with
/// [`Format::can_read`], ".ray, .glb, .gltf, .obj or .nff".
pub fn extensions_list(which: fn(Format) -> bool) -> String {
    let exts: Vec<String> = FORMATS
        .iter()
        .filter(|e| which(e.format))
        .flat_map(|e| e.extensions.iter().map(|x| format!(".{x}")))
        .collect();
    match exts.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_format_is_found_by_each_of_its_extensions() {
        for e in FORMATS {
            for x in e.extensions {
                let upper = format!("scene.{}", x.to_ascii_uppercase());
                assert_eq!(Format::from_path(Path::new(&upper)), Some(e.format));
            }
            assert_eq!(e.format.extension(), e.extensions[0]);
            // A front end or a back end, each of its own format.
            assert!(e.frontend.is_some() || e.backend.is_some(), "{}", e.name);
            if let Some(b) = e.backend {
                assert_eq!(b.format(), e.format, "{}", e.name);
            }
        }
        assert_eq!(Format::from_path(Path::new("a.txt")), None);
        assert_eq!(Format::from_path(Path::new("noext")), None);
    }

    #[test]
    fn what_is_read_and_written_comes_from_the_table() {
        assert!(Format::Ray.can_read() && Format::Ray.can_write());
        assert!(Format::Nff.can_read() && !Format::Nff.can_write());
        assert!(!Format::Stl.can_read() && Format::Stl.can_write());
        assert_eq!(
            extensions_list(Format::can_read),
            ".ray, .glb, .gltf, .obj or .nff"
        );
        assert_eq!(
            extensions_list(Format::can_write),
            ".ray, .glb, .gltf, .obj, .stl or .3mf"
        );
    }
}
