//! The glTF reader's image textures: an image file beside the glTF file
//! (named by its path from the `.ray`, or copied beside it) or an image
//! embedded in the file (written beside the `.ray`, or kept in memory when
//! rendering straight from the file).

use std::path::{Path, PathBuf};

use super::{base64_decode, percent_decode, GltfReader};
use crate::converters::import::{
    conversion_note, image_format, relative_name, AddedTexture, ImageFormat,
};
use crate::converters::TextureFormat;
use crate::diagnostic::{codes, Diagnostic};
use crate::scene::FileRef;
use crate::span::Span;

impl GltfReader<'_> {
    /// The file an image texture names: an image file beside the glTF
    /// file (by its path from the `.ray`), or an embedded image written
    /// beside the `.ray`. `None` (reported) when it cannot be used. An
    /// image is looked at once: the textures using it again get the same
    /// answer.
    pub(super) fn image_file(
        &mut self,
        texture: &gltf::Texture,
        path: &str,
        buffers: &[Option<Vec<u8>>],
    ) -> Option<FileRef> {
        let image = texture.source();
        let index = image.index();
        if let Some(r) = self.image_refs.get(&index) {
            return r.clone();
        }
        let r = self.read_image_file(&image, path, buffers);
        self.image_refs.insert(index, r.clone());
        r
    }

    /// [`Self::image_file`] the first time `image` is used (by `path`).
    fn read_image_file(
        &mut self,
        image: &gltf::Image,
        path: &str,
        buffers: &[Option<Vec<u8>>],
    ) -> Option<FileRef> {
        let index = image.index();
        let at = format!("images[{index}]");
        let name = image
            .name()
            .map(str::to_owned)
            .unwrap_or_else(|| format!("image{index}"));
        // gltf's `Image::source` unwraps what the validation leaves
        // optional: a `uri` or a `bufferView`, with its `mimeType`.
        let json = &self.doc.as_json().images[index];
        let missing = match (&json.uri, &json.buffer_view, &json.mime_type) {
            (None, None, _) => Some(("it has neither a `uri` nor a `bufferView`", at.clone())),
            (_, Some(_), None) => Some((
                "an image in a `bufferView` needs a `mimeType`",
                format!("{at}.bufferView"),
            )),
            _ => None,
        };
        if let Some((why, place)) = missing {
            let d = Diagnostic::new(codes::INVALID_MESH_FILE, format!("image {index}: {why}"))
                .with_help("the material is imported without its texture");
            return self.image_problem(d, path, &place, "this image");
        }
        let embedded: Option<Vec<u8>> = match image.source() {
            gltf::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => {
                return self.external_image(uri, &name, &at, path);
            }
            gltf::image::Source::Uri { uri, .. } => uri
                .split_once(";base64,")
                .and_then(|(_, data)| base64_decode(data)),
            gltf::image::Source::View { view, .. } => buffers
                .get(view.buffer().index())
                .and_then(|b| b.as_deref())
                .and_then(|b| b.get(view.offset()..view.offset() + view.length()))
                .map(<[u8]>::to_vec),
        };
        let Some(bytes) = embedded else {
            let d = Diagnostic::new(
                codes::INVALID_MESH_FILE,
                format!("the data of image {index} cannot be read"),
            )
            .with_help("the material is imported without its texture");
            return self.image_problem(d, path, &at, "this image");
        };
        let unreadable = match image_format(&bytes) {
            ImageFormat::Png | ImageFormat::Jpeg => None,
            ImageFormat::Mtv => Some("an mtv"),
            ImageFormat::Other(format) => Some(format),
        };
        if let Some(format) = unreadable {
            let d = unreadable_format(&name, format);
            return self.image_problem(d, path, &at, "embedded image");
        }
        let Some(out) = self.output_dir else {
            // Rendered (or baked) straight from the file: the scene keeps
            // the image's bytes under a name of its own.
            let key = PathBuf::from(format!("{}#images[{index}]", self.file.display()));
            self.embedded_files.0.insert(key.clone(), bytes.into());
            return Some(FileRef {
                written: format!("images[{index}]").into(),
                resolved: Some(key),
                span: Span::default(),
            });
        };
        let prefix = self.image_prefix.clone();
        match self
            .images
            .add_texture(out, &prefix, &name, bytes, None, self.texture_format)
        {
            Ok(added) => {
                self.conversion_note(&at, &name, &added);
                Some(added.file)
            }
            Err(e) => {
                let d = Diagnostic::new(
                    codes::INVALID_MESH_FILE,
                    format!("the embedded image {index} cannot be decoded: {e}"),
                )
                .with_help("the material is imported without its texture");
                self.image_problem(d, path, &at, "this image")
            }
        }
    }

    /// An image file beside the glTF file, named by `uri` in image `at`
    /// (`name`): by its path from the `.ray`, or copied beside the `.ray`
    /// when rayshade cannot write that path or it becomes an mtv file.
    fn external_image(&mut self, uri: &str, name: &str, at: &str, path: &str) -> Option<FileRef> {
        let file = self.image_dir.join(percent_decode(uri));
        if !file.is_file() {
            let d = Diagnostic::new(
                codes::MISSING_TEXTURE,
                format!("texture image `{uri}` not found"),
            )
            .with_help(format!(
                "looked in `{}`; the material is imported without it",
                self.image_dir.display()
            ));
            return self.image_problem(d, path, &format!("{at}.uri"), "named here");
        }
        let head = read_head(&file);
        if let ImageFormat::Other(format) = image_format(&head) {
            let d = unreadable_format(uri, format);
            return self.image_problem(d, path, &format!("{at}.uri"), "not PNG");
        }
        let resolved = std::fs::canonicalize(&file).unwrap_or(file);
        let written = relative_name(&resolved, self.output_dir.unwrap_or(self.image_dir));
        let unwritable = !crate::converters::ray::lexical::is_file_name(&written);
        let to_mtv =
            self.texture_format == TextureFormat::Mtv && image_format(&head).converts_to_mtv();
        let out = match self.output_dir {
            Some(out) if unwritable || to_mtv => out,
            _ => {
                return Some(FileRef {
                    written: written.into(),
                    resolved: Some(resolved),
                    span: Span::default(),
                })
            }
        };
        let stem = resolved
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| name.to_owned());
        let added = std::fs::read(&resolved)
            .map_err(|e| e.to_string())
            .and_then(|bytes| {
                self.images
                    .add_texture(out, "", &stem, bytes, Some(&resolved), self.texture_format)
            });
        match added {
            Ok(added) => {
                if unwritable {
                    self.places.report(
                        self.pending,
                        Diagnostic::new(
                            codes::MESH_ELEMENT_DROPPED,
                            format!(
                                "rayshade cannot write the file name `{written}` (names are words and paths of words); the image is copied beside the .ray as `{}`",
                                added.file.written
                            ),
                        ),
                        &format!("{at}.uri"),
                        "copied",
                    );
                }
                self.conversion_note(at, uri, &added);
                Some(added.file)
            }
            Err(e) => {
                let d = Diagnostic::new(
                    codes::MISSING_TEXTURE,
                    format!("texture image `{uri}` cannot be decoded: {e}"),
                )
                .with_help("the material is imported without it; re-save the image as PNG");
                self.image_problem(d, path, &format!("{at}.uri"), "named here")
            }
        }
    }

    /// Reports why an image cannot be used by the texture at `path`, at
    /// `where_` in the file: `None`, the texture's file.
    fn image_problem(
        &mut self,
        d: Diagnostic,
        path: &str,
        where_: &str,
        label: &str,
    ) -> Option<FileRef> {
        self.places.report(
            self.pending,
            d.with_note(format!("used by `{path}`"), None),
            where_,
            label,
        );
        None
    }

    /// The RS960 note of an image whose conversion to mtv lost something.
    fn conversion_note(&mut self, at: &str, name: &str, added: &AddedTexture) {
        if !added.notes.is_empty() {
            self.places.report(
                self.pending,
                conversion_note(name, &added.file.written, &added.notes),
                at,
                "converted",
            );
        }
    }
}

/// The first bytes of a file (enough to tell its image format).
fn read_head(path: &Path) -> Vec<u8> {
    use std::io::Read;
    let mut head = Vec::with_capacity(64);
    if let Ok(f) = std::fs::File::open(path) {
        let _ = f.take(64).read_to_end(&mut head);
    }
    head
}

fn unreadable_format(name: &str, format: &str) -> Diagnostic {
    let article = if format.starts_with("a") { "" } else { "a " };
    Diagnostic::new(
        codes::MESH_ELEMENT_DROPPED,
        format!("texture image `{name}` is {article}{format} image; rayshade's image texture here reads PNG and JPEG (and mtv files by name), so it is left out"),
    )
    .with_help("convert the image to PNG or JPEG to keep it; the material keeps its colours")
}
