//! Tests of the lowering, end to end through the parser on small inline
//! scenes, plus the corpus.

use std::sync::Arc;

use super::*;
use crate::diagnostic::Diagnostic;
use crate::scene::{NodeKind, Scene};

struct Out {
    unit: Arc<SourceUnit>,
    scene: Scene,
    diags: Vec<Diagnostic>,
}

fn lower_with(text: &str, options: &LowerOptions) -> Out {
    let unit = Arc::new(SourceUnit::from_text("t.ray", text));
    let mut diags = Diagnostics::new();
    let scene = lower_unit(unit.clone(), LexOptions::default(), options, &mut diags);
    Out {
        unit,
        scene,
        diags: diags.into_vec(),
    }
}

fn lower(text: &str) -> Out {
    lower_with(text, &LowerOptions::default())
}

impl Out {
    /// `CODE@line:col` of every diagnostic, in order.
    fn found(&self) -> Vec<String> {
        self.diags
            .iter()
            .map(|d| match d.primary() {
                Some(s) => {
                    let p = self.unit.map.position(s);
                    format!("{}@{}:{}", d.code.code, p.line, p.column)
                }
                None => d.code.code.to_string(),
            })
            .collect()
    }

    fn codes(&self) -> Vec<&'static str> {
        self.diags.iter().map(|d| d.code.code).collect()
    }

    fn errors(&self) -> Vec<String> {
        self.diags
            .iter()
            .filter(|d| d.severity == Severity::Error)
            .map(|d| format!("{}: {}", d.code.code, d.message))
            .collect()
    }

    fn first(&self, code: &str) -> &Diagnostic {
        self.diags
            .iter()
            .find(|d| d.code.code == code)
            .unwrap_or_else(|| panic!("no {code} in {:?}", self.found()))
    }

    fn world_kinds(&self) -> Vec<&'static str> {
        self.scene
            .world
            .iter()
            .map(|&id| self.scene.node(id).kind.name())
            .collect()
    }
}

const SPHERE: &str = "sphere 1 0 0 0\n";

#[test]
fn smoke() {
    let o = lower(SPHERE);
    assert!(o.diags.is_empty(), "{:?}", o.found());
    assert_eq!(o.world_kinds(), vec!["sphere"]);
    match o.scene.node(o.scene.world[0]).kind {
        NodeKind::Sphere { radius, center } => {
            assert_eq!(radius, 1.0);
            assert_eq!(center, glam::DVec3::ZERO);
        }
        _ => panic!(),
    }
}

// ---------------------------------------------------------------- expressions

fn printed(text: &str) -> Vec<f64> {
    let o = lower(&format!("{text}\n{SPHERE}"));
    assert!(o.errors().is_empty(), "{:?}", o.errors());
    o.scene.prints.iter().map(|p| p.value).collect()
}

#[test]
#[allow(clippy::approx_constant)] // the reference's truncated constants
fn arithmetic_follows_the_reference() {
    assert_eq!(
        printed("print (-2^2) print (2^3^2) print (-2*3^2) print (2^-1) print (8/2/2) print (7.5 % 2) print (-7 % 3) print (1 - 2 - 3) print (+3)"),
        vec![-4.0, 512.0, -18.0, 0.5, 2.0, 1.0, -1.0, -4.0, 3.0]
    );
    assert_eq!(
        printed("print (pi) print (dtor) print (rtod)"),
        vec![3.141592, 0.017453, 57.29578]
    );
    assert_eq!(
        printed("print (hypot(3, 4)) print (sqrt(16)) print (cos(0))"),
        vec![5.0, 4.0, 1.0]
    );
    assert_eq!(printed("print 3 print -3 print - 3"), vec![3.0, -3.0, -3.0]);
}

#[test]
fn print_reports_like_c() {
    let o = lower(&format!("print (1/3)\n{SPHERE}"));
    assert_eq!(o.found(), vec!["RS033@1:7"]);
    assert_eq!(o.diags[0].message, "print: 0.333333");
    assert_eq!(o.diags[0].severity, Severity::Info);
}

#[test]
fn invalid_values() {
    let o = lower(&format!(
        "print (1/0)\nprint (5 % 0)\nprint (sqrt(-1))\nprint ((0-1)^0.5)\n{SPHERE}"
    ));
    assert_eq!(
        o.found(),
        vec!["RS032@1:8", "RS032@2:8", "RS032@3:8", "RS032@4:8"]
    );
    assert!(o.diags[1].message.contains("remainder by zero"));
    assert!(o.scene.prints.is_empty());
}

#[test]
fn undefined_names_suggest() {
    let o = lower(&format!(
        "define radius 2\nprint (radiu)\nprint (rotd)\nprint (zzz)\nprint (sine(1))\n{SPHERE}"
    ));
    assert_eq!(
        o.found(),
        vec!["RS022@2:8", "RS022@3:8", "RS022@4:8", "RS022@5:8"]
    );
    assert_eq!(o.diags[0].help.as_deref(), Some("did you mean `radius`?"));
    assert_eq!(o.diags[1].help.as_deref(), Some("did you mean `rtod`?"));
    assert_eq!(o.diags[3].help.as_deref(), Some("did you mean `sin`?"));
}

#[test]
fn redefinition_is_an_error() {
    let o = lower(&format!(
        "define x 1\ndefine x 2\ndefine pi 3\nprint (x)\n{SPHERE}"
    ));
    assert_eq!(o.codes(), vec!["RS023", "RS023", "RS033"]);
    assert_eq!(o.found()[0], "RS023@2:8");
    let note = &o.first("RS023").notes[0];
    assert_eq!(note.message, "first defined here");
    let at = note.span.map(|s| o.unit.map.position(s));
    assert_eq!(at.map(|p| (p.line, p.column)), Some((1, 8)));
    assert_eq!(o.scene.prints[0].value, 1.0, "the first definition stays");
}

#[test]
fn time_only_in_transforms_and_defines() {
    let o = lower("define t (time * 2)\nsphere (t) 0 0 0\nsphere 1 0 0 0 translate (t) 0 (frame)\nprint (frame)\n");
    assert_eq!(o.found(), vec!["RS025@2:8", "RS025@4:7"]);
    // The second label points at where the time dependence comes from.
    // The second label points at where the time dependence comes from.
    assert_eq!(
        o.first("RS025").labels[1].message.as_deref(),
        Some("`t` varies with time")
    );
    let node = o.scene.node(o.scene.world[0]);
    assert!(node.transforms[0].is_animated());
    let crate::scene::TransformOp::Translate { by } = node.transforms[0].op else {
        panic!()
    };
    assert_eq!(
        o.scene.exprs.vec3(by, 1.5, 7.0),
        glam::DVec3::new(3.0, 0.0, 7.0)
    );
    let o = lower("sphere (linear(0, 1, 1, 2) + 1) 0 0 0\n");
    assert_eq!(o.found(), vec!["RS025@1:8"]);
    assert_eq!(o.first("RS025").labels.len(), 2);
}

#[test]
fn constant_defines_fold() {
    let o = lower(&format!(
        "define a (2 * 3)\ndefine b (a + 1)\ndefine c (time + a * 2)\n{SPHERE}"
    ));
    assert!(o.diags.is_empty(), "{:?}", o.found());
    let v: Vec<_> = o
        .scene
        .variables
        .iter()
        .map(|v| (v.name.to_string(), v.value.constant()))
        .collect();
    assert_eq!(v[0], ("a".into(), Some(6.0)));
    assert_eq!(v[1], ("b".into(), Some(7.0)));
    assert_eq!(v[2].1, None);
    let crate::scene::ANum::Anim(id) = o.scene.variables[2].value else {
        panic!()
    };
    assert_eq!(o.scene.exprs.eval(id, 1.0, 0.0), 13.0);
    // time + Const(12): the product was folded.
    assert_eq!(o.scene.exprs.nodes.len(), 3);
}

#[test]
fn wrong_kinds_and_arity() {
    let o = lower(&format!("define r 1\nprint (sin)\nprint (r(2))\nprint (pi(1))\nprint (hypot(1))\nprint (sin(0, 5))\n{SPHERE}"));
    assert_eq!(
        o.found(),
        vec![
            "RS026@2:8",
            "RS026@3:8",
            "RS026@4:8",
            "RS027@5:8",
            "RS027@6:15",
            "RS033@6:7"
        ]
    );
    let w = &o.diags[4];
    assert_eq!(w.severity, Severity::Warning);
    assert_eq!(o.scene.prints[0].value, 0.0);
}

#[test]
fn integers_truncate() {
    let o = lower(&format!(
        "sample 2.5\nsample -0\nscreen 320.9 200\n{SPHERE}"
    ));
    assert_eq!(o.found(), vec!["RS034@1:8", "RS047@2:8", "RS034@3:8"]);
    assert_eq!(o.scene.options.samples.value, 2);
    assert_eq!(o.scene.options.screen.value.x, 320);
    let o = lower(&format!("atmosphere 1.33\n{SPHERE}"));
    assert_eq!(o.found(), vec!["RS034@1:12"]);
    assert!(o.diags[0].help.as_deref().unwrap_or("").contains("integer"));
    assert!(o.diags[0].labels[0]
        .message
        .as_deref()
        .unwrap_or("")
        .contains("reads 1"));
    assert_eq!(o.scene.atmosphere.value.index, 1.0);
    assert_eq!(o.scene.atmosphere.value.written_index, Some(1.33));
}

#[test]
fn syntax_errors_do_not_cascade() {
    // The broken items are reported by the parser only.
    let o = lower("define r (1 + )\nsphere (r) 0 0 0\nsurface s diffuse 1 1\nsphere s 1 0 0 0\nname o sphere 1 0 0\nobject o\n");
    assert!(
        o.codes()
            .iter()
            .all(|c| !matches!(*c, "RS020" | "RS021" | "RS022" | "RS030")),
        "{:?}",
        o.found()
    );
    assert!(!o.diags.is_empty());
}

#[test]
fn coin_is_animated() {
    let text = std::fs::read_to_string("../shared/corpus/rayshade4-examples/coin.ray").unwrap();
    let o = lower(&text);
    assert!(o.diags.is_empty(), "{:?}", o.found());
    let inst = o.scene.node(o.scene.world[1]);
    assert!(matches!(inst.kind, NodeKind::Instance { .. }));
    assert_eq!(inst.transforms.len(), 2);
    assert!(inst.transforms.iter().all(|t| t.is_animated()));
    let crate::scene::TransformOp::Rotate { axis, degrees } = inst.transforms[0].op else {
        panic!()
    };
    assert_eq!(axis.constant(), Some(glam::DVec3::new(1.0, -1.0, 0.0)));
    // spin = linear(0, 0, 30, 1440)
    assert_eq!(o.scene.exprs.value(degrees, 15.0, 0.0), 720.0);
    let crate::scene::TransformOp::Translate { by } = inst.transforms[1].op else {
        panic!()
    };
    // ground = linear(0, 2, 30, -2); height = 7 (1 - shift²/225) with shift = t - 15
    let at15 = o.scene.exprs.vec3(by, 15.0, 0.0);
    assert_eq!(at15, glam::DVec3::new(0.0, 0.0, 7.0));
    assert_eq!(o.scene.animation.frames.value, 32);
    assert_eq!(o.scene.animation.starttime.value, -1.0);
    assert_eq!(o.scene.camera.look.value, glam::DVec3::new(0.0, 0.0, 3.5));
}

#[test]
fn mtv_power_and_unary_minus() {
    let text = std::fs::read_to_string("../shared/corpus/rayshade4-examples/mtv.ray").unwrap();
    let o = lower(&text);
    assert!(o.errors().is_empty(), "{:?}", o.errors());
    let want = -(4.5f64.powf(0.5));
    assert!((want + 2.1213203435596424).abs() < 1e-15);
    let found = o.scene.nodes.iter().any(|n| matches!(n.kind, NodeKind::Box { corner1, .. } if corner1.x == want && corner1.z == want));
    assert!(found);
}

// ---------------------------------------------------------------- surfaces

use crate::scene::{Binding, SurfaceId, SurfaceOrigin};

#[test]
fn surface_specs() {
    let o = lower(
        "surface red diffuse 1 0 0\n\
         sphere red 1 0 0 0\n\
         sphere red specular 1 1 1 noshadow 1 0 0 0\n\
         sphere diffuse 0 1 0 noshadow 1 0 0 0\n\
         sphere cursurf 1 0 0 0\n\
         surface black\n\
         surface copy red\n",
    );
    assert!(o.diags.is_empty(), "{:?}", o.found());
    let s = &o.scene;
    let red = SurfaceId(1);
    assert_eq!(s.surface(red).name.as_deref(), Some("red"));
    assert_eq!(s.node(s.world[0]).surface, Binding::Explicit(red));
    let Binding::Explicit(modified) = s.node(s.world[1]).surface else {
        panic!()
    };
    assert_eq!(s.surface(modified).origin, SurfaceOrigin::CopyOf(red));
    assert_eq!(s.surface(modified).diffuse.r, 1.0);
    assert_eq!(s.surface(modified).specular.g, 1.0);
    assert_eq!(s.surface(modified).name, None);
    let Binding::Explicit(new) = s.node(s.world[2]).surface else {
        panic!()
    };
    let new = s.surface(new);
    assert_eq!(
        (
            new.origin,
            new.specpow,
            new.translu_exponent,
            new.ambient.r,
            new.body.r
        ),
        (SurfaceOrigin::New, 15.0, 15.0, 0.0, 1.0)
    );
    assert_eq!(
        s.node(s.world[3]).surface,
        Binding::Explicit(SurfaceId::DEFAULT)
    );
    let black = s
        .surfaces
        .iter()
        .find(|x| x.name.as_deref() == Some("black"))
        .unwrap();
    assert_eq!(
        (black.origin, black.diffuse.r, black.specpow),
        (SurfaceOrigin::New, 0.0, 15.0)
    );
    let copy = s
        .surfaces
        .iter()
        .find(|x| x.name.as_deref() == Some("copy"))
        .unwrap();
    assert_eq!(
        (copy.origin, copy.diffuse.r),
        (SurfaceOrigin::CopyOf(red), 1.0)
    );
    // Shared use adds no surface: default, red, modified copy, new, black, copy.
    assert_eq!(s.surfaces.len(), 6);
}

#[test]
fn default_surface_is_the_references() {
    let d = &lower(SPHERE).scene.surfaces[0];
    assert_eq!(
        (
            d.ambient.r,
            d.diffuse.r,
            d.specular.r,
            d.specpow,
            d.translu_exponent
        ),
        (0.1, 0.6, 0.5, 12.0, 12.0)
    );
    assert_eq!(
        (d.body.r, d.extinct, d.index, d.reflect, d.transp),
        (1.0, 1.0, 1.0, 0.0, 0.0)
    );
}

#[test]
fn surface_components() {
    let o = lower("sphere ambient .1 .2 .3 specpow 7 reflective .5 transparent .25 body 1 0 1 index 1.3 extinct .9 translucency .4 1 1 0 3 noshadow 1 0 0 0\n");
    assert!(o.diags.is_empty(), "{:?}", o.found());
    let Binding::Explicit(id) = o.scene.node(o.scene.world[0]).surface else {
        panic!()
    };
    let s = o.scene.surface(id);
    assert_eq!(
        (
            s.ambient.b,
            s.specpow,
            s.reflect,
            s.transp,
            s.body.g,
            s.index,
            s.extinct
        ),
        (0.3, 7.0, 0.5, 0.25, 0.0, 1.3, 0.9)
    );
    assert_eq!(
        (
            s.translucency,
            s.translu_color.b,
            s.translu_exponent,
            s.noshadow
        ),
        (0.4, 0.0, 3.0, true)
    );
}

#[test]
fn surface_redefinition_warns() {
    let o = lower(
        "surface a diffuse 1 0 0
surface a diffuse 0 1 0
surface a
sphere a 1 0 0 0
",
    );
    assert_eq!(o.found(), vec!["RS024@2:9", "RS024@3:9"]);
    let note = &o.diags[1].notes[0];
    assert_eq!(note.message, "first defined here");
    assert_eq!(note.span.map(|s| o.unit.map.position(s).line), Some(1));
    // The newest definition wins.
    let Binding::Explicit(id) = o.scene.node(o.scene.world[0]).surface else {
        panic!()
    };
    assert_eq!(o.scene.surface(id).span, Span::new(48, 57));
}

#[test]
fn transparent_surface_needs_an_index() {
    let o = lower(&format!(
        "surface g transp 0.5 index 0\nsurface h transp 0 index 0\n{SPHERE}"
    ));
    assert_eq!(o.found(), vec!["RS049@1:22"]);
}

#[test]
fn undefined_surfaces() {
    let o = lower("surface white diffuse 1 1 1\ndefine r 2\nsphere whit 1 0 0 0\nsphere r 1 0 0 0\nsphere nothing 1 0 0 0\n");
    assert_eq!(o.found(), vec!["RS020@3:8", "RS020@4:8", "RS020@5:8"]);
    assert_eq!(o.diags[0].help.as_deref(), Some("did you mean `white`?"));
    assert!(o.diags[1]
        .help
        .as_deref()
        .unwrap_or("")
        .contains("variables must be written in parentheses: `(r)`"));
    // The objects are still built, without a surface.
    assert_eq!(o.world_kinds().len(), 3);
    assert_eq!(o.scene.node(o.scene.world[0]).surface, Binding::None);
}

#[test]
fn surfaces_defined_in_aggregates_are_global() {
    let o = lower("list surface inner diffuse 1 0 0 sphere 1 0 0 0 end\nsphere inner 1 0 0 0\n");
    assert!(o.diags.is_empty(), "{:?}", o.found());
}

// ---------------------------------------------------------------- binding

#[test]
fn applysurf_binding() {
    let o = lower(
        "surface red diffuse 1 0 0\n\
         surface blue diffuse 0 0 1\n\
         applysurf red\n\
         sphere 1 0 0 0\n\
         heightfield hf.dat\n\
         list sphere 1 0 0 0 applysurf blue sphere 1 0 0 0 end\n\
         sphere cursurf 1 0 0 0\n\
         name foo sphere 1 0 0 0\n\
         object blue foo\n\
         object foo\n",
    );
    let s = &o.scene;
    let (red, blue) = (SurfaceId(1), SurfaceId(2));
    let b: Vec<Binding> = s.world.iter().map(|&id| s.node(id).surface).collect();
    assert_eq!(
        b,
        vec![
            Binding::Applied(red),
            Binding::None,
            Binding::Applied(red),
            Binding::Explicit(red),
            Binding::Explicit(blue),
            Binding::Applied(red),
        ]
    );
    let list = s.node(s.world[2]).kind.as_aggregate().unwrap();
    assert_eq!(
        s.node(list.children[0]).surface,
        Binding::None,
        "entering an aggregate starts with none"
    );
    assert_eq!(s.node(list.children[1]).surface, Binding::Applied(blue));
    // The named sphere holds red itself.
    assert_eq!(s.node(s.objects[0].root).surface, Binding::Applied(red));
    assert_eq!(o.codes(), vec!["RS060"]);
}

#[test]
fn aggregate_binding_is_taken_at_end() {
    let o = lower("surface red diffuse 1 0 0\nlist sphere 1 0 0 0 end\napplysurf red\nlist sphere 1 0 0 0 end\n");
    let s = &o.scene;
    assert_eq!(s.node(s.world[0]).surface, Binding::None);
    assert_eq!(s.node(s.world[1]).surface, Binding::Applied(SurfaceId(1)));
}

// ---------------------------------------------------------------- objects

#[test]
fn cone_with_equal_radii_is_a_cylinder() {
    let o = lower("cone 1 0 0 0 1.000001 0 0 1\ncone 1 0 0 0 0.5 0 0 1\n");
    assert!(o.diags.is_empty(), "{:?}", o.found());
    assert_eq!(o.world_kinds(), vec!["cylinder", "cone"]);
    let NodeKind::Cylinder { radius, .. } = o.scene.node(o.scene.world[0]).kind else {
        panic!()
    };
    assert_eq!(radius, 1.0);
}

#[test]
fn degenerate_primitives_are_dropped() {
    let o = lower(
        "sphere 0.000001 0 0 0\n\
         sphere -1 0 0 0\n\
         box 0 0 0 1 0.000001 1\n\
         torus 1 0 0 0 0 0 0 1\n\
         torus 1 .5 0 0 0 0 0 0\n\
         blob 1 1 1 0 0 0 0 1 1 1 1\n\
         cylinder 0 0 0 0 0 0 1\n\
         cylinder 1 0 0 0 0 0 0\n\
         cone 1 0 0 0 2 0 0 0\n\
         cone 0 0 0 0 0 0 0 1\n\
         disc 0 0 0 0 0 0 1\n\
         disc 1 0 0 0 0 0 0\n\
         plane 0 0 0 0 0 0\n\
         poly 0 0 0 1 1 1 2 2 2\n\
         triangle 0 0 0 0 0 1 1 0 0 0 0 1 1 1 0 0 0 0\n\
         sphere 1 0 0 0\n",
    );
    let want: Vec<String> = (1..=15).map(|l| format!("RS040@{l}:1")).collect();
    assert_eq!(o.found(), want);
    assert_eq!(o.scene.dropped.len(), 15);
    assert_eq!(o.world_kinds(), vec!["sphere"]);
    assert_eq!(o.scene.dropped[5].kind, "blob");
    assert!(
        o.scene.dropped[9].reason.contains("cylinder"),
        "{}",
        o.scene.dropped[9].reason
    );
    assert!(o.scene.nodes.len() == 1);
}

#[test]
fn triangle_advisories() {
    let o = lower(
        "triangle 0 0 0 1 1 1 2 2 2\n\
         triangle 0 0 0 0 0 -1 1 0 0 0 0 -1 0 1 0 0 0 -1\n\
         triangleuv 0 0 0 0 0 1 0 0 1 0 0 0 0 1 1 0 0 1 0 0 0 1 0 1\n\
         triangle 0 0 0 1 0 0 0 1 0\n",
    );
    assert_eq!(o.found(), vec!["RS041@1:1", "RS042@2:16"]);
    assert_eq!(o.diags[0].severity, Severity::Info);
    assert_eq!(o.world_kinds(), vec!["triangle", "triangleuv", "triangle"]);
    let NodeKind::Triangle(t) = &o.scene.node(o.scene.world[1]).kind else {
        panic!()
    };
    assert!(t.has_normals() && t.has_uvs());
    assert_eq!(o.scene.dropped.len(), 1);
}

#[test]
fn aggregates_and_csg() {
    let o = lower(
        "list end\n\
         list sphere 0 0 0 0 end\n\
         union sphere 1 0 0 0 sphere 1 1 0 0 sphere 1 2 0 0 end\n\
         difference sphere 1 0 0 0 end\n\
         intersect sphere 1 0 0 0 disc 1 0 0 0 0 0 1 end\n\
         grid 0 2 2 sphere 1 0 0 0 end\n\
         grid 2 2 2 sphere 1 0 0 0 end\n",
    );
    assert_eq!(
        o.found(),
        vec![
            "RS029@1:1",
            "RS040@2:6",
            "RS029@2:1",
            "RS028@3:1",
            "RS028@4:1",
            "RS043@5:26",
            "RS047@6:6"
        ]
    );
    let csg3 = o.first("RS028");
    assert_eq!(csg3.labels.len(), 2, "the third operand is labelled");
    assert!(o.diags[2].labels[0]
        .message
        .as_deref()
        .unwrap_or("")
        .contains("dropped"));
    // Failed aggregates are not in the graph, and their nodes are discarded.
    assert_eq!(o.world_kinds(), vec!["intersect", "grid", "grid"]);
    let s = &o.scene;
    let mut reachable = 0;
    s.walk(|_, _, _| reachable += 1);
    assert_eq!(reachable, s.nodes.len());
    let grid = s.node(s.world[1]).kind.as_aggregate().unwrap();
    assert_eq!(
        grid.kind,
        crate::scene::AggregateKind::Grid {
            nx: 1,
            ny: 2,
            nz: 2
        }
    );
}

#[test]
fn csg_with_instances_of_open_objects() {
    let o = lower("name c cylinder 1 0 0 0 0 0 1\nname l list disc 1 0 0 0 0 0 1 end\nunion object c object l end\n");
    assert_eq!(o.found(), vec!["RS043@3:7"]);
}

#[test]
fn named_objects() {
    let o = lower(
        "name a sphere 1 0 0 0\n\
         name a box 0 0 0 1 1 1\n\
         object a translate 1 0 0\n\
         object b\n\
         object aa\n\
         name d sphere 0 0 0 0\n\
         object d\n\
         name g list sphere 1 0 0 0 end scale 2 2 2\n\
         object g\n",
    );
    assert_eq!(
        o.found(),
        vec!["RS021@4:8", "RS021@5:8", "RS040@6:8", "RS040@7:8"]
    );
    assert_eq!(o.diags[1].help.as_deref(), Some("did you mean `a`?"));
    let s = &o.scene;
    assert_eq!(s.objects.len(), 3);
    let NodeKind::Instance { object } = s.node(s.world[0]).kind else {
        panic!()
    };
    assert_eq!(
        s.node(s.object(object).root).kind.name(),
        "box",
        "later refs get the new definition"
    );
    assert_eq!(s.node(s.world[0]).transforms.len(), 1);
    let g = s.object(crate::scene::ObjectId(2));
    assert_eq!(&*g.name, "g");
    assert_eq!(s.node(g.root).transforms.len(), 1);
    assert_eq!(o.world_kinds(), vec!["object", "object"]);
    assert_eq!(s.dropped.len(), 2);
}

#[test]
fn nothing_to_render() {
    let o = lower("");
    assert_eq!(o.codes(), vec!["RS030"]);
    let o = lower("name cup sphere 1 0 0 0\n");
    assert_eq!(o.found(), vec!["RS030@1:6"]);
    assert!(o.diags[0]
        .help
        .as_deref()
        .unwrap_or("")
        .contains(".def.ray"));
    let o = lower("sphere 0 0 0 0\n");
    assert_eq!(o.codes(), vec!["RS040", "RS030"]);
}

fn nested(depth: usize) -> String {
    format!(
        "{}sphere 1 0 0 0\n{}",
        "list ".repeat(depth),
        "end ".repeat(depth)
    )
}

#[test]
fn nesting_limit() {
    // World + 30 lists + the sphere = 32 nodes on the path: fine.
    assert!(lower(&nested(30)).diags.is_empty());
    let o = lower(&nested(31));
    assert_eq!(o.found(), vec!["RS031@1:1"]);
    let o = lower(&nested(40));
    assert_eq!(
        o.found(),
        vec!["RS031@1:46"],
        "one report per chain, at the innermost crossing (the 10th list)"
    );
    // Instances count too.
    let o = lower(&format!(
        "name deep {}\nlist object deep end\n",
        nested(30).trim_end()
    ));
    assert_eq!(o.found(), vec!["RS031@3:6"]);
}

#[test]
fn deep_nesting_does_not_recurse() {
    let o = lower(&nested(20_000));
    assert_eq!(o.codes(), vec!["RS031"]);
    assert_eq!(o.scene.nodes.len(), 20_001);
    let mut deepest = 0;
    o.scene.walk(|_, _, d| deepest = deepest.max(d));
    assert_eq!(deepest, 20_000);
}

// ---------------------------------------------------------------- transforms

#[test]
fn transform_checks() {
    let o = lower(
        "sphere 1 0 0 0 scale 1 0 1\n\
         sphere 1 0 0 0 transform 1 0 0 1 0 0 0 0 1\n\
         sphere 1 0 0 0 rotate 0 0 0 45\n\
         sphere 1 0 0 0 scale (time) 0.000001 1\n\
         sphere 1 0 0 0 rotate 0 0 1 90 translate 1 2 3 transform 0 1 0 -1 0 0 0 0 1 1 1 1\n\
         eyep 0 -10 0 rotate 0 0 1 30 translate 1 1 1\n",
    );
    assert_eq!(
        o.found(),
        vec![
            "RS044@1:24",
            "RS045@2:16",
            "RS046@3:23",
            "RS044@4:29",
            "RS052@6:14"
        ]
    );
    let s = &o.scene;
    let t = &s.node(s.world[4]).transforms;
    assert_eq!(t.len(), 3);
    let x = crate::scene::transform::Xform::compose(t, &s.exprs, 0.0, 0.0).unwrap();
    // rotate +x to +y, translate, then the matrix maps y to -x.
    let p = x.fwd.point(glam::DVec3::X);
    assert!(
        (p - glam::DVec3::new(-2.0, 2.0, 4.0)).length() < 1e-12,
        "{p}"
    );
    assert_eq!(s.camera.eyep_transforms.len(), 2);
    assert_eq!(s.camera.eye.value, glam::DVec3::new(0.0, -10.0, 0.0));
}

#[test]
fn texture_lowering() {
    let o = lower(
        "surface red diffuse 1 0 0\n\
         sphere 1 0 0 0 scale 2 2 2 texture checker red translate 1 0 0 texture bump 0.5 texture fbm 0 1 .5 2 6.5 0 texture wood\n\
         plane 0 0 0 0 0 1 texture stripe red 0.1 0.5 map cylindrical 0 0 0 0 0 1 0 0 1\n",
    );
    assert_eq!(o.found(), vec!["RS034@2:102", "RS054@3:46"]);
    let n = o.scene.node(o.scene.world[0]);
    assert_eq!(n.transforms.len(), 1);
    let names: Vec<_> = n.textures.iter().map(|t| t.kind.name()).collect();
    assert_eq!(names, vec!["checker", "bump", "fbm", "wood"]);
    assert_eq!(n.textures[0].transforms.len(), 1);
    let crate::scene::TextureKind::Fbm { octaves, .. } = n.textures[2].kind else {
        panic!()
    };
    assert_eq!(octaves, 6);
}

// ---------------------------------------------------------------- options

#[test]
fn viewing_defaults_and_settings() {
    let o = lower(SPHERE);
    let c = &o.scene.camera;
    assert_eq!(c.eye.value, glam::DVec3::new(0.0, -10.0, 0.0));
    assert_eq!((c.fov.value.horizontal, c.fov.value.vertical), (45.0, None));
    let op = &o.scene.options;
    assert_eq!(
        (op.samples.value, op.jitter.value, op.maxdepth.value),
        (3, true, 5)
    );
    assert_eq!(op.contrast.value, crate::scene::Color::new(0.2, 0.15, 0.3));
    assert_eq!(op.cutoff.value, crate::scene::Color::gray(0.002));
    assert_eq!((op.report.value.frequency, op.screen.value.x), (10, 512));
    let o = lower(&format!(
        "fov 30\nfov 40 -1\nfocaldist -1\nfocaldist 3\naperture .1\neyesep .2\nsample 4\nsample 2 nojitter\n\
         filter gauss\nmaxdepth -3\nshadowtransp\nshadowtransp\ncutoff 0.1\ncontrast 1 2 3\nbackground 0 0 1\n\
         crop 0 .5 0 .5\nframes 10\nstarttime 2\nshutter .5\nframelength 2\n{SPHERE}"
    ));
    assert!(o.diags.is_empty(), "{:?}", o.found());
    let c = &o.scene.camera;
    assert_eq!((c.fov.value.horizontal, c.fov.value.vertical), (40.0, None));
    assert_eq!(c.fov.overridden.len(), 1);
    assert_eq!(
        (c.focaldist.value, c.aperture.value, c.eyesep.value),
        (Some(3.0), 0.1, Some(0.2))
    );
    let op = &o.scene.options;
    assert_eq!((op.samples.value, op.jitter.value), (2, false));
    assert_eq!(op.filter.value.effective_width(), 1.8);
    assert_eq!(op.maxdepth.value, 0);
    assert!(op.shadow_transparency(), "two toggles");
    assert_eq!(op.cutoff.value, crate::scene::Color::gray(0.1));
    let a = &o.scene.animation;
    assert_eq!(
        (
            a.frames.value,
            a.starttime.value,
            a.shutter.value,
            a.framelength.value
        ),
        (10, 2.0, 0.5, 2.0)
    );
    let o = lower(&format!("sample 3\n{SPHERE}"));
    assert!(!o.scene.options.jitter.is_set(), "jitter only when written");
}

#[test]
fn first_wins_options() {
    let o = lower(&format!(
        "window 0 9 0 9\nwindow 1 2 1 2\noutfile a.png\noutfile b.png\nreport verbose 5 log1\nreport quiet log2\nscreen 10 10\n{SPHERE}"
    ));
    assert_eq!(o.found(), vec!["RS056@2:1", "RS053@4:1", "RS056@6:14"]);
    let op = &o.scene.options;
    assert_eq!(op.window.value, Some([0, 9, 0, 9]));
    assert_eq!(
        op.outfile.value.as_ref().map(|f| &*f.written),
        Some("a.png")
    );
    let r = &op.report.value;
    assert_eq!((r.verbose, r.quiet, r.frequency), (true, true, 5));
    assert_eq!(r.file.as_ref().map(|f| &*f.written), Some("log1"));
}

#[test]
fn option_values_the_reference_rejects() {
    let o = lower(&format!(
        "sample 9\nsample 0\nwindow 0 600 0 10\nreport 0\n{SPHERE}"
    ));
    assert_eq!(
        o.found(),
        vec!["RS047@1:8", "RS047@2:8", "RS047@3:1", "RS047@4:8"]
    );
    assert!(o.diags[0].help.as_deref().unwrap_or("").contains("1 to 8"));
}

#[test]
fn camera_checks() {
    let o = lower(&format!("eyep 1 2 3\nlookp 1 2 3\n{SPHERE}"));
    assert_eq!(o.found(), vec!["RS051@2:1"]);
    let o = lower(&format!("eyep 0 0 10\n{SPHERE}"));
    assert_eq!(o.found(), vec!["RS050@1:1"]);
    let o = lower(&format!("eyep 0 0 10\nup 0 0 -2\n{SPHERE}"));
    assert_eq!(o.found(), vec!["RS050@2:1"]);
    let o = lower(&format!("eyep 0 0 10\nup 0 1 0\n{SPHERE}"));
    assert!(o.diags.is_empty());
}

#[test]
fn lights() {
    let o = lower(&format!(
        "light 0.5 ambient\nlight .2 .3 .4 ambient\nlight 1 point 0 0 5\nlight 1 0 0 directional 1 1 1 noshadow\n\
         light 1 directional 0 0 0\nlight 1 spot 0 0 5 0 0 0 2 10 5\nlight 1 spot 0 0 5 0 0 0 2\n\
         light 1 area 0 0 0 1 0 0 0 0 1 0 2\nlight 1 extended 0.5 0 0 10\nlight 1 spot 1 1 1 1 1 1 1\n{SPHERE}"
    ));
    assert_eq!(
        o.found(),
        vec!["RS048@5:21", "RS048@6:28", "RS048@8:26", "RS048@10:20"]
    );
    let s = &o.scene;
    assert_eq!(s.ambient.value, crate::scene::Color::new(0.2, 0.3, 0.4));
    let kinds: Vec<_> = s.lights.iter().map(|l| l.kind.name()).collect();
    assert_eq!(kinds, vec!["point", "directional", "spot", "extended"]);
    assert!(s.lights[1].noshadow);
    assert_eq!(s.lights[1].color, crate::scene::Color::new(1.0, 0.0, 0.0));
    let crate::scene::LightKind::Spot { angles, .. } = s.lights[2].kind else {
        panic!()
    };
    assert_eq!(angles, None);
}

#[test]
fn atmosphere() {
    let o = lower(&format!("atmosphere fog 1 1 1 2 2 2\natmosphere 2 mist 1 1 1 1 1 1 0 1 fog 0 0 0 1 1 1\natmosphere fogdeck 1 2 1 1 1 3 4.5 1 1 1 1 1 1\natmosphere 0\n{SPHERE}"));
    assert_eq!(o.found(), vec!["RS034@3:32", "RS055@4:12"]);
    let a = &o.scene.atmosphere.value;
    assert_eq!(a.index, 2.0, "kept when no index is written");
    assert_eq!(a.effects.len(), 1, "effects replace earlier ones");
    let crate::scene::EffectKind::Fogdeck { octaves, .. } = a.effects[0].kind else {
        panic!()
    };
    assert_eq!(octaves, 4);
}

// ---------------------------------------------------------------- data files

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rayshade-lower-{}-{name}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    dir
}

#[test]
fn data_files() {
    let dir = temp_dir("data");
    let mut hf = 2i32.to_le_bytes().to_vec();
    hf.extend_from_slice(&[0; 16]);
    std::fs::write(dir.join("good.hf"), &hf).unwrap();
    std::fs::write(dir.join("bad.hf"), &hf[..10]).unwrap();
    std::fs::write(dir.join("good.map"), "0 0 0\n255 128 0\n").unwrap();
    std::fs::write(dir.join("bad.map"), "0 0 0\n1 2\n").unwrap();
    std::fs::write(dir.join("pic.mtv"), b"1 1\nabc").unwrap();
    let options = LowerOptions {
        scene_dir: Some(dir.clone()),
        ..Default::default()
    };
    let o = lower_with(
        "heightfield good.hf\nheightfield bad.hf\nheightfield missing.hf\n\
         sphere 1 0 0 0 texture marble good.map texture fbm 0 1 .5 2 6 0 bad.map texture mount missing.map 1 1\n\
         sphere 1 0 0 0 texture image pic.mtv component reflect\n",
        &options,
    );
    assert_eq!(
        o.found(),
        vec![
            "RS061@2:13",
            "RS060@3:13",
            "RS061@4:65",
            "RS060@4:87",
            "RS061@5:48"
        ]
    );
    assert!(o.diags.iter().all(|d| d.severity == Severity::Warning));
    let NodeKind::Heightfield(h) = &o.scene.node(o.scene.world[0]).kind else {
        panic!()
    };
    assert_eq!(
        h.file.resolved.as_deref(),
        Some(dir.join("good.hf").as_path())
    );
    let NodeKind::Heightfield(h) = &o.scene.node(o.scene.world[2]).kind else {
        panic!()
    };
    assert_eq!(h.file.resolved, None);
    let options = LowerOptions {
        data_file_severity: Severity::Error,
        ..options
    };
    let o = lower_with("heightfield missing.hf\n", &options);
    assert_eq!(o.errors().len(), 1);
    // A command that does not read image textures: a missing or invalid
    // image is a warning that says what becomes of the texture; other data
    // files keep their severity.
    let options = LowerOptions {
        image_files: crate::lower::ImageFiles::NotRead {
            outcome: "the texture is left out",
        },
        ..options
    };
    let o = lower_with(
        "sphere 1 0 0 0 texture image missing.mtv\n\
         sphere 1 0 0 0 texture image pic.mtv component reflect\n\
         heightfield missing.hf\n",
        &options,
    );
    assert_eq!(o.found(), vec!["RS060@1:30", "RS061@2:48", "RS060@3:13"]);
    let severities: Vec<Severity> = o.diags.iter().map(|d| d.severity).collect();
    assert_eq!(
        severities,
        vec![Severity::Warning, Severity::Warning, Severity::Error]
    );
    assert!(o.diags[0]
        .help
        .as_deref()
        .is_some_and(|h| h.ends_with("; the texture is left out")));
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------- corpus

const EXAMPLES: &str = "../shared/corpus/rayshade4-examples";
const SPD: &str = "../shared/corpus/spd";

/// Scenes with `#include`/`#define`: they need the built-in preprocessor.
const NEEDS_CPP: [&str; 4] = ["ashtray.ray", "glass.ray", "planet.ray", "stripe.ray"];

fn corpus_files(dir: &str) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map(|d| d.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    files.retain(|p| p.extension().and_then(|e| e.to_str()) == Some("ray"));
    files.sort();
    files
}

fn load(path: &std::path::Path) -> crate::load::Loaded {
    crate::load::load_scene(path, &Default::default())
        .unwrap_or_else(|e| panic!("{}: {:?}", path.display(), e.error))
}

/// True once the built-in preprocessor handles `#include` (it is being
/// written on another branch; until then the four cpp scenes are skipped).
fn preprocessor_ready() -> bool {
    let o = load(&std::path::Path::new(EXAMPLES).join("glass.ray"));
    let ready = !o.diagnostics.iter().any(|d| d.message.contains('#'));
    ready
}

#[test]
fn corpus_lowers_without_errors() {
    let cpp = preprocessor_ready();
    let mut checked = 0;
    for path in corpus_files(EXAMPLES).into_iter().chain(corpus_files(SPD)) {
        let file = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if !cpp && NEEDS_CPP.contains(&file) {
            continue;
        }
        let loaded = load(&path);
        let errors: Vec<_> = loaded
            .diagnostics
            .iter()
            .filter(|d| d.severity == Severity::Error)
            .map(|d| format!("{}: {}", d.code.code, d.message))
            .collect();
        assert!(errors.is_empty(), "{}: {errors:?}", path.display());
        // The model serializes (the `--dump` format).
        let mut out = Vec::new();
        crate::scene::dump::write_dump(&loaded.scene, &mut out).unwrap();
        assert!(out.len() > 100);
        checked += 1;
    }
    assert!(checked >= 21, "{checked} scenes checked");
}

fn prims(scene: &Scene) -> Vec<(&'static str, usize)> {
    scene.primitive_counts()
}

#[test]
fn spd_counts() {
    let spd = std::path::Path::new(SPD);
    let l = load(&spd.join("balls.ray"));
    assert_eq!(prims(&l.scene), vec![("poly", 1), ("sphere", 7381)]);
    assert_eq!(l.scene.lights.len(), 3);
    assert_eq!(l.scene.world.len(), 7382);
    assert_eq!(
        l.scene.surfaces.iter().filter(|s| s.name.is_some()).count(),
        2
    );
    assert_eq!(
        (l.scene.options.samples.value, l.scene.options.jitter.value),
        (1, false)
    );

    let l = load(&spd.join("lattice.ray"));
    assert_eq!(prims(&l.scene), vec![("cylinder", 6084), ("sphere", 2197)]);
    assert_eq!(l.diagnostics.warning_count(), 7282);
    assert!(l.diagnostics.iter().all(|d| d.code.code == "RS024"));
    assert_eq!(
        l.scene.surfaces.iter().filter(|s| s.name.is_some()).count(),
        8281
    );
    assert_eq!(l.scene.lights.len(), 6);

    let l = load(&spd.join("rings.ray"));
    assert_eq!(
        prims(&l.scene),
        vec![("cylinder", 4200), ("poly", 1), ("sphere", 4200)]
    );
    assert_eq!(l.scene.lights.len(), 3);

    let l = load(&spd.join("tree.ray"));
    assert_eq!(
        prims(&l.scene),
        vec![("cone", 4095), ("poly", 1), ("sphere", 4095)]
    );
    assert_eq!(l.scene.lights.len(), 7);

    let l = load(&spd.join("teapot.ray"));
    assert_eq!(prims(&l.scene), vec![("poly", 36), ("triangle", 2256)]);
    let l = load(&spd.join("nurbtst.ray"));
    assert_eq!(prims(&l.scene), vec![("triangle", 1500)]);
    // SPD's NURBS patch lists its vertices against its normals; the
    // reference says so (advisory) for each triangle.
    assert_eq!(
        l.diagnostics
            .iter()
            .filter(|d| d.code.code == "RS042")
            .count(),
        1500
    );

    let l = load(&spd.join("sample.ray"));
    assert_eq!(
        prims(&l.scene),
        vec![("cone", 1), ("poly", 16), ("torus", 3)]
    );
    let l = load(&spd.join("jacks.ray"));
    assert_eq!(prims(&l.scene), vec![("cylinder", 3), ("sphere", 6)]);
    let transforms: usize = l.scene.nodes.iter().map(|n| n.transforms.len()).sum();
    assert_eq!(transforms, 36);

    // The height field is found beside the scene, not in the working directory.
    let l = load(&spd.join("sombrero.ray"));
    assert!(
        l.diagnostics.iter().next().is_none(),
        "{:?}",
        l.diagnostics.iter().map(|d| &d.message).collect::<Vec<_>>()
    );
    let NodeKind::Heightfield(h) = &l.scene.node(l.scene.world[0]).kind else {
        panic!()
    };
    assert_eq!(&*h.file.written, "hf000.tga");
    assert!(h.file.resolved.is_some());
    assert_eq!(l.scene.node(l.scene.world[0]).transforms.len(), 3);

    for (file, polys, spheres, lights) in [
        ("gears.ray", 9345, 0, 5),
        ("mount.ray", 8192, 4, 1),
        ("tetra.ray", 4096, 0, 1),
        ("shells.ray", 0, 5761, 1),
    ] {
        let l = load(&spd.join(file));
        let s = &l.scene;
        let count = |k: &str| {
            s.primitive_counts()
                .into_iter()
                .find(|(n, _)| *n == k)
                .map_or(0, |(_, c)| c)
        };
        assert_eq!(
            (count("poly"), count("sphere"), s.lights.len()),
            (polys, spheres, lights),
            "{file}"
        );
    }
}

#[test]
fn example_scenes() {
    let ex = std::path::Path::new(EXAMPLES);
    let l = load(&ex.join("csg.ray"));
    let s = &l.scene;
    // Every CSG node has exactly two children and the graph is consistent.
    let mut csg = 0;
    s.walk(|_, n, _| {
        if let Some(a) = n.kind.as_aggregate() {
            if a.kind.is_csg() {
                csg += 1;
                assert_eq!(a.children.len(), 2);
            }
        }
    });
    assert!(csg > 0);
    assert_eq!(s.lights.len(), 3);
    let l = load(&ex.join("boxball.ray"));
    let s = &l.scene;
    assert_eq!(prims(s), vec![("box", 27), ("plane", 1), ("sphere", 1)]);
    assert_eq!(
        (
            s.options.screen.value.x,
            s.options.screen.value.y,
            s.options.samples.value
        ),
        (320, 256, 1)
    );
    assert!(s.options.report.value.verbose);
    let l = load(&ex.join("ashtray.def.ray"));
    assert_eq!(
        l.diagnostics
            .iter()
            .map(|d| d.code.code)
            .collect::<Vec<_>>(),
        vec!["RS030"]
    );
    assert!(l
        .diagnostics
        .iter()
        .next()
        .and_then(|d| d.help.as_deref())
        .unwrap_or("")
        .contains(".def.ray"));
    let l = load(&ex.join("pool.ray"));
    assert_eq!(
        l.scene.surfaces.iter().filter(|s| s.name.is_some()).count(),
        19
    );
    assert_eq!(l.scene.options.maxdepth.value, 2);
    let floor = l
        .scene
        .nodes
        .iter()
        .find(|n| n.textures.len() == 2)
        .map(|n| n.textures[0].kind.name());
    assert_eq!(floor, Some("marble"));
}

// ---------------------------------------------------------------- sink use

#[test]
fn whole_trees_are_replayed() {
    // Items of a tree assembled by `TreeBuilder` hold their aggregates
    // inline; the lowerer replays them as events.
    let text = std::fs::read_to_string(format!("{EXAMPLES}/csg.ray")).unwrap();
    let unit = Arc::new(SourceUnit::from_text("csg.ray", &text));
    let mut diags = Diagnostics::new();
    let file = crate::syntax::parser::parse_tree(&unit, LexOptions::default(), &mut diags);
    let mut lowerer = Lowerer::new(unit.clone(), &LowerOptions::default());
    for item in file.items.clone() {
        crate::syntax::parser::Sink::item(&mut lowerer, item);
    }
    let (tree_scene, lowered) = lowerer.finish();
    assert!(lowered.iter().next().is_none());
    let direct = lower(&text).scene;
    assert_eq!(tree_scene.nodes.len(), direct.nodes.len());
    assert_eq!(tree_scene.world, direct.world);
    assert_eq!(tree_scene.objects.len(), direct.objects.len());
    let kinds = |s: &Scene| s.nodes.iter().map(|n| n.kind.name()).collect::<Vec<_>>();
    assert_eq!(kinds(&tree_scene), kinds(&direct));
}

#[test]
fn hand_built_events() {
    use crate::syntax::ast::{self, Expr, ExprKind, Item, ItemKind};
    let text = "list sphere red 1 0 0 0 end";
    let unit = Arc::new(SourceUnit::from_text("h.ray", text));
    let at = |s: &str| {
        let i = text.find(s).unwrap() as u32;
        Span::new(i, i + s.len() as u32)
    };
    let num = |v: f64| Expr {
        kind: ExprKind::Number(v),
        span: at("1"),
    };
    let mut l = Lowerer::new(unit.clone(), &LowerOptions::default());
    use crate::syntax::parser::Sink;
    l.begin_aggregate(ast::AggregateHead {
        name: None,
        kind: ast::AggregateKind::List,
        keyword_span: at("list"),
        span: at("list"),
    });
    let sphere = ast::Primitive {
        keyword: crate::syntax::token::Keyword::Sphere,
        keyword_span: at("sphere"),
        surface: Some(ast::SurfaceSpec {
            base: ast::SurfaceBase::Named(ast::Name { span: at("red") }),
            components: Vec::new(),
            span: at("red"),
        }),
        shape: ast::Shape::Sphere {
            radius: num(1.0),
            center: [num(0.0), num(0.0), num(0.0)],
        },
    };
    l.item(Item {
        kind: ItemKind::Instance(ast::Instance {
            name: None,
            object: ast::Object::Primitive(sphere),
            transforms: Vec::new(),
            textures: Vec::new(),
        }),
        span: Span::new(5, 23),
    });
    l.end_aggregate(ast::AggregateTail {
        end_span: Some(at("end")),
        transforms: Vec::new(),
        textures: Vec::new(),
        span: Span::new(0, text.len() as u32),
    });
    let (scene, diags) = l.finish();
    let codes: Vec<_> = diags.iter().map(|d| d.code.code).collect();
    assert_eq!(codes, vec!["RS020"]);
    assert_eq!(scene.world.len(), 1);
    let list = scene.node(scene.world[0]).kind.as_aggregate().unwrap();
    assert_eq!(list.children.len(), 1);
    assert_eq!(list.end_span, at("end"));
}

#[test]
fn errors_inside_aggregates_do_not_cascade() {
    let o = lower("list sphere 1 0 0 end\nunion sphere 1 0 0 0 box 0 0 end\nsphere 1 0 0 0\n");
    assert!(
        o.codes().iter().all(|c| !matches!(*c, "RS028" | "RS029")),
        "{:?}",
        o.found()
    );
    assert_eq!(o.world_kinds(), vec!["sphere"]);
}

#[test]
fn polygons_dump_with_their_vertices() {
    let o = lower("poly 0 0 0 1 0 0 0 1 0\n");
    let mut out = Vec::new();
    crate::scene::dump::write_dump(&o.scene, &mut out).unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    let node = &v["scene"]["nodes"][0]["kind"];
    assert_eq!(node["type"], "poly");
    assert_eq!(node["vertices"].as_array().map(Vec::len), Some(3));
}

#[test]
fn a_missing_end_is_repaired_where_the_layout_shows_it() {
    // Read as written, the `end` closes the grid and the list takes in
    // `eyep`, `light` and `object tree` (three follow-on errors and a
    // "nothing to render"). Read again knowing one `end` is missing, the
    // grid ends before the cone: one error, and the scene as meant.
    let o = lower(
        "name tree list\n  grid 2 2 2\n    sphere 1 0 0 0\n    sphere 1 2 0 0\n  cone 1 0 0 0 .5 0 0 1\nend\n\
         eyep 0 -10 0\nlight 1 point 0 0 10\nobject tree\n",
    );
    assert_eq!(o.found(), vec!["RS013@2:3"]);
    assert_eq!(o.world_kinds(), vec!["object"]);
    assert_eq!(o.scene.lights.len(), 1);
    assert!(o.scene.camera.eye.span.is_some());
}

#[test]
fn errors_are_not_repeated_by_their_consequences() {
    // Every object broken: no "nothing to render" besides the errors.
    let o = lower("sphere 1 0 0\nname x box 0 0 0 1 1\n");
    assert_eq!(o.codes(), vec!["RS012", "RS012"]);
    // An unknown keyword in a list: the list is not also "empty".
    let o = lower("list\n  spher 1 0 0 0\nend\n");
    assert_eq!(o.codes(), vec!["RS011"]);
    // The words of rejected items and the names suggested for misspelt
    // ones are noted, so that the linter does not call them unused.
    let o = lower(
        "surface red diffuse 1 0 0\nsurface blue diffuse 0 0 1\nname ball sphere 1 0 0 0\n\
         sphere red 1 0 0\nsphere bleu 1 0 0 0\nobject bal\n",
    );
    assert_eq!(o.codes(), vec!["RS012", "RS020", "RS021"]);
    for name in ["red", "blue", "ball", "sphere"] {
        let noted = o.scene.names_in_errors.contains(name);
        assert_eq!(
            noted,
            name != "sphere",
            "{name}: {:?}",
            o.scene.names_in_errors
        );
    }
    // `name light sphere …` (RS017): the object is kept out of the scene.
    let o = lower("name light sphere 1 0 0 0\nsphere 1 0 0 0\n");
    assert_eq!(o.codes(), vec!["RS017"]);
    assert!(o.scene.objects.is_empty());
}
