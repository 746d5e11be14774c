//! Regressions of the hardening campaign (issue 14): each input under
//! `tests/in/hardening/` is the minimised input of one finding (a panic, a
//! hang, an overflow, a superlinear path), and each test states what the
//! toolchain does with it instead. Times are never asserted: a run that
//! hangs is killed by `run_in`'s watchdog and fails; what is asserted is
//! the output and the diagnostic a limit gives (docs/diagnostics.md,
//! "Limits").

use std::path::{Path, PathBuf};

use glam::{DVec2, DVec3};
use serde_json::Value;

use rayshade::proc::tessellate::triangulate_polygon;

use crate::common::{fresh_dir, root, run_in, Run};

fn input(name: &str) -> PathBuf {
    root().join("tests/in/hardening").join(name)
}

/// Copies inputs into a fresh folder; runs there.
fn dir_with(test: &str, files: &[&str]) -> PathBuf {
    let dir = fresh_dir(test);
    for f in files {
        std::fs::copy(input(f), dir.join(f)).expect("copy input");
    }
    dir
}

/// The diagnostics of a `--format json` run: the array of `check` and
/// `lint`, or the `diagnostics` of the report of `convert`.
fn diagnostics(run: &Run) -> Vec<Value> {
    let v: Value = serde_json::from_str(&run.stdout)
        .unwrap_or_else(|e| panic!("JSON output ({e}):\n{}\n{}", run.stdout, run.stderr));
    let list = v.get("diagnostics").unwrap_or(&v);
    list.as_array().expect("an array of diagnostics").clone()
}

/// The codes of a `--format json` run, in order.
fn codes(run: &Run) -> Vec<String> {
    diagnostics(run)
        .iter()
        .map(|d| d["code"].as_str().unwrap_or_default().to_string())
        .collect()
}

fn messages(run: &Run) -> Vec<String> {
    diagnostics(run)
        .iter()
        .map(|d| d["message"].as_str().unwrap_or_default().to_string())
        .collect()
}

/// The messages of the diagnostics of code `code`, in order.
fn messages_with_code(run: &Run, code: &str) -> Vec<String> {
    diagnostics(run)
        .iter()
        .filter(|d| d["code"] == code)
        .map(|d| d["message"].as_str().unwrap_or_default().to_string())
        .collect()
}

fn assert_no_panic(run: &Run) {
    assert!(
        run.status != 101 && !run.stderr.contains("panicked"),
        "status {}:\n{}",
        run.status,
        run.stderr
    );
}

/// A xorshift generator of numbers in [0, 1).
fn unit_random(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed | 1;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// An NFF file of one polygon of `n` random vertices in the unit square,
/// a little off its plane (hundreds of thousands of crossings).
fn tangled_nff(n: usize) -> String {
    let mut unit = unit_random(0x9E37_79B9_7F4A_7C15);
    let mut text = format!("f 1 0 0 1 1 0 0 0\np {n}\n");
    for _ in 0..n {
        let (x, y, z) = (unit(), unit(), 0.01 * unit());
        text.push_str(&format!("{x:.4} {y:.4} {z:.4}\n"));
    }
    text
}

/// A glTF document of a chain of `n` nodes, each the child of the last.
fn gltf_chain(n: usize) -> String {
    let nodes: Vec<String> = (1..n)
        .map(|i| format!("{{\"children\":[{i}]}}"))
        .chain(["{}".to_string()])
        .collect();
    format!(
        "{{\"asset\":{{\"version\":\"2.0\"}},\"nodes\":[{}],\"scenes\":[{{\"nodes\":[0]}}]}}",
        nodes.join(",")
    )
}

/// `convert --format json FILE OUT` in `dir`: no panic, and a diagnostic
/// whose message says `expected`.
fn converts_saying(dir: &Path, file: &str, out: &str, expected: &str) -> Run {
    let run = run_in(dir, &["convert", "--format", "json", file, out, "--force"]);
    assert_no_panic(&run);
    assert!(
        messages(&run).iter().any(|m| m.contains(expected)),
        "{file}: {}",
        run.stdout
    );
    run
}

/// The polygon of a `.ray` file holding one `poly` (numbers after the
/// keyword, three per vertex).
fn poly_of(path: &Path) -> Vec<DVec3> {
    let text = std::fs::read_to_string(path).expect("read");
    let body = &text[text.find("\npoly").expect("a poly") + 5..];
    let numbers: Vec<f64> = body
        .split_whitespace()
        .map(|w| w.parse().expect("a number"))
        .collect();
    numbers
        .chunks(3)
        .map(|c| DVec3::new(c[0], c[1], c[2]))
        .collect()
}

fn winding(p: &[DVec2], q: DVec2) -> i32 {
    let mut w = 0;
    for i in 0..p.len() {
        let (a, b) = (p[i], p[(i + 1) % p.len()]);
        let cross = (b - a).perp_dot(q - a);
        if a.y <= q.y {
            if b.y > q.y && cross > 0.0 {
                w += 1;
            }
        } else if b.y <= q.y && cross < 0.0 {
            w -= 1;
        }
    }
    w
}

/// Checks a triangulation of a polygon in the plane z = 0 against the
/// non-zero winding rule at sample points: a point is covered by a
/// triangle exactly when the polygon winds around it (points too near an
/// edge, where rounding decides, are skipped). Returns whether it was
/// exact (approximate ones are only checked to be counter-clockwise).
fn check_winding_rule(v: &[DVec3], seed: u64) -> bool {
    let flat: Vec<DVec2> = v.iter().map(|p| DVec2::new(p.x, p.y)).collect();
    let Some(t) = triangulate_polygon(v) else {
        return true;
    };
    let size = flat
        .iter()
        .fold(0.0f64, |m, q| m.max(q.x.abs()).max(q.y.abs()));
    let tris: Vec<[DVec2; 3]> = t
        .triangles
        .iter()
        .map(|tri| {
            tri.map(|i| t.points[i as usize])
                .map(|p| DVec2::new(p.x, p.y))
        })
        .collect();
    let facing = t.normal.z.signum();
    for tri in &tris {
        let area = (tri[1] - tri[0]).perp_dot(tri[2] - tri[0]) * facing;
        assert!(area >= -1e-9 * size * size, "a clockwise triangle {tri:?}");
    }
    if t.approximate.is_some() {
        return false;
    }
    let lo = flat.iter().copied().reduce(DVec2::min).expect("points");
    let hi = flat.iter().copied().reduce(DVec2::max).expect("points");
    let mut next = unit_random(seed);
    let near_edge = |q: DVec2| {
        (0..flat.len()).any(|i| {
            let (a, b) = (flat[i], flat[(i + 1) % flat.len()]);
            let d = b - a;
            let t = ((q - a).dot(d) / d.length_squared().max(1e-300)).clamp(0.0, 1.0);
            (a + d * t - q).length() < 1e-6 * size
        })
    };
    let inside = |tri: &[DVec2; 3], q: DVec2| {
        let o = |a: DVec2, b: DVec2| (b - a).perp_dot(q - a) * facing;
        o(tri[0], tri[1]) > 0.0 && o(tri[1], tri[2]) > 0.0 && o(tri[2], tri[0]) > 0.0
    };
    for _ in 0..200 {
        let q = lo + (hi - lo) * DVec2::new(next(), next());
        if near_edge(q) {
            continue;
        }
        let covered = tris.iter().filter(|tri| inside(tri, q)).count();
        let wound = winding(&flat, q) != 0;
        assert_eq!(covered, usize::from(wound), "at {q:?} of {flat:?}");
    }
    true
}

/// spade's splitting insertion hung on this 35-gon (`convert` of the
/// `.ray` and of the OBJ never returned) and panicked on the others; the
/// polygons are now triangulated from their arrangement, by the non-zero
/// winding rule, and the crossings reported as ever (RS904).
#[test]
fn polygons_that_broke_spade_convert() {
    let files = [
        "poly_spade_hang.ray",
        "poly_spade_region.ray",
        "poly_spade_ccw.ray",
        "poly_spade_locate.ray",
    ];
    let mut all = files.to_vec();
    all.push("face_spade_hang.obj");
    let dir = dir_with("hardening_spade", &all);
    for f in files {
        let run = run_in(&dir, &["convert", "--format", "json", f, "out.obj"]);
        assert_no_panic(&run);
        assert_eq!(run.status, 0, "{f}: {}", run.stderr);
        assert!(
            codes(&run).contains(&"RS904".to_string()),
            "{f}: {}",
            run.stdout
        );
        assert!(check_winding_rule(&poly_of(&input(f)), 7), "{f} is exact");
    }
    let run = run_in(
        &dir,
        &[
            "convert",
            "--format",
            "json",
            "face_spade_hang.obj",
            "out.ray",
        ],
    );
    assert_no_panic(&run);
    assert_eq!(run.status, 0, "{}", run.stderr);
    let written = std::fs::read_to_string(dir.join("out.ray")).expect("out.ray");
    assert!(written.matches("triangle").count() > 10, "{written}");
}

/// A polygon too tangled for the exact path (a zigzag within 1e-12 of one
/// line: snapping its crossings keeps making new ones) is cut by ear
/// clipping and reported (RS915), not dropped, hung on or panicked at.
#[test]
fn tangled_polygons_are_approximated_with_a_warning() {
    let dir = dir_with("hardening_tangled", &["poly_tangled.ray"]);
    let run = run_in(
        &dir,
        &["convert", "--format", "json", "poly_tangled.ray", "out.obj"],
    );
    assert_no_panic(&run);
    assert_eq!(run.status, 0, "{}", run.stderr);
    assert!(codes(&run).contains(&"RS915".to_string()), "{}", run.stdout);
    let v = poly_of(&input("poly_tangled.ray"));
    let t = triangulate_polygon(&v).expect("triangles");
    assert!(t.approximate.is_some());
    assert_eq!(t.triangles.len(), v.len() - 2);
}

/// Generated polygons of the kinds that broke spade (integer grids full of
/// collinear and overlapping edges, random points, magnitudes from 1e-20
/// to 1e20, clusters of near-repeated points, points on one line) are
/// triangulated by the winding rule, or approximated, never panicked or
/// hung on; a vertex that is not finite, or so huge that the
/// normal overflows, gives no triangles (the polygon has no plane), and
/// a huge one only finite points.
#[test]
fn generated_polygons_follow_the_winding_rule() {
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut exact = 0;
    for case in 0..1500u64 {
        let n = 4 + (next() % 40) as usize;
        let mut unit = || (next() >> 11) as f64 / (1u64 << 53) as f64;
        let v: Vec<DVec3> = (0..n)
            .map(|_| {
                let (x, y) = match case % 5 {
                    0 => (
                        ((unit() * 7.0) as i32 - 3) as f64,
                        ((unit() * 7.0) as i32 - 3) as f64,
                    ),
                    1 => (unit() * 2.0 - 1.0, unit() * 2.0 - 1.0),
                    2 => {
                        let m = |u: f64| 10f64.powi((u * 40.0) as i32 - 20);
                        ((unit() - 0.5) * m(unit()), (unit() - 0.5) * m(unit()))
                    }
                    3 => (
                        ((unit() * 3.0) as i32) as f64 + unit() * 1e-9,
                        ((unit() * 3.0) as i32) as f64 + unit() * 1e-9,
                    ),
                    _ => {
                        let t = unit();
                        (t, 0.5 * t + (unit() - 0.5) * 1e-12)
                    }
                };
                DVec3::new(x, y, 0.0)
            })
            .collect();
        if check_winding_rule(&v, case) {
            exact += 1;
        }
    }
    // Most are exact; the approximated are the near-collinear ones.
    assert!(exact > 1100, "{exact} of 1500 exact");
    for bad in [f64::NAN, f64::INFINITY, 1e300, -1.7e308] {
        let finite = bad.is_finite();
        let v = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(bad, 1.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
            DVec3::new(2.0, 2.0, 0.0),
        ];
        match triangulate_polygon(&v) {
            None => {}
            Some(t) => assert!(finite && t.points.iter().all(|p| p.is_finite()), "{bad}"),
        }
    }
}

/// `lint` panicked (`min > max` in a clamp of the welding grid, after an
/// overflow) on 58 bytes: a coordinate of 1e200 makes the scene's
/// diagonal infinite and the grid cell index saturate.
#[test]
fn lint_welds_huge_coordinates() {
    let dir = dir_with("hardening_lint_huge", &["lint_huge_coordinates.ray"]);
    let run = run_in(&dir, &["lint", "lint_huge_coordinates.ray"]);
    assert_no_panic(&run);
    assert_eq!(run.status, 0, "{}", run.stderr);
}

/// A grid whose voxel count overflows an i64 (2^63 + 2^42) is oversized,
/// not small.
#[test]
fn oversized_grid_counts_voxels_without_overflow() {
    let dir = fresh_dir("hardening_grid");
    std::fs::write(
        dir.join("g.ray"),
        "grid 2097152 2097152 2097153\nsphere 1 0 0 0\nsphere 1 3 0 0\nend\n",
    )
    .expect("write");
    let run = run_in(&dir, &["lint", "--format", "json", "g.ray"]);
    assert_no_panic(&run);
    assert!(codes(&run).contains(&"RS306".to_string()), "{}", run.stdout);
    assert!(
        messages(&run)
            .iter()
            .any(|m| m.contains("9223376434901286912 voxels")),
        "{}",
        run.stdout
    );
}

/// A line marker may claim at most line 2,147,483,647 (C's limit): one
/// claiming 4,294,967,292 overflowed the logical line of the lines after
/// it, in the cpp reader and in the `-u` one. It is now reported and
/// ignored; a marker at the limit still numbers the lines after it.
#[test]
fn line_markers_claim_at_most_the_limit() {
    let dir = fresh_dir("hardening_line");
    std::fs::write(dir.join("big.ray"), "# 4294967292\nsphere 1 0 0 0\nfoo\n").expect("write");
    std::fs::write(
        dir.join("edge.ray"),
        "#line 2147483647\nsphere 1 0 0 0\nfoo\n",
    )
    .expect("write");
    for mode in [&[][..], &["-u"][..]] {
        let mut args = vec!["check", "--format", "json"];
        args.extend_from_slice(mode);
        let mut big = args.clone();
        big.push("big.ray");
        let run = run_in(&dir, &big);
        assert_no_panic(&run);
        let v: Value = serde_json::from_str(&run.stdout).expect("json");
        let d = v.as_array().expect("array");
        assert_eq!(d[0]["code"], "RS076", "{mode:?}: {}", run.stdout);
        assert!(d[0]["message"]
            .as_str()
            .unwrap_or_default()
            .contains("out of range"));
        // The marker is ignored: `foo` is on physical line 3.
        assert_eq!(d[1]["code"], "RS011");
        assert_eq!(d[1]["line"], 3, "{mode:?}");
        let mut edge = args.clone();
        edge.push("edge.ray");
        let run = run_in(&dir, &edge);
        let v: Value = serde_json::from_str(&run.stdout).expect("json");
        let d = v.as_array().expect("array");
        assert_eq!(d[0]["code"], "RS011", "{mode:?}: {}", run.stdout);
        assert_eq!(d[0]["line"], 2_147_483_648u64, "{mode:?}");
    }
}

/// The checker's cell test (the renderer's, which the baking of textures
/// for export uses too) at |x| past `i32`: the exporter's `i64` cells
/// overflowed when summed; the reference's `(int)` saturates, and the sum
/// wraps as C's does, never overflowing.
#[test]
fn checker_cells_past_i32_do_not_overflow() {
    use rayshade::scene::texture::checker_is_odd;
    for p in [
        DVec3::new(1e30, 1e30, 1e30),
        DVec3::new(-1e300, 2.5, 9e18),
        DVec3::new(f64::MAX, f64::MAX, -f64::MAX),
    ] {
        let _ = checker_is_odd(p);
    }
    // 3e9 is past i32: `(int)` saturates to 2^31 - 1, an odd cell.
    assert!(checker_is_odd(DVec3::new(3e9 + 0.5, 0.5, 0.5)));
    assert!(!checker_is_odd(DVec3::new(0.5, 0.5, 0.5)));
    assert!(checker_is_odd(DVec3::new(0.5, 1.5, 0.25)));
}

/// RS502 scanned back over the whole word for every sign: 120 KB of
/// `1-3-3-3…` was quadratic. Every sign of the run is still found.
#[test]
fn numbers_run_together_in_a_long_word() {
    let dir = fresh_dir("hardening_rs502");
    let mut text = String::from("sphere 1 0 0 0\n1");
    let signs = 40_000;
    for _ in 0..signs {
        text.push_str("-3");
    }
    text.push('\n');
    std::fs::write(dir.join("run.ray"), &text).expect("write");
    let run = run_in(
        &dir,
        &["lint", "--format", "json", "--select", "RS502", "run.ray"],
    );
    assert_no_panic(&run);
    let rs502: Vec<String> = messages_with_code(&run, "RS502");
    assert_eq!(rs502.len(), 21, "{}", run.stdout);
    assert!(
        rs502[20].starts_with(&format!("{} more numbers", signs - 20)),
        "{}",
        rs502[20]
    );
}

/// Runs stopped at a limit used to cost their whole budget again and
/// again for free: 40 calls of a macro doubling its argument 20 times
/// took 0.35 s each, and a 16 KB file over a minute. All expansion work
/// now counts against the file's (MAX_UNIT_WORK and UNIT_WORK_PER_BYTE): past it, macros are no
/// longer expanded, with one RS073 saying so.
#[test]
fn macro_work_is_bounded_per_file() {
    let dir = fresh_dir("hardening_macro");
    let call = format!("{}1{}\n", "f(".repeat(20), ")".repeat(20));
    let text = format!("#define f(x) x x\n{}", call.repeat(40));
    std::fs::write(dir.join("m.ray"), text).expect("write");
    let run = run_in(&dir, &["check", "--format", "json", "m.ray"]);
    assert_no_panic(&run);
    assert_eq!(run.status, 1);
    let limits: Vec<String> = messages_with_code(&run, "RS073");
    assert!(
        limits
            .iter()
            .any(|m| m.contains("later macros are not expanded")),
        "{limits:?}"
    );
    // Far fewer reports than calls: the rest are not expanded at all.
    assert!(limits.len() < 40, "{}", limits.len());
}

/// A 50 KB NFF of one polygon of 2500 random vertices (hundreds of
/// thousands of crossings) went to spade whole and took seconds; past
/// MAX_POLYGON_CROSSINGS it is now cut by ear clipping at once, with
/// RS915, on import and on export alike.
#[test]
fn polygons_past_the_crossing_limit_are_approximated() {
    let dir = fresh_dir("hardening_nff");
    let n = 2500;
    let text = tangled_nff(n);
    std::fs::write(dir.join("big.nff"), &text).expect("write");
    let run = run_in(&dir, &["convert", "--format", "json", "big.nff", "big.ray"]);
    assert_no_panic(&run);
    assert_eq!(run.status, 0, "{}", run.stderr);
    assert!(codes(&run).contains(&"RS915".to_string()), "{}", run.stdout);
    let written = std::fs::read_to_string(dir.join("big.ray")).expect("big.ray");
    assert_eq!(written.matches("triangle").count(), n - 2);
}

/// Nested object-like macros (`#define m0 m1 m1`, … fifteen levels) made
/// one record per macro call, 16 million of them (1.4 GB) from 35 KB,
/// before any text limit was reached: every call now counts against the
/// file's budget.
#[test]
fn macro_calls_count_against_the_file() {
    let dir = fresh_dir("hardening_macro_calls");
    let mut text: String = (0..15)
        .map(|i| format!("#define m{i} m{} m{}\n", i + 1, i + 1))
        .collect();
    text.push_str(&"m0\n".repeat(600));
    std::fs::write(dir.join("m.ray"), text).expect("write");
    let run = run_in(&dir, &["check", "--format", "json", "m.ray"]);
    assert_no_panic(&run);
    let limit: Vec<String> = messages_with_code(&run, "RS073");
    assert_eq!(limit.len(), 1, "{limit:?}");
    assert!(
        limit[0].contains("token steps (4194304 plus 32 per byte")
            && limit[0].ends_with("later macros are not expanded"),
        "{limit:?}"
    );
}

/// The polygons that broke spade, as OBJ faces and NFF polygons: the
/// importers triangulate them through the same arrangement (a non-planar
/// face is cut into triangles; none panics, none is left out).
#[test]
fn spade_polygons_as_obj_and_nff_faces() {
    let dir = fresh_dir("hardening_spade_meshes");
    for f in [
        "poly_spade_hang.ray",
        "poly_spade_region.ray",
        "poly_spade_ccw.ray",
        "poly_spade_locate.ray",
    ] {
        // Lifted off its plane a little, so the OBJ face is triangulated
        // rather than kept as a `poly`.
        let v: Vec<DVec3> = poly_of(&input(f))
            .iter()
            .enumerate()
            .map(|(i, p)| *p + DVec3::Z * (i % 2) as f64 * 1e-3)
            .collect();
        let mut obj: String = v
            .iter()
            .map(|p| format!("v {} {} {}\n", p.x, p.y, p.z))
            .collect();
        obj.push('f');
        for i in 1..=v.len() {
            obj.push_str(&format!(" {i}"));
        }
        obj.push('\n');
        let mut nff = format!("f 1 0 0 1 1 0 0 0\np {}\n", v.len());
        for p in &v {
            nff.push_str(&format!("{} {} {}\n", p.x, p.y, p.z));
        }
        let stem = f.trim_end_matches(".ray");
        for (name, text) in [(format!("{stem}.obj"), obj), (format!("{stem}.nff"), nff)] {
            std::fs::write(dir.join(&name), text).expect("write");
            let run = run_in(
                &dir,
                &["convert", "--format", "json", &name, "out.ray", "--force"],
            );
            assert_no_panic(&run);
            assert_eq!(run.status, 0, "{name}: {}", run.stderr);
            assert!(
                !codes(&run).contains(&"RS951".to_string()),
                "{name}: {}",
                run.stdout
            );
            let written = std::fs::read_to_string(dir.join("out.ray")).expect("out.ray");
            assert!(
                written.contains("triangle") || written.contains("poly"),
                "{name}"
            );
        }
    }
}

/// Two tiny balls 8 apart: the grid around both had 64 million points
/// and `lint --deep` spent a second on the empty space between them (past
/// the points' bound, an operand without surface). Only the cells around
/// the balls are visited now: both balls are tessellated, and a blob with
/// balls a thousand units apart converts too.
#[test]
fn blob_grids_cost_their_balls_not_the_space_between() {
    let dir = fresh_dir("hardening_blob");
    std::fs::write(
        dir.join("deep.ray"),
        "difference\n  blob 0.5  1e9 0.05 0 0 0  1e9 0.05 8 8 8\n  sphere 0.01 0 0 0\nend\n",
    )
    .expect("write");
    let run = run_in(&dir, &["lint", "--deep", "--format", "json", "deep.ray"]);
    assert_no_panic(&run);
    assert!(
        !codes(&run).contains(&"RS105".to_string()),
        "{}",
        run.stdout
    );
    assert!(
        messages(&run).iter().any(|m| m.contains("genus")),
        "the difference is evaluated: {}",
        run.stdout
    );
    std::fs::write(
        dir.join("far.ray"),
        "blob 0.5  1 1 0 0 0  1 1 1000 1000 1000  1 1 -1000 0 1000\n",
    )
    .expect("write");
    let run = run_in(&dir, &["convert", "--format", "json", "far.ray", "far.obj"]);
    assert_no_panic(&run);
    assert_eq!(run.status, 0, "{}", run.stdout);
    let obj = std::fs::read_to_string(dir.join("far.obj")).expect("far.obj");
    // Three separate balls, each closed.
    let xs: Vec<f64> = obj
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .filter_map(|l| l.split_whitespace().next()?.parse().ok())
        .collect();
    assert!(xs.iter().any(|&x| x > 999.0) && xs.iter().any(|&x| x < -999.0));
    assert!(xs.iter().any(|&x| x.abs() < 1.0));
}

/// 39 KB of macros made 64 MB of spheres (2.7 s, 850 MB in every
/// subcommand): a unit's expanded text is now bounded by 8 MiB plus 64
/// bytes per byte read, with one RS073; the spheres expanded before it
/// are kept.
#[test]
fn expanded_text_grows_with_the_file() {
    let dir = fresh_dir("hardening_expanded");
    let body = "sphere 1 0 0 0 ".repeat(250);
    let text = format!("#define A {body}\n{}", "A A A A A A A A\n".repeat(2200));
    std::fs::write(dir.join("e.ray"), &text).expect("write");
    let run = run_in(&dir, &["check", "--format", "json", "e.ray"]);
    assert_no_panic(&run);
    let limit: Vec<String> = messages_with_code(&run, "RS073");
    assert_eq!(limit.len(), 1, "{limit:?}");
    let budget = (8 << 20) + 64 * text.len();
    assert!(
        limit[0].contains(&format!("more than {budget} bytes of text")),
        "{limit:?}"
    );
}

/// An image header claiming more pixels than an address holds made the
/// file check's `3·w·h` overflow; one past MAX_IMAGE_PIXELS is refused by
/// the check (RS061) and by the renderer's reader, before any allocation.
#[test]
fn huge_image_headers_are_refused() {
    use rayshade::render::texture::image::parse_mtv;
    let dir = fresh_dir("hardening_image");
    for (name, header) in [
        ("wide.mtv", "99999999999 99999999999\n"),
        ("big.mtv", "16384 16384\n"),
    ] {
        let mut bytes = header.as_bytes().to_vec();
        bytes.extend_from_slice(&[0; 30]);
        std::fs::write(dir.join(name), &bytes).expect("write");
        let err = parse_mtv(&bytes).expect_err(name);
        assert!(err.contains("too large"), "{name}: {err}");
        std::fs::write(
            dir.join("t.ray"),
            format!("sphere 1 0 0 0 texture image {name}\n"),
        )
        .expect("write");
        let run = run_in(&dir, &["check", "--format", "json", "t.ray"]);
        assert_no_panic(&run);
        let d = diagnostics(&run);
        assert!(
            d.iter()
                .any(|d| d["code"] == "RS061" && d.to_string().contains("too large")),
            "{name}: {}",
            run.stdout
        );
    }
}

/// No limit of docs/diagnostics.md is reached by a scene of the corpus:
/// `check`, `lint --deep` and `convert` to glTF give none of the limits'
/// codes.
#[test]
fn corpus_reaches_no_limit() {
    let limit_codes: Vec<&str> = rayshade::limits::ALL.iter().map(|l| l.code.code).collect();
    let out = fresh_dir("hardening_corpus");
    for set in ["rayshade4-examples", "spd"] {
        let dir = crate::common::corpus().join(set);
        let mut scenes: Vec<PathBuf> = std::fs::read_dir(&dir)
            .expect("corpus")
            .filter_map(|e| Some(e.ok()?.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "ray"))
            .filter(|p| !p.to_string_lossy().ends_with(".def.ray"))
            .collect();
        scenes.sort();
        for scene in scenes {
            let s = scene.to_string_lossy().to_string();
            let glb = out.join("out.glb").to_string_lossy().to_string();
            for args in [
                vec!["check", "--format", "json", &s],
                vec!["lint", "--deep", "--format", "json", &s],
                vec!["convert", "--format", "json", &s, &glb, "--force"],
            ] {
                let run = run_in(&dir, &args);
                assert_no_panic(&run);
                let hit: Vec<String> = codes(&run)
                    .into_iter()
                    .filter(|c| limit_codes.contains(&c.as_str()))
                    .collect();
                assert!(hit.is_empty(), "{args:?}: {hit:?}\n{}", run.stdout);
            }
        }
    }
}

/// Each limit of `src/limits.rs` (the table of docs/diagnostics.md) is
/// reached by a small input here and gives the code the table says; those
/// no test can reach cheaply (a 2 GiB file or unit) are listed with the
/// reason, and the rates with the limit they scale.
#[test]
fn every_limit_gives_its_code() {
    let unreachable = [
        ("MAX_FILE_LEN", "a 2 GiB file"),
        ("MAX_UNIT_TEXT", "2 GiB of preprocessed text"),
        (
            "MAX_LSP_MESSAGE",
            "a language-server message: lsp::an_oversized_message_ends_the_server",
        ),
        (
            "DEEP_MAX_TRIANGLES",
            "an operand of 200 000 triangles; check_cap as MAX_TRIANGLES",
        ),
    ];
    // Rates that scale another limit: reached with it.
    let rates = [
        ("UNIT_WORK_PER_BYTE", "MAX_UNIT_WORK"),
        ("EXPANDED_PER_BYTE", "MAX_TOTAL_EXPANDED"),
        ("BLOB_GRID_POINTS_PER_TRIANGLE", "MAX_BLOB_GRID_POINTS"),
        ("MAX_POLYGON_EDGE_PAIRS", "MAX_POLYGON_CROSSINGS"),
    ];
    let dir = fresh_dir("hardening_limits");
    let nest = |open: &str, close: &str, n: usize, inner: &str| {
        format!("{}{inner}{}", open.repeat(n), close.repeat(n))
    };
    let mut lists = String::new();
    for _ in 0..33 {
        lists.push_str("list\n");
    }
    lists.push_str("sphere 1 0 0 0\n");
    for _ in 0..33 {
        lists.push_str("end\n");
    }
    let mut nodes = String::from("name o0 sphere 1 0 0 0\n");
    for i in 1..8 {
        nodes.push_str(&format!(
            "name o{i} list {} end\n",
            format!("object o{} ", i - 1).repeat(10)
        ));
    }
    nodes.push_str("object o7\n");
    for i in 0..=201 {
        std::fs::write(
            dir.join(format!("inc{i}.ray")),
            format!("#include \"inc{}.ray\"\n", i + 1),
        )
        .expect("write");
    }
    std::fs::write(dir.join("empty.ray"), "").expect("write");
    let long = "x".repeat(10_000);
    let doubling: String = (1..=11)
        .map(|i| format!("#define B{i} B{} B{}\n", i - 1, i - 1))
        .collect();
    let crossings = tangled_nff(2500);
    let cases: Vec<(&str, &str, String, &[&str])> = vec![
        (
            "MAX_LINE_NUMBER",
            "a.ray",
            "# 4294967292\nsphere 1 0 0 0\n".into(),
            &["check"],
        ),
        (
            "MAX_INCLUDE_DEPTH",
            "a.ray",
            "#include \"inc0.ray\"\n".into(),
            &["check"],
        ),
        (
            "MAX_INCLUDES",
            "a.ray",
            "#include \"empty.ray\"\n".repeat(65_537),
            &["check"],
        ),
        (
            "MAX_CONDITION_DEPTH",
            "a.ray",
            format!("#if {}\n#endif\n", nest("(", ")", 300, "1")),
            &["check"],
        ),
        (
            "MAX_RUN_OUTPUT",
            "a.ray",
            format!("#define B0 {long}\n{doubling}B11\n"),
            &["check"],
        ),
        (
            "MAX_RUN_WORK",
            "a.ray",
            format!("#define f(x) x x\n{}\n", nest("f(", ")", 24, "1")),
            &["check"],
        ),
        (
            "MAX_UNIT_WORK",
            "a.ray",
            {
                let mut t: String = (0..15)
                    .map(|i| format!("#define m{i} m{} m{}\n", i + 1, i + 1))
                    .collect();
                t.push_str(&"m0\n".repeat(600));
                t
            },
            &["check"],
        ),
        (
            "MAX_TOTAL_EXPANDED",
            "a.ray",
            format!(
                "#define A {}\n{}",
                "sphere 1 0 0 0 ".repeat(250),
                "A A A A A A A A\n".repeat(2200)
            ),
            &["check"],
        ),
        (
            "MAX_ARG_DEPTH",
            "a.ray",
            format!("#define f(x) x\n{}\n", nest("f(", ")", 220, "1")),
            &["check"],
        ),
        (
            "MAX_EXPR_DEPTH",
            "a.ray",
            format!("sphere {} 0 0 0\n", nest("(", ")", 220, "1")),
            &["check"],
        ),
        (
            "MAX_EXPR_OPERATORS",
            "a.ray",
            format!("sphere ({}1) 0 0 0\n", "1+".repeat(1001)),
            &["check"],
        ),
        ("MAX_NESTING_HEIGHT", "a.ray", lists, &["check"]),
        (
            "MAX_TRIANGLES",
            "a.ray",
            "sphere 1 0 0 0\n".into(),
            &[
                "convert",
                "--tolerance",
                "1e-9",
                "a.ray",
                "a.obj",
                "--force",
            ],
        ),
        (
            "MAX_EXPORT_NODES",
            "a.ray",
            nodes,
            &["convert", "a.ray", "a.glb", "--force"],
        ),
        (
            "MAX_IMAGE_PIXELS",
            "a.ray",
            "sphere 1 0 0 0 texture image huge.mtv\n".into(),
            &["check"],
        ),
        (
            "MAX_MTV_HEADER_LINE",
            "a.ray",
            "sphere 1 0 0 0 texture image longhead.mtv\n".into(),
            &["check"],
        ),
        (
            "MAX_BLOB_GRID_POINTS",
            "a.ray",
            "blob 0.5 1 1 0 0 0 1 1 0.5 0 0\n".into(),
            &[
                "convert",
                "--tolerance",
                "1e-6",
                "--max-triangles",
                "1000000000",
                "a.ray",
                "a.obj",
                "--force",
            ],
        ),
        (
            "MAX_GLTF_NODE_DEPTH",
            "a.gltf",
            gltf_chain(301),
            &["convert", "a.gltf", "a.ray", "--force"],
        ),
        (
            "MAX_POLYGON_CROSSINGS",
            "a.nff",
            crossings,
            &["convert", "a.nff", "a.ray", "--force"],
        ),
    ];
    std::fs::write(dir.join("huge.mtv"), "16384 16384\n").expect("write");
    std::fs::write(
        dir.join("longhead.mtv"),
        format!("1 1{}\n\0\0\0", " ".repeat(5000)),
    )
    .expect("write");
    let mut reached: Vec<&str> = Vec::new();
    for (name, file, text, args) in &cases {
        std::fs::write(dir.join(file), text).expect("write");
        let limit = rayshade::limits::ALL
            .iter()
            .find(|l| l.name == *name)
            .unwrap_or_else(|| panic!("{name} is not in limits::ALL"));
        let mut all = vec![args[0], "--format", "json"];
        all.extend_from_slice(&args[1..]);
        if args.len() == 1 {
            all.push(file);
        }
        let run = run_in(&dir, &all);
        assert_no_panic(&run);
        let d = diagnostics(&run);
        assert!(
            d.iter().any(|d| d["code"] == limit.code.code),
            "{name} gives {}: {}",
            limit.code.code,
            run.stdout.chars().take(2000).collect::<String>()
        );
        reached.push(name);
    }
    for l in rayshade::limits::ALL {
        let covered = reached.contains(&l.name)
            || unreachable.iter().any(|(n, _)| *n == l.name)
            || rates
                .iter()
                .any(|(n, with)| *n == l.name && reached.contains(with));
        assert!(covered, "{} has no input reaching it", l.name);
    }
}

/// glTF documents the `gltf` crates trusted: each made `convert` panic
/// (exit 101), hang or exhaust memory. Each is now refused, or the part
/// that breaks the rules left out, with RS957 at its place.
#[test]
fn gltf_documents_the_crates_trusted() {
    let cases = [
        // A node that is its own child: convert and render hung.
        ("cycle.gltf", "node 0 is its own child"),
        (
            "cycle2.gltf",
            "node 0 is its own ancestor (a cycle through node 1)",
        ),
        // Twice its own child: 4 GB, then "memory allocation failed".
        ("double.gltf", "node 0 is its own child"),
        // Read whole: 4 GB.
        ("devzero.gltf", "`/dev/zero`: it is not a regular file"),
        // `unwrap()` on None in gltf::image.
        (
            "image_bad.gltf",
            "image 0: it has neither a `uri` nor a `bufferView`",
        ),
        ("image_view_nomime.gltf", "needs a `mimeType`"),
        // `unreachable!()` in gltf::mesh (indices and texture coordinates).
        (
            "prim_indices_bad.gltf",
            "indices must be a SCALAR of unsigned",
        ),
        ("texcoord_u32.gltf", "TEXCOORD_0 must be a VEC2"),
        ("tex_bad.gltf", "TEXCOORD_0 must be a VEC2"),
        // Index out of bounds in gltf_json's primitive_validate_hook.
        (
            "prim_noacc.gltf",
            "refers to an element the file does not have",
        ),
        // The size assertion of gltf::accessor::util.
        (
            "size_mismatch.gltf",
            "byteStride of 4, less than the 12 bytes",
        ),
        ("sparse_bad.gltf", "elements need 12 bytes of bufferView 1"),
        // Found by the fuzzer (`gltf` target): a `%` followed by a
        // character of several bytes in a buffer URI cut it in two in the
        // percent decoding, a panic.
        ("uri_percent_cut.gltf", "cannot read buffer 0's file"),
    ];
    let dir = fresh_dir("hardening_gltf");
    for (name, expected) in cases {
        std::fs::copy(input(&format!("gltf/{name}")), dir.join(name)).expect("copy");
        for out in ["out.ray", "out.obj"] {
            let run = run_in(&dir, &["convert", "--format", "json", name, out, "--force"]);
            assert_no_panic(&run);
            assert_eq!(run.status, 1, "{name}: {}", run.stdout);
            let d = diagnostics(&run);
            assert!(
                d.iter().any(|d| d["code"] == "RS957"
                    && d["message"].as_str().unwrap_or_default().contains(expected)),
                "{name}: {}",
                run.stdout
            );
        }
    }
    // A chain of 400 nodes: read 256 levels deep, the rest reported.
    std::fs::write(dir.join("deep.gltf"), gltf_chain(400)).expect("write");
    converts_saying(&dir, "deep.gltf", "out.ray", "more than 256 levels deep");
    // A buffer that is a pipe is refused before it is opened (opening it
    // would wait for a writer).
    let fifo = dir.join("fifo.bin");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        std::fs::write(
            dir.join("fifo.gltf"),
            r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"fifo.bin","byteLength":4}]}"#,
        )
        .expect("write");
        converts_saying(&dir, "fifo.gltf", "out.ray", "not a regular file");
    }
}
