//! The MTL libraries an OBJ file names: their materials become surfaces,
//! their `map_Kd`, `map_Ka` and `map_Ks` statements image textures, and a
//! library `rayshade convert` wrote gives back its surfaces' exact values
//! from its `# rayshade:` comments.

use std::collections::HashMap;
use std::path::Path;

use super::{bad_number, number, Tokens};
use crate::converters::import::{
    image_format, image_texture, relative_name, ImageFiles, ImageFormat, Namer, Pending,
    SurfaceTextures,
};
use crate::diagnostic::{codes, Diagnostic};
use crate::scene::texture::ImageComponent;
use crate::scene::{Color, FileRef, Scene, Surface, SurfaceId};
use crate::span::Span;

/// Reads an MTL library's materials into surfaces. `base` is the offset of
/// `text` in the unit.
pub(super) fn read_mtl(
    text: &str,
    base: u32,
    dir: &Path,
    scene: &mut Scene,
    pending: &mut Pending,
    sink: &mut MtlSink,
) {
    let mut current: Option<(usize, Mtl)> = None;
    let mut offset = 0usize;
    let finish = |scene: &mut Scene, m: Option<(usize, Mtl)>| {
        if let Some((i, m)) = m {
            m.apply(&mut scene.surfaces[i]);
        }
    };
    // A library `rayshade convert` wrote: its comments hold the surfaces'
    // names and exact values.
    let by_rayshade = text.starts_with("# rayshade");
    for raw in text.split_inclusive('\n') {
        let line_start = offset;
        offset += raw.len();
        let line = raw.trim_end_matches(['\n', '\r']);
        if by_rayshade && line.starts_with('#') {
            if let Some((i, m)) = current.as_mut() {
                let toks = Tokens {
                    line,
                    at: 1,
                    base: base + line_start as u32,
                };
                native_comment(toks, &mut scene.surfaces[*i], m, sink, pending);
            }
            continue;
        }
        let line = match line.find('#') {
            Some(i) => &line[..i],
            None => line,
        };
        let mut toks = Tokens {
            line,
            at: 0,
            base: base + line_start as u32,
        };
        let Some((keyword, kw_span)) = toks.next_token() else {
            continue;
        };
        if keyword == "newmtl" {
            finish(scene, current.take());
            let Some((name, span)) = toks.rest() else {
                pending.push(
                    Diagnostic::new(codes::MESH_SYNTAX, "`newmtl` without a name"),
                    kw_span,
                    "here",
                );
                continue;
            };
            if sink.found.contains_key(name) {
                pending.push(
                    Diagnostic::new(
                        codes::MESH_SYNTAX,
                        format!("material `{name}` is defined again; the first definition is used"),
                    )
                    .with_severity(crate::diagnostic::Severity::Info),
                    span,
                    "defined again here",
                );
                continue;
            }
            let mut surface = Surface::new_surface(span);
            surface.name = Some(sink.namer.name(name, "material").into());
            let id = SurfaceId(scene.surfaces.len() as u32);
            scene.surfaces.push(surface);
            sink.found.insert(name.to_string(), id);
            current = Some((id.0 as usize, Mtl::default()));
            continue;
        }
        let Some((surface_index, m)) = current.as_mut() else {
            pending.push(
                Diagnostic::new(
                    codes::MESH_SYNTAX,
                    format!("`{keyword}` before any `newmtl`; ignored"),
                ),
                kw_span,
                "here",
            );
            continue;
        };
        let mut color = |toks: &mut Tokens| -> Option<Color> {
            let mut c = [0.0; 3];
            let mut n = 0;
            while n < 3 {
                let Some((t, s)) = toks.next_token() else {
                    break;
                };
                if n == 0 && (t == "spectral" || t == "xyz") {
                    pending.push(
                        Diagnostic::new(
                            codes::MESH_ELEMENT_DROPPED,
                            format!("`{keyword} {t}` colours are not carried over (only RGB)"),
                        ),
                        s,
                        "here",
                    );
                    return None;
                }
                match number(t) {
                    Some(v) => c[n] = v,
                    None => {
                        bad_number(pending, t, s, "a material colour");
                        return None;
                    }
                }
                n += 1;
            }
            match n {
                0 => {
                    pending.push(
                        Diagnostic::new(
                            codes::MESH_SYNTAX,
                            format!("`{keyword}` without a colour"),
                        ),
                        kw_span,
                        "here",
                    );
                    None
                }
                // `Kd r` means grey r.
                1 => Some(Color::gray(c[0])),
                _ if n == 2 => Some(Color::new(c[0], c[1], c[1])),
                _ => Some(Color::new(c[0], c[1], c[2])),
            }
        };
        match keyword {
            "Ka" => m.ka = color(&mut toks),
            "Kd" => m.kd = color(&mut toks),
            "Ks" => m.ks = color(&mut toks),
            "Tf" => m.tf = color(&mut toks),
            "Ke" => {
                let _ = color(&mut toks);
                pending.push(
                    Diagnostic::new(
                        codes::MESH_ELEMENT_DROPPED,
                        "emission (`Ke`) is not carried over: rayshade surfaces do not glow",
                    ),
                    kw_span,
                    "here",
                );
            }
            "Ns" | "d" | "Tr" | "Ni" | "illum" | "Pr" | "Pm" => {
                let value = match toks.next_token() {
                    // `d -halo 0.5`
                    Some(("-halo", _)) => toks.next_token(),
                    t => t,
                };
                let Some((t, s)) = value else {
                    pending.push(
                        Diagnostic::new(codes::MESH_SYNTAX, format!("`{keyword}` without a value")),
                        kw_span,
                        "here",
                    );
                    continue;
                };
                let Some(v) = number(t) else {
                    bad_number(pending, t, s, "a material value");
                    continue;
                };
                match keyword {
                    "Ns" => m.ns = Some(v),
                    "d" => m.d = Some(v),
                    "Tr" => m.tr = Some(v),
                    "Ni" => m.ni = Some(v),
                    "illum" => m.illum = Some(v as i32),
                    _ => {}
                }
            }
            k if k.starts_with("map_")
                || matches!(k, "bump" | "disp" | "decal" | "refl" | "norm") =>
            {
                let surface = SurfaceId(*surface_index as u32);
                map_statement(k, kw_span, &mut toks, dir, surface, sink, pending);
            }
            _ => {}
        }
    }
    finish(scene, current.take());
}

/// The rayshade surface keywords of a `# rayshade:` comment, with how
/// many numbers each takes.
const NATIVE_COMPONENTS: [(&str, usize); 11] = [
    ("ambient", 3),
    ("diffuse", 3),
    ("specular", 3),
    ("specpow", 1),
    ("reflect", 1),
    ("transp", 1),
    ("body", 3),
    ("index", 1),
    ("extinct", 1),
    ("translu", 5),
    ("noshadow", 0),
];

/// A whole-line comment of a library `rayshade convert` wrote (`toks`
/// after the `#`): `# surface NAME` names the surface as the scene did,
/// `# rayshade: …` gives its exact values, `# rayshade textures dropped:`
/// or `baked:` what the export could not keep (RS961).
fn native_comment(
    mut toks: Tokens,
    surface: &mut Surface,
    m: &mut Mtl,
    sink: &mut MtlSink,
    pending: &mut Pending,
) {
    let Some((first, first_span)) = toks.next_token() else {
        return;
    };
    match first {
        "surface" => {
            if let Some((name, _)) = toks.rest() {
                surface.name = Some(sink.namer.name(name, "material").into());
            }
        }
        "rayshade:" => {
            let mut values = Vec::new();
            while let Some((keyword, span)) = toks.next_token() {
                let Some(&(k, count)) = NATIVE_COMPONENTS.iter().find(|(k, _)| *k == keyword)
                else {
                    return native_problem(
                        pending,
                        span,
                        &format!("`{keyword}` is not a surface component"),
                    );
                };
                let mut v = Vec::with_capacity(count);
                for _ in 0..count {
                    match toks.next_token() {
                        Some((t, s)) => match number(t) {
                            Some(x) => v.push(x),
                            None => {
                                return native_problem(
                                    pending,
                                    s,
                                    &format!("`{t}` is not a number"),
                                )
                            }
                        },
                        None => {
                            return native_problem(
                                pending,
                                span,
                                &format!("`{keyword}` needs {count} numbers"),
                            )
                        }
                    }
                }
                values.push((k, v));
            }
            m.native = values;
        }
        "rayshade" => {
            let (Some(("textures", _)), Some((what, _)), Some((names, _))) =
                (toks.next_token(), toks.next_token(), toks.rest())
            else {
                return;
            };
            let how = match what {
                "dropped:" => "the export dropped them: the file does not hold them, so the surface comes back untextured",
                "baked:" => "the export baked them into the `map_Kd` image: they come back as an `image` texture of the diffuse colour",
                _ => return,
            };
            pending.push(
                Diagnostic::new(
                    codes::NOT_READ_BACK,
                    format!("the scene's textures on this surface ({names}): {how}"),
                )
                .with_help("convert the .ray scene itself where the textures matter"),
                Span::new(first_span.start, toks.base + toks.line.len() as u32),
                "not read back",
            );
        }
        _ => {}
    }
}

/// Warning RS962 at a `# rayshade:` comment that cannot be read; the MTL
/// statements are used.
fn native_problem(pending: &mut Pending, span: Span, what: &str) {
    pending.push(
        Diagnostic::new(
            codes::NATIVE_VALUES_IGNORED,
            format!(
                "{what}; this material's `# rayshade:` values are not used, its MTL statements are"
            ),
        )
        .with_help("the comment was edited or damaged; re-export the .ray scene for exact values"),
        span,
        "here",
    );
}

/// Where an MTL library's materials go: the surface names used, the
/// surfaces by material name, the textures of each surface, the images to
/// write beside the `.ray`, and the folder names are written relative to.
pub(crate) struct MtlSink<'a> {
    pub namer: &'a mut Namer,
    pub found: &'a mut HashMap<String, SurfaceId>,
    pub textures: &'a mut SurfaceTextures,
    pub images: &'a mut ImageFiles,
    /// The `.ray`'s folder (or the mesh file's when not converting).
    pub output_dir: &'a Path,
    /// Whether files may be written there (converting to `.ray`): a
    /// texture whose name rayshade cannot write is then copied under one
    /// it can, and a PNG is converted to mtv for `texture_format` mtv.
    pub copy: bool,
    pub texture_format: crate::converters::TextureFormat,
}

/// A `map_…`/`bump`/… statement: `map_Kd`, `map_Ka` and `map_Ks` become
/// `image` textures of the surface's `diffuse`, `ambient` and `specular`;
/// the others, and what rayshade cannot read, are reported.
fn map_statement(
    keyword: &str,
    kw_span: Span,
    toks: &mut Tokens,
    dir: &Path,
    surface: SurfaceId,
    sink: &mut MtlSink,
    pending: &mut Pending,
) {
    let Some((args, args_span)) = toks.rest() else {
        pending.push(
            Diagnostic::new(
                codes::MESH_SYNTAX,
                format!("`{keyword}` without a file name"),
            ),
            kw_span,
            "here",
        );
        return;
    };
    let map = MapArgs::parse(args);
    let Some((file, at)) = map.file else {
        pending.push(
            Diagnostic::new(
                codes::MESH_SYNTAX,
                format!("`{keyword}` without a file name"),
            ),
            args_span,
            "only options here",
        );
        return;
    };
    let file_span = Span::new(
        args_span.start + at as u32,
        args_span.start + (at + file.len()) as u32,
    );
    // Windows exporters write `textures\wood.png`.
    let candidates = [
        dir.join(file),
        dir.join(file.replace('\\', "/")),
        Path::new(file).to_path_buf(),
    ];
    let Some(found) = candidates.into_iter().find(|p| p.is_file()) else {
        pending.push(
            Diagnostic::new(
                codes::MISSING_TEXTURE,
                format!("texture `{file}` not found"),
            )
            .with_help(format!(
                "looked in {}; the material is imported without it",
                display_dir(dir)
            )),
            file_span,
            "named here",
        );
        return;
    };
    let component = match keyword {
        "map_Kd" => ImageComponent::Diffuse,
        "map_Ka" => ImageComponent::Ambient,
        "map_Ks" => ImageComponent::Specular,
        _ => {
            pending.push(
                Diagnostic::new(
                    codes::MESH_ELEMENT_DROPPED,
                    format!("`{keyword} {file}`: {}", why_map_dropped(keyword)),
                ),
                kw_span,
                "not carried over",
            );
            return;
        }
    };
    let bytes = match std::fs::read(&found) {
        Ok(b) => b,
        Err(e) => {
            pending.push(
                Diagnostic::new(
                    codes::MISSING_TEXTURE,
                    format!("texture `{file}` cannot be read: {e}"),
                )
                .with_help("the material is imported without it"),
                file_span,
                "named here",
            );
            return;
        }
    };
    let kind = image_format(&bytes);
    if let ImageFormat::Other(format) = kind {
        pending.push(
            Diagnostic::new(
                codes::MESH_ELEMENT_DROPPED,
                format!("texture `{file}` is {}{format} image; rayshade's image texture reads PNG, JPEG and mtv only, so it is left out", if format.starts_with("an ") { "" } else { "a " }),
            )
            .with_help("convert it to PNG or JPEG (and the `map` statement to its name) to keep it; the material keeps its colours"),
            file_span,
            "not PNG",
        );
        return;
    }
    if !map.ignored.is_empty() {
        pending.push(
            Diagnostic::new(
                codes::MESH_ELEMENT_DROPPED,
                format!(
                    "the option{} {} of `{keyword}` {} not carried over (rayshade's image texture has no equivalent)",
                    if map.ignored.len() == 1 { "" } else { "s" },
                    map.ignored.iter().map(|o| format!("`{o}`")).collect::<Vec<_>>().join(", "),
                    if map.ignored.len() == 1 { "is" } else { "are" }
                ),
            ),
            args_span,
            "options",
        );
    }
    if kind == ImageFormat::Jpeg {
        // Kept as it is or converted, it must decode: its headers say.
        if let Err(e) = crate::render::texture::image::jpeg_info(&bytes) {
            pending.push(undecodable(file, &e), file_span, "named here");
            return;
        }
    }
    let resolved = std::fs::canonicalize(&found).unwrap_or(found);
    let mut written = relative_name(&resolved, sink.output_dir);
    let unwritable = !crate::converters::ray::lexical::is_file_name(&written);
    let to_mtv =
        sink.texture_format == crate::converters::TextureFormat::Mtv && kind.converts_to_mtv();
    let mut resolved = Some(resolved);
    if sink.copy && (unwritable || to_mtv) {
        let stem = Path::new(file.rsplit(['/', '\\']).next().unwrap_or(file))
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "texture".into());
        let source = resolved.clone();
        let added = match sink.images.add_texture(
            sink.output_dir,
            "",
            &stem,
            bytes,
            source.as_deref(),
            sink.texture_format,
        ) {
            Ok(a) => a,
            Err(e) => {
                pending.push(undecodable(file, &e), file_span, "named here");
                return;
            }
        };
        if unwritable {
            pending.push(
                Diagnostic::new(
                    codes::MESH_ELEMENT_DROPPED,
                    format!(
                        "rayshade cannot write the file name `{written}` (names are words and paths of words); the texture is copied beside the .ray as `{}`",
                        added.file.written
                    ),
                ),
                file_span,
                "copied",
            );
        }
        if !added.notes.is_empty() {
            pending.push(
                crate::converters::import::conversion_note(file, &added.file.written, &added.notes),
                file_span,
                "converted",
            );
        }
        written = added.file.written.to_string();
        resolved = added.file.resolved;
    }
    let texture = image_texture(
        FileRef {
            written: written.into(),
            resolved,
            span: file_span,
        },
        component,
        map.scale,
        map.offset,
    );
    let list = sink.textures.entry(surface).or_default();
    // A second map of the same kind replaces the first.
    list.retain(|t| {
        !matches!(&t.kind, crate::scene::texture::TextureKind::Image(i) if i.component == component)
    });
    list.push(texture);
}

/// Why the map statement `keyword` (other than `map_Kd`, `map_Ka` and
/// `map_Ks`) is not carried over.
fn why_map_dropped(keyword: &str) -> &'static str {
    match keyword {
        "bump" | "map_Bump" | "map_bump" => "bump maps are not carried over: rayshade's image bump tilts normals by pixel differences scaled by the uv derivatives, not by a height, so the result would not resemble the map",
        "norm" => "normal maps are not carried over: rayshade has none",
        "disp" => "displacement maps are not carried over: rayshade has none",
        "refl" => "reflection maps are not carried over: rayshade traces reflections instead",
        "map_d" => "opacity maps are not carried over: rayshade's `transp` component scales the transparency, which cannot give 1 − d × map",
        "decal" => "decal maps are not carried over",
        _ => "this texture map is not carried over: only `map_Kd`, `map_Ka` and `map_Ks` have rayshade equivalents",
    }
}

/// The texture `file` was found but its image cannot be decoded (`e`).
fn undecodable(file: &str, e: &str) -> Diagnostic {
    Diagnostic::new(
        codes::MISSING_TEXTURE,
        format!("texture `{file}` cannot be decoded: {e}"),
    )
    .with_help("the material is imported without it; re-save the image as PNG")
}

/// The arguments of a texture map statement: options, then the file name
/// (the rest of the line: names may hold spaces).
struct MapArgs<'a> {
    /// The file name and its offset in the arguments.
    file: Option<(&'a str, usize)>,
    /// `-s u v`, `-o u v`.
    scale: [f64; 2],
    offset: [f64; 2],
    /// Options read but not carried over.
    ignored: Vec<&'a str>,
}

impl<'a> MapArgs<'a> {
    fn parse(args: &'a str) -> MapArgs<'a> {
        let mut out = MapArgs {
            file: None,
            scale: [1.0, 1.0],
            offset: [0.0, 0.0],
            ignored: Vec::new(),
        };
        let mut toks = Tokens {
            line: args,
            at: 0,
            base: 0,
        };
        loop {
            let Some((t, span)) = toks.next_token() else {
                return out;
            };
            // Fixed argument counts of the MTL options; -o -s -t take one
            // to three numbers.
            let fixed = match t {
                "-blendu" | "-blendv" | "-boost" | "-cc" | "-clamp" | "-texres" | "-bm"
                | "-imfchan" | "-type" => Some(1),
                "-mm" => Some(2),
                "-o" | "-s" | "-t" => None,
                _ => {
                    out.file = Some((args[span.start as usize..].trim_end(), span.start as usize));
                    return out;
                }
            };
            match fixed {
                Some(n) => {
                    for _ in 0..n {
                        let _ = toks.next_token();
                    }
                    // On by default; saying so loses nothing.
                    let default = matches!(t, "-blendu" | "-blendv");
                    if !default && !out.ignored.contains(&t) {
                        out.ignored.push(t);
                    }
                }
                None => {
                    let mut values = Vec::new();
                    while values.len() < 3 {
                        let save = toks.at;
                        match toks.next_token().and_then(|(v, _)| number(v)) {
                            Some(v) => values.push(v),
                            None => {
                                toks.at = save;
                                break;
                            }
                        }
                    }
                    let uv = |d: f64| {
                        [
                            values.first().copied().unwrap_or(d),
                            values.get(1).copied().unwrap_or(d),
                        ]
                    };
                    match t {
                        "-s" if uv(1.0).iter().all(|v| *v != 0.0 && v.is_finite()) => {
                            out.scale = uv(1.0)
                        }
                        "-o" if uv(0.0).iter().all(|v| v.is_finite()) => out.offset = uv(0.0),
                        _ => {
                            if !out.ignored.contains(&t) {
                                out.ignored.push(t);
                            }
                        }
                    }
                }
            }
        }
    }
}

fn display_dir(dir: &Path) -> String {
    if dir.as_os_str().is_empty() {
        "the current directory".into()
    } else {
        format!("`{}`", dir.display())
    }
}

/// The MTL statements of one material, as read.
#[derive(Default)]
struct Mtl {
    /// The exact values of a `# rayshade:` comment (rayshade's surface
    /// keywords and their numbers), over the MTL statements.
    native: Vec<(&'static str, Vec<f64>)>,
    ka: Option<Color>,
    kd: Option<Color>,
    ks: Option<Color>,
    tf: Option<Color>,
    ns: Option<f64>,
    d: Option<f64>,
    tr: Option<f64>,
    ni: Option<f64>,
    illum: Option<i32>,
}

impl Mtl {
    /// The table of `docs/import.md`.
    fn apply(&self, s: &mut Surface) {
        if let Some(c) = self.ka {
            s.ambient = c;
        }
        // MTL's default diffuse is 0.8 grey.
        s.diffuse = self.kd.unwrap_or(Color::gray(0.8));
        if let Some(c) = self.ks {
            s.specular = c;
        }
        if let Some(n) = self.ns {
            s.specpow = n.max(0.0);
        }
        let transp = match (self.d, self.tr) {
            (Some(d), _) => 1.0 - d,
            (None, Some(tr)) => tr,
            _ => 0.0,
        };
        s.transp = transp.clamp(0.0, 1.0);
        if let Some(c) = self.tf {
            s.body = c;
        }
        if let Some(n) = self.ni {
            if n > 0.0 {
                s.index = n;
            }
        }
        // illum 3, 5, 7: ray-traced reflection, by the specular colour.
        if matches!(self.illum, Some(3 | 5 | 6 | 7)) {
            s.reflect = s
                .specular
                .r
                .max(s.specular.g)
                .max(s.specular.b)
                .clamp(0.0, 1.0);
        }
        for (keyword, v) in &self.native {
            let c = || Color::new(v[0], v[1], v[2]);
            match *keyword {
                "ambient" => s.ambient = c(),
                "diffuse" => s.diffuse = c(),
                "specular" => s.specular = c(),
                "specpow" => s.specpow = v[0],
                "reflect" => s.reflect = v[0],
                "transp" => s.transp = v[0],
                "body" => s.body = c(),
                "index" => s.index = v[0],
                "extinct" => s.extinct = v[0],
                "translu" => {
                    s.translucency = v[0];
                    s.translu_color = Color::new(v[1], v[2], v[3]);
                    s.translu_exponent = v[4];
                }
                "noshadow" => s.noshadow = true,
                _ => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_arguments_keep_scale_offset_and_names_with_spaces() {
        let m = MapArgs::parse("-blendu on -s 2 3 1 -o 0.5 -clamp on -mm 0 1 my tex.png");
        assert_eq!(m.file, Some(("my tex.png", 45)));
        assert_eq!(m.scale, [2.0, 3.0]);
        assert_eq!(m.offset, [0.5, 0.0]);
        assert_eq!(m.ignored, vec!["-clamp", "-mm"]);
        let plain = MapArgs::parse("tex.png");
        assert_eq!(plain.file, Some(("tex.png", 0)));
        assert!(plain.ignored.is_empty());
        // A zero scale cannot be inverted: named, not used.
        let zero = MapArgs::parse("-s 0 1 t.png");
        assert_eq!(zero.scale, [1.0, 1.0]);
        assert_eq!(zero.ignored, vec!["-s"]);
        assert_eq!(MapArgs::parse("-bm 2").file, None);
    }
}
