//! From rayshade surfaces (Phong-style: ambient, diffuse, specular,
//! specpow, reflect, transp, index, body, extinct, translu) to glTF's PBR
//! metallic-roughness with KHR_materials_specular, _ior, _transmission and
//! _volume. The table is documented in `docs/materials.md`; keep the two in
//! step.

use crate::scene::{Color, Surface};

/// A PBR material in glTF's terms, before writing.
#[derive(Clone, Debug, PartialEq)]
pub struct Pbr {
    pub base_color: [f64; 4],
    pub metallic: f64,
    pub roughness: f64,
    pub emissive: [f64; 3],
    /// KHR_materials_specular: factor and colour.
    pub specular: Option<(f64, [f64; 3])>,
    /// KHR_materials_ior.
    pub ior: Option<f64>,
    /// KHR_materials_transmission.
    pub transmission: Option<f64>,
    /// KHR_materials_volume: attenuation colour and distance.
    pub volume: Option<([f64; 3], f64)>,
    /// What rayshade has and PBR does not (kept in extras): translucency.
    pub translucency: Option<(f64, [f64; 3], f64)>,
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

/// The Blinn–Phong exponent as a GGX roughness: α = √(2/(n+2)), the usual
/// equivalence of the two lobes' widths, and roughness = √α.
pub fn roughness_from_specpow(specpow: f64) -> f64 {
    if !(specpow.is_finite() && specpow > 0.0) {
        return 1.0;
    }
    (2.0 / (specpow + 2.0)).sqrt().sqrt().clamp(0.0, 1.0)
}

/// Maps a surface. `ambient_light` is the scene's `light … ambient`
/// colour: rayshade adds `ambient ⊙ ambient_light` to every point whatever
/// the lights, which is what an emissive term does.
pub fn pbr(s: &Surface, ambient_light: Color) -> Pbr {
    let diffuse = clamp01(s.diffuse);
    let specular = clamp01(s.specular);
    let reflect = s.reflect.clamp(0.0, 1.0);
    let transp = s.transp.clamp(0.0, 1.0);
    let amb = clamp01(Color::new(
        s.ambient.r * ambient_light.r,
        s.ambient.g * ambient_light.g,
        s.ambient.b * ambient_light.b,
    ));
    // A mirror (reflect · specular) is metal whose colour is the specular
    // colour; blend toward it by the reflectivity.
    let mirror = reflect * max3(specular);
    let mut base = [0.0; 3];
    for i in 0..3 {
        base[i] = diffuse[i] * (1.0 - mirror) + specular[i] * mirror;
    }
    if transp > 0.0 {
        // Transmitted light is filtered by `body`; glTF tints transmission
        // with the base colour.
        let body = clamp01(s.body);
        for i in 0..3 {
            base[i] = base[i] * (1.0 - transp) + body[i] * transp;
        }
    }
    let mut roughness = roughness_from_specpow(s.specpow);
    if reflect > 0.0 || transp > 0.0 {
        // Mirror reflection and refraction are sharp in rayshade.
        roughness *= 1.0 - reflect.max(transp);
    }
    let spec_strength = max3(specular);
    Pbr {
        base_color: [base[0], base[1], base[2], 1.0],
        metallic: mirror,
        roughness,
        emissive: amb,
        specular: (spec_strength > 0.0 || s.specpow > 0.0).then(|| {
            let color = if spec_strength > 0.0 {
                specular.map(|c| c / spec_strength)
            } else {
                [1.0; 3]
            };
            (spec_strength, color)
        }),
        // The index only means something for light that goes through; for
        // opaque surfaces glTF's default 1.5 keeps the highlights the
        // specular extension describes (an index of 1 would remove them).
        ior: (transp > 0.0 && s.index.is_finite() && s.index >= 1.0).then_some(s.index),
        transmission: (transp > 0.0).then_some(transp),
        // rayshade: transmitted light × extinct^distance. glTF: ×
        // colour^(distance / attenuationDistance); with distance 1 the two
        // agree for a grey colour `extinct`.
        volume: (transp > 0.0 && s.extinct > 0.0 && s.extinct < 1.0)
            .then_some(([s.extinct; 3], 1.0)),
        translucency: (s.translucency > 0.0).then_some((
            s.translucency,
            clamp01(s.translu_color),
            s.translu_exponent,
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_surface_is_plastic() {
        let p = pbr(&Surface::default_surface(), Color::gray(1.0));
        assert_eq!(p.base_color, [0.6, 0.6, 0.6, 1.0]);
        assert_eq!(p.metallic, 0.0);
        assert_eq!(p.emissive, [0.1, 0.1, 0.1]);
        assert!(p.ior.is_none() && p.transmission.is_none());
        let r = p.roughness;
        assert!(r > 0.5 && r < 0.7, "{r}");
    }

    #[test]
    fn glass_transmits() {
        let mut s = Surface::new_surface(Default::default());
        s.transp = 0.9;
        s.index = 1.5;
        s.extinct = 0.8;
        s.specular = Color::gray(0.5);
        let p = pbr(&s, Color::gray(1.0));
        assert_eq!(p.transmission, Some(0.9));
        assert_eq!(p.ior, Some(1.5));
        assert_eq!(p.volume, Some(([0.8; 3], 1.0)));
    }
}
