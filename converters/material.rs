//! From rayshade surfaces (Phong-style: ambient, diffuse, specular,
//! specpow, reflect, transp, index, body, extinct, translu) to glTF's PBR
//! metallic-roughness with KHR_materials_specular, _ior, _transmission and
//! _volume. The table and its derivation are in `docs/export.md`
//! ("Materials"); keep the two in step.
//!
//! The lights are converted so that a Lambertian base colour ρ lit by a
//! light gives the pixel rayshade gives a surface of diffuse ρ
//! (`docs/export.md`, "Lights"); everything here is chosen on that scale.

use crate::scene::{Color, Surface};

/// F0 of a dielectric of index 1.5, glTF's default: what
/// `specularColorFactor` multiplies for an opaque material.
pub const F0_DEFAULT_IOR: f64 = 0.04;

/// Below this luminance of reflect × specular a mirror is faint: the
/// material keeps the highlight's roughness instead of a sharp lobe.
pub const FAINT_MIRROR: f64 = 0.1;

/// How far (per channel, diffuse and mirror errors added) a metallic mix
/// may miss rayshade's diffuse and mirror colours unreported.
pub const HUE_TOLERANCE: f64 = 0.1;

/// A PBR material in glTF's terms, before writing.
#[derive(Clone, Debug, PartialEq)]
pub struct Pbr {
    pub base_color: [f64; 4],
    pub metallic: f64,
    pub roughness: f64,
    /// KHR_materials_specular: factor and colour (the colour may exceed 1:
    /// it multiplies the F0 of the index of refraction).
    pub specular: Option<(f64, [f64; 3])>,
    /// KHR_materials_ior.
    pub ior: Option<f64>,
    /// KHR_materials_transmission.
    pub transmission: Option<f64>,
    /// KHR_materials_volume: attenuation colour and distance.
    pub volume: Option<([f64; 3], f64)>,
    /// What rayshade has and PBR does not (kept in extras): translucency.
    pub translucency: Option<(f64, [f64; 3], f64)>,
    /// What the mapping could not keep, one sentence each, for the
    /// writer's diagnostic.
    pub approximations: Vec<String>,
}

fn clamp01(c: Color) -> [f64; 3] {
    [c.r, c.g, c.b].map(|v| {
        if v.is_finite() {
            v.clamp(0.0, 1.0)
        } else {
            0.0
        }
    })
}

fn max3(c: [f64; 3]) -> f64 {
    c[0].max(c[1]).max(c[2])
}

/// Rec. 709 luminance of a linear colour.
pub fn luminance(c: [f64; 3]) -> f64 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// GGX α² of the width of rayshade's highlight `(R·L)^n`: that is a Phong
/// lobe around the mirror direction, and the half vector turns half as
/// far as the reflected one, so it is a Blinn–Phong lobe of exponent
/// about 4n; Blinn–Phong of exponent m matches GGX α² = 2/(m + 2), the
/// usual equivalence of the two lobes' widths: α² = 2/(4n + 2).
fn alpha2_from_specpow(specpow: f64) -> f64 {
    2.0 / (4.0 * specpow + 2.0)
}

/// rayshade's specpow as a glTF roughness (= √α, α² from
/// [`alpha2_from_specpow`]).
pub fn roughness_from_specpow(specpow: f64) -> f64 {
    if !(specpow.is_finite() && specpow > 0.0) {
        return 1.0;
    }
    alpha2_from_specpow(specpow).sqrt().sqrt().clamp(0.0, 1.0)
}

/// The inverse of [`roughness_from_specpow`], for reading glTF.
pub fn specpow_from_roughness(roughness: f64) -> f64 {
    let alpha = (roughness * roughness).max(1e-4);
    ((1.0 / (alpha * alpha) - 1.0) / 2.0).clamp(1.0, 1e4)
}

/// The F0 that gives a GGX lobe of the width of rayshade's highlight
/// `ks (R·L)^n` the same peak: at normal incidence GGX reflects
/// F0 · D / 4 = F0 / (4π α²) of the irradiance, which the lights make π
/// times the rayshade light colour, so F0 / (4 α²) = ks:
/// F0 = 4 α² ks = 4 ks / (2n + 1). (It is also the lobe's energy,
/// ks · 2/(n + 2), to within 2 %–25 % for n ≥ 1.)
pub fn f0_from_highlight(ks: f64, specpow: f64) -> f64 {
    if !(specpow.is_finite() && specpow > 0.0) {
        return 0.0;
    }
    4.0 * alpha2_from_specpow(specpow) * ks
}

/// F0 of a dielectric of index `ior` in air.
pub fn f0_of_ior(ior: f64) -> f64 {
    ((ior - 1.0) / (ior + 1.0)).powi(2)
}

/// The base colour B and factor f of glTF's mix of two layers, (1 − f)·B
/// of the first (diffuse) and f·B of the second (mirror as metal, or
/// transmission), for rayshade's sum of `first` and `second`:
/// B = first + second (clamped to 1), f = Y(second) / Y(B) (f is one number
/// for three channels), exact when the two have one hue and B ≤ 1.
fn layer_mix(first: [f64; 3], second: [f64; 3]) -> ([f64; 3], f64) {
    let sum = [0, 1, 2].map(|c| first[c] + second[c]);
    let y = luminance(sum);
    let f = if y > 0.0 {
        (luminance(second) / y).clamp(0.0, 1.0)
    } else {
        1.0
    };
    (sum.map(|c| c.min(1.0)), f)
}

/// The notes for what [`layer_mix`] approximates: a sum above 1, two
/// hues.
fn note_layer_mix(
    notes: &mut Vec<String>,
    first: [f64; 3],
    second: [f64; 3],
    base: [f64; 3],
    f: f64,
    what: &str,
) {
    let sum = max3([0, 1, 2].map(|c| first[c] + second[c]));
    if sum > 1.0 {
        notes.push(format!(
            "diffuse + {what} reaches {sum:.3}: more than PBR's base colour holds, so it is clamped to 1"
        ));
    }
    let error = (0..3)
        .map(|c| ((1.0 - f) * base[c] - first[c]).abs() + (f * base[c] - second[c]).abs())
        .fold(0.0, f64::max);
    if error > HUE_TOLERANCE {
        notes.push(format!(
            "its diffuse and {what} colours differ in hue, and one factor mixes them (off by up to {error:.3})"
        ));
    }
}

/// The note for colours PBR cannot hold: a channel outside 0–1 (rayshade
/// takes any number) is clamped.
pub fn out_of_range_note(s: &Surface) -> Option<String> {
    let mut colours = vec![("diffuse", s.diffuse), ("specular", s.specular)];
    if s.transp > 0.0 {
        colours.push(("body", s.body));
    }
    let outside: Vec<&str> = colours
        .iter()
        .filter(|(_, c)| c.to_array().iter().any(|v| !(0.0..=1.0).contains(v)))
        .map(|(name, _)| *name)
        .collect();
    (!outside.is_empty()).then(|| {
        format!(
            "its {} colour has channels outside 0–1, which PBR colours cannot hold: they are clamped",
            outside.join(" and ")
        )
    })
}

/// The notes for what a transparent surface's medium loses: an index below
/// 1 (glTF's ior is at least 1) and an extinct that is not an attenuation.
fn note_medium(notes: &mut Vec<String>, s: &Surface) {
    if s.index.is_finite() && s.index < 1.0 {
        notes.push(format!(
            "its index of refraction {} is below glTF's least, 1: it becomes 1 (no refraction)",
            s.index
        ));
    }
    if !(s.extinct > 0.0 && s.extinct <= 1.0) {
        notes.push(format!(
            "its extinct {} is not an attenuation (0 < extinct ≤ 1): light inside is not attenuated",
            s.extinct
        ));
    }
}

/// Maps a surface; the `docs/export.md` table says why each line is so.
/// rayshade's ambient term is not here: it becomes the scene's
/// environment (`extras.rayshade.environment`), not an emission.
pub fn pbr(s: &Surface) -> Pbr {
    let mut notes: Vec<String> = out_of_range_note(s).into_iter().collect();
    let kd = clamp01(s.diffuse);
    let ks = clamp01(s.specular);
    let reflect = if s.reflect.is_finite() {
        s.reflect.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let transp = if s.transp.is_finite() {
        s.transp.clamp(0.0, 1.0)
    } else {
        0.0
    };
    // Mirror reflectance: rayshade reflects Kr = reflect · specular of
    // what the reflected ray sees, at every angle.
    let kr = ks.map(|c| reflect * c);
    // One roughness per material: sharp for refraction and for a mirror
    // that shows (rayshade's reflections are sharp), else the highlight's.
    // A faint mirror is left to the glossy lobe of the highlight.
    let sharp = luminance(kr) >= FAINT_MIRROR || transp > 0.0;
    let highlight = ks.map(|c| f0_from_highlight(c, s.specpow));
    if !sharp && max3(highlight) > 1.0 {
        notes.push(format!(
            "its highlight (specular {:.3}, specpow {}) is broader and brighter than any PBR lobe: F0 is clamped to 1",
            max3(ks),
            s.specpow
        ));
    }
    if !sharp && max3(kr) > 0.0 {
        notes.push(format!(
            "its faint mirror (reflect × specular {:.3}) becomes part of the glossy highlight, blurred by specpow {}",
            max3(kr),
            s.specpow
        ));
    }
    if sharp && max3(highlight) > 0.0 {
        notes.push(format!(
            "glTF has one roughness per material: the reflection is kept sharp, so the specpow {} highlight of the lights becomes a point",
            s.specpow
        ));
    }
    let mut base = kd;
    let mut metallic = 0.0;
    let mut ior = None;
    let mut transmission = None;
    let mut volume = None;
    // The dielectric F0 the specular extension describes, before the
    // ior's own F0 divides it out: the highlight's when the lobe is glossy,
    // the mirror's when it is sharp (a sharp lobe shows no highlight).
    let mut f0 = if sharp {
        [0.0; 3]
    } else {
        let mut f0 = highlight.map(|c| c.min(1.0));
        for i in 0..3 {
            f0[i] = f0[i].max(kr[i]);
        }
        f0
    };
    let mut f0_ior = F0_DEFAULT_IOR;
    if transp > 0.0 {
        // rayshade adds diffuse kd and transmission transp · body (of what
        // is behind). glTF splits one base colour B between a diffuse part
        // (1 − t)·B and a transmitted part t·B: the same mix as the
        // metallic one below, with t for m.
        let body = clamp01(s.body);
        let transmitted = body.map(|c| transp * c);
        let (b, t) = layer_mix(kd, transmitted);
        base = b;
        note_layer_mix(&mut notes, kd, transmitted, b, t, "transmission");
        transmission = Some(t);
        note_medium(&mut notes, s);
        // An index below 1 has no glTF form (ior ≥ 1); 1 is the nearest.
        let index = if s.index.is_finite() {
            s.index.max(1.0)
        } else {
            1.5
        };
        ior = Some(index);
        f0_ior = f0_of_ior(index);
        // The mirror part of a transparent surface is its dielectric
        // reflection (metal does not transmit).
        f0 = kr;
        // rayshade: transmitted light × extinct^distance. glTF: ×
        // colour^(distance / attenuationDistance); with distance 1 the two
        // agree for a grey colour `extinct`.
        volume = (s.extinct > 0.0 && s.extinct < 1.0).then_some(([s.extinct; 3], 1.0));
    } else if sharp {
        // Diffuse kd and mirror kr add up in rayshade. A metallic mix of
        // base colour B gives (1 − m)·B of diffuse and m·B of mirror.
        // (Writing the mirror as the dielectric F0 instead, with
        // specularColorFactor above 1, renders darker in Blender: solids.ray
        // and rings.ray compared worse.)
        let (b, m) = layer_mix(kd, kr);
        base = b;
        metallic = m;
        note_layer_mix(&mut notes, kd, kr, b, m, "mirror");
    }
    let roughness = if sharp {
        0.0
    } else {
        roughness_from_specpow(s.specpow)
    };
    // specularFactor scales F0 and F90 together: 0 where rayshade has no
    // specular reflection at all (no highlight, no mirror), else 1.
    let specular = if max3(f0) > 0.0 && f0_ior < 1e-6 {
        notes.push(
            "an index of refraction of 1 reflects nothing in PBR: its mirror and highlight are lost"
                .into(),
        );
        Some((0.0, [1.0; 3]))
    } else if max3(f0) > 0.0 {
        Some((1.0, f0.map(|c| c / f0_ior)))
    } else {
        Some((0.0, [1.0; 3]))
    };
    if s.translucency > 0.0 {
        notes.push(
            "translucency (diffuse transmission) has no core glTF equivalent; it is kept in the material's extras"
                .into(),
        );
    }
    if s.noshadow {
        notes.push(
            "`noshadow` (no shadows fall on it) has no glTF equivalent: clients shade it with shadows; it is kept in the material's extras"
                .into(),
        );
    }
    Pbr {
        base_color: [base[0], base[1], base[2], 1.0],
        metallic,
        roughness,
        specular,
        ior,
        transmission,
        volume,
        translucency: (s.translucency > 0.0).then_some((
            s.translucency,
            clamp01(s.translu_color),
            s.translu_exponent,
        )),
        approximations: notes,
    }
}

/// Roughness up to which a glTF material is read as a mirror: rayshade's
/// reflections are sharp, and the writer writes 0 for its mirrors (the
/// glossiest highlight it writes, specpow 10⁴, is roughness 0.084).
pub const SHARP_ROUGHNESS: f64 = 0.1;

/// The inverse of [`pbr`], for glTF materials without rayshade's extras
/// (docs/import.md, "Materials"). The mirror colour is F0: metallic × base
/// plus the dielectric's (KHR_materials_specular colour × factor × the F0
/// of the ior); a sharp lobe (roughness ≤ [`SHARP_ROUGHNESS`], or
/// transmission) is rayshade's mirror (`reflect` 1, `specular` F0), a
/// glossy one its highlight (specpow from the roughness, `specular` the F0
/// that [`f0_from_highlight`] gives, `reflect` 0). The diffuse colour is
/// what metal and transmission leave of the base colour; transmission t of
/// base colour B lets t·B through, as `transp` t and `body` B do. Emission is the caller's (glTF's
/// emissive factor is not in [`Pbr`]).
pub fn surface_from_pbr(p: &Pbr) -> Surface {
    let mut s = Surface::new_surface(Default::default());
    let unit = |c: f64| {
        if c.is_finite() {
            c.clamp(0.0, 1.0)
        } else {
            0.0
        }
    };
    let base = [p.base_color[0], p.base_color[1], p.base_color[2]].map(unit);
    let metallic = unit(p.metallic);
    let transmission = unit(p.transmission.unwrap_or(0.0));
    let ior = p.ior.filter(|i| i.is_finite() && *i >= 1.0).unwrap_or(1.5);
    let (factor, color) = p.specular.unwrap_or((1.0, [1.0; 3]));
    let dielectric = color.map(|c| unit(c * factor * f0_of_ior(ior)));
    let keep = (1.0 - metallic) * (1.0 - transmission);
    s.diffuse = Color::new(base[0] * keep, base[1] * keep, base[2] * keep);
    let mut f0 = [0, 1, 2].map(|i| metallic * base[i] + (1.0 - metallic) * dielectric[i]);
    if transmission > 0.0 {
        s.transp = transmission;
        s.index = ior;
        s.body = Color::new(base[0], base[1], base[2]);
        // Metal does not transmit: the mirror is the dielectric's.
        f0 = dielectric;
        if let Some((c, distance)) = p.volume.filter(|(_, d)| *d > 0.0 && d.is_finite()) {
            let mean = (c[0] + c[1] + c[2]) / 3.0;
            s.extinct = unit(mean).powf(1.0 / distance);
        }
    }
    let sharp = p.roughness <= SHARP_ROUGHNESS || transmission > 0.0;
    s.specpow = specpow_from_roughness(p.roughness);
    if sharp {
        s.reflect = if max3(f0) > 0.0 { 1.0 } else { 0.0 };
        s.specular = Color::new(f0[0], f0[1], f0[2]);
    } else {
        let per_ks = f0_from_highlight(1.0, s.specpow);
        let ks = f0.map(|c| if per_ks > 0.0 { unit(c / per_ks) } else { 0.0 });
        s.specular = Color::new(ks[0], ks[1], ks[2]);
        s.reflect = 0.0;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_surface_is_plastic_with_a_matched_highlight() {
        let p = pbr(&Surface::default_surface());
        assert_eq!(p.base_color, [0.6, 0.6, 0.6, 1.0]);
        assert_eq!(p.metallic, 0.0);
        assert!(p.ior.is_none() && p.transmission.is_none());
        let r = p.roughness;
        assert!(r > 0.4 && r < 0.5, "{r}");
        assert!((specpow_from_roughness(r) - 12.0).abs() < 1e-9);
        // specular 0.5, specpow 12: F0 = 4 · 0.5 / 25.
        let (factor, color) = p.specular.unwrap();
        assert_eq!(factor, 1.0);
        assert!((color[0] * F0_DEFAULT_IOR - 2.0 / 25.0).abs() < 1e-12);
        assert!(p.approximations.is_empty(), "{:?}", p.approximations);
    }

    #[test]
    fn a_mirror_is_sharp_and_reflects_kr() {
        let mut s = Surface::new_surface(Default::default());
        s.diffuse = Color::gray(0.2);
        s.specular = Color::gray(0.8);
        s.reflect = 0.5;
        let p = pbr(&s);
        assert_eq!(p.roughness, 0.0);
        // kr = 0.4: base 0.6, of which 0.4 / 0.6 is metal.
        assert!((p.base_color[0] - 0.6).abs() < 1e-12);
        assert!((p.metallic - 0.4 / 0.6).abs() < 1e-12);
        // The diffuse part (1 − m)·B is rayshade's diffuse.
        assert!(((1.0 - p.metallic) * p.base_color[0] - 0.2).abs() < 1e-12);
        // The metal is the mirror: no dielectric reflection on top.
        assert_eq!(p.specular, Some((0.0, [1.0; 3])));
    }

    #[test]
    fn a_white_mirror_on_a_red_ball_is_a_tinted_metal_and_says_so() {
        let mut s = Surface::new_surface(Default::default());
        s.diffuse = Color::new(0.8, 0.0, 0.0);
        s.specular = Color::gray(0.5);
        s.specpow = 32.0;
        s.reflect = 1.0;
        let p = pbr(&s);
        assert_eq!(p.base_color, [1.0, 0.5, 0.5, 1.0]);
        assert_eq!(p.roughness, 0.0);
        assert!(p.approximations.iter().any(|n| n.contains("differ in hue")));
        assert!(p.approximations.iter().any(|n| n.contains("clamped to 1")));
    }

    #[test]
    fn a_faint_mirror_keeps_its_highlight() {
        let mut s = Surface::new_surface(Default::default());
        s.diffuse = Color::new(0.75, 0.375, 0.075);
        s.specular = Color::gray(0.25);
        s.specpow = 3.0827;
        s.reflect = 0.25;
        let p = pbr(&s);
        assert_eq!(p.roughness, roughness_from_specpow(3.0827));
        assert_eq!(p.metallic, 0.0);
        let (factor, color) = p.specular.unwrap();
        assert_eq!(factor, 1.0);
        assert!((color[0] * F0_DEFAULT_IOR - 4.0 * 0.25 / (2.0 * 3.0827 + 1.0)).abs() < 1e-12);
        assert_eq!(p.approximations.len(), 1, "{:?}", p.approximations);
    }

    #[test]
    fn glass_transmits_and_reflects_with_its_own_f0() {
        let mut s = Surface::new_surface(Default::default());
        s.transp = 0.9;
        s.index = 1.5;
        s.extinct = 0.8;
        s.specular = Color::gray(0.5);
        s.reflect = 0.4;
        let p = pbr(&s);
        // No diffuse: everything not reflected is transmitted, tinted by
        // transp · body = 0.9.
        assert_eq!(p.transmission, Some(1.0));
        assert!((p.base_color[0] - 0.9).abs() < 1e-12, "{:?}", p.base_color);
        assert_eq!(p.ior, Some(1.5));
        assert_eq!(p.volume, Some(([0.8; 3], 1.0)));
        assert_eq!(p.metallic, 0.0);
        assert_eq!(p.roughness, 0.0);
        // The mirror's 0.2, not the highlight's 8 · 0.5 / 17.
        let (_, color) = p.specular.unwrap();
        assert!((color[0] * f0_of_ior(1.5) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn diffuse_and_transmission_share_the_base_colour() {
        // glass.ray: diffuse 0.08, transp 1, body 0.8.
        let mut s = Surface::new_surface(Default::default());
        s.diffuse = Color::gray(0.08);
        s.transp = 1.0;
        s.body = Color::gray(0.8);
        let p = pbr(&s);
        let (b, t) = (p.base_color[0], p.transmission.unwrap());
        assert!(((1.0 - t) * b - 0.08).abs() < 1e-12, "{b} {t}");
        assert!((t * b - 0.8).abs() < 1e-12, "{b} {t}");
        assert!(p.approximations.is_empty(), "{:?}", p.approximations);
        // A red diffuse with clear transmission: two hues, said so.
        s.diffuse = Color::new(0.5, 0.0, 0.0);
        s.body = Color::gray(1.0);
        s.transp = 0.5;
        let p = pbr(&s);
        assert!(p
            .approximations
            .iter()
            .any(|n| n.contains("transmission colours differ in hue")));
    }

    #[test]
    fn no_specular_means_no_reflection() {
        let mut s = Surface::new_surface(Default::default());
        s.diffuse = Color::gray(0.5);
        s.specpow = 0.0;
        let p = pbr(&s);
        assert_eq!(p.specular, Some((0.0, [1.0; 3])));
    }
    /// A surface written as PBR and read back.
    fn back(s: &Surface) -> Surface {
        surface_from_pbr(&pbr(s))
    }

    #[test]
    fn reading_back_a_mirror_keeps_its_diffuse_and_mirror_colours() {
        let mut s = Surface::new_surface(Default::default());
        s.diffuse = Color::gray(0.2);
        s.specular = Color::gray(0.8);
        s.reflect = 0.5;
        let b = back(&s);
        assert!((b.diffuse.r - 0.2).abs() < 1e-12, "{b:?}");
        // Kr = reflect · specular = 0.4 either way.
        assert!((b.reflect * b.specular.r - 0.4).abs() < 1e-12, "{b:?}");
        assert_eq!(b.transp, 0.0);
    }

    #[test]
    fn reading_back_plastic_keeps_its_highlight() {
        let s = Surface::default_surface();
        let b = back(&s);
        assert!((b.diffuse.r - 0.6).abs() < 1e-12);
        assert!((b.specpow - s.specpow).abs() < 1e-6, "{}", b.specpow);
        assert!(
            (b.specular.r - s.specular.r).abs() < 1e-9,
            "{:?}",
            b.specular
        );
        assert_eq!(b.reflect, 0.0);
    }

    #[test]
    fn reading_back_glass_keeps_transmission_index_and_mirror() {
        let mut s = Surface::new_surface(Default::default());
        s.transp = 0.9;
        s.index = 1.5;
        s.extinct = 0.8;
        s.specular = Color::gray(0.5);
        s.reflect = 0.4;
        s.body = Color::new(0.9, 1.0, 0.9);
        let b = back(&s);
        // What passes through, transp · body, is the same (glTF splits the
        // base colour between diffuse and transmission: here, no diffuse).
        for (x, y) in [(b.body.r, 0.9 * 0.9), (b.body.g, 0.9 * 1.0)] {
            assert!((b.transp * x - y).abs() < 1e-12, "{b:?}");
        }
        assert!(b.diffuse.r.abs() < 1e-12, "{b:?}");
        assert_eq!(b.index, 1.5);
        assert!((b.extinct - 0.8).abs() < 1e-12);
        assert!((b.reflect * b.specular.r - 0.2).abs() < 1e-12, "{b:?}");
    }
}
