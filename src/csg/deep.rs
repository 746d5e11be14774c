//! The Manifold machinery as a library for `rayshade lint --deep`: for
//! each CSG node, what the kernel says about each operand (status, genus,
//! signed volume, shells, open and misoriented edges) and whether the
//! result has coincident-surface slivers, with spans. The lint command
//! turns these findings into its own diagnostics; [`to_diagnostics`] gives
//! a ready-made rendering with the export codes.

use crate::diagnostic::{codes, Diagnostic, Diagnostics, Locator};
#[cfg(feature = "csg")]
use crate::proc::scene_mesh::{build, BuildOptions};
use crate::proc::tessellate::{Chord, Tolerance};
use crate::scene::{NodeId, Scene};
use crate::span::Span;

pub use crate::csg::{BoolOp, OperandReport, Rejection, Status};

/// How `lint --deep` tessellates and what it calls a sliver.
#[derive(Clone, Debug)]
pub struct DeepOptions {
    /// Coarser than export by default: the checks are about topology.
    pub tolerance: Tolerance,
    /// Time to evaluate animated transforms at (`None`: `starttime`).
    pub time: Option<f64>,
}

impl Default for DeepOptions {
    fn default() -> Self {
        DeepOptions {
            tolerance: Tolerance {
                chord: Chord::Relative(0.01),
                angle_degrees: 30.0,
                max_triangles: crate::limits::DEEP_MAX_TRIANGLES,
            },
            time: None,
        }
    }
}

/// One operand of a CSG node.
#[derive(Clone, Debug)]
pub struct OperandFinding {
    pub node: NodeId,
    pub span: Span,
    pub report: OperandReport,
}

/// A piece of a CSG result thinner than 1e-4 of the scene's size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sliver {
    pub thickness: f64,
    pub volume: f64,
    pub area: f64,
}

/// Everything known about one CSG node.
#[derive(Clone, Debug)]
pub struct CsgFinding {
    pub node: NodeId,
    pub span: Span,
    pub op: BoolOp,
    pub operands: [OperandFinding; 2],
    /// Whether the boolean ran (both operands usable).
    pub evaluated: bool,
    pub volume: f64,
    pub genus: i32,
    pub slivers: Vec<Sliver>,
}

/// Checks every CSG node reachable from the world (each node once, at its
/// first use). `None` when the crate was built without a kernel.
pub fn deep_check(scene: &Scene, options: &DeepOptions) -> Option<Vec<CsgFinding>> {
    #[cfg(feature = "csg")]
    {
        let k = crate::csg::manifold::ManifoldKernel;
        let bo = BuildOptions {
            tolerance: options.tolerance,
            time: options.time,
            csg_only: true,
            ..BuildOptions::default()
        };
        // The builder's own export diagnostics are not the linter's.
        let mut scratch = Diagnostics::new();
        let ms = build(scene, &bo, Some(&k), &mut scratch);
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::new();
        for r in ms.csg {
            if !seen.insert(r.node) {
                continue;
            }
            let operands = [0, 1].map(|i| OperandFinding {
                node: r.operand_nodes[i],
                span: scene.node(r.operand_nodes[i]).span,
                report: r.operands[i].clone(),
            });
            out.push(CsgFinding {
                node: r.node,
                span: r.span,
                op: r.op,
                operands,
                evaluated: r.evaluated,
                volume: r.volume,
                genus: r.genus,
                slivers: r
                    .slivers
                    .iter()
                    .map(|&(thickness, volume, area)| Sliver {
                        thickness,
                        volume,
                        area,
                    })
                    .collect(),
            });
        }
        Some(out)
    }
    #[cfg(not(feature = "csg"))]
    {
        let _ = (scene, options);
        None
    }
}

/// Diagnostics for findings: rejected operands (RS903) and slivers (RS913).
pub fn to_diagnostics(scene: &Scene, findings: &[CsgFinding]) -> Diagnostics {
    let loc = Locator::new(&scene.source.map);
    let mut diags = Diagnostics::new();
    for f in findings {
        for o in &f.operands {
            if let Some(rej) = &o.report.rejection {
                let d = Diagnostic::new(
                    codes::CSG_OPERAND_REJECTED,
                    format!(
                        "this CSG operand is not a closed, outward solid ({rej}; {} open edges, {} misoriented, {} shells, signed volume {:.6})",
                        o.report.edges.boundary,
                        o.report.edges.misoriented,
                        o.report.shells,
                        o.report.signed_volume
                    ),
                );
                let d = loc.label(
                    d,
                    o.span,
                    Some(format!("Manifold: {}", o.report.status.as_str())),
                );
                diags.push(loc.label(d, f.span, Some("in this CSG object".into())));
            }
        }
        for s in &f.slivers {
            let d = Diagnostic::new(
                codes::CSG_SLIVER,
                format!(
                    "the result of this CSG object has a piece {:.2e} thick (area {:.4}): coincident surfaces of its operands",
                    s.thickness, s.area
                ),
            )
            .with_help("move one of the coincident faces by a small amount");
            diags.push(loc.label(d, f.span, None));
        }
    }
    diags
}
