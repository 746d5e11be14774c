//! The nodes pass: the mesh scene's tree, one glTF node per node, with its
//! local transform as translation, rotation and scale.

use glam::{DQuat, DVec3};
use gltf_json as json;

use super::{f3, quat, Doc};
use crate::proc::bounds::decompose_trs;
use crate::proc::scene_mesh::MeshScene;

/// Writes the nodes, children before parents (indices are assigned first),
/// and returns the roots of the tree.
pub(super) fn write_nodes(
    doc: &mut Doc,
    ms: &MeshScene,
    mesh_index: &[Option<json::Index<json::Mesh>>],
) -> Vec<json::Index<json::Node>> {
    let base = doc.root.nodes.len() as u32;
    for n in &ms.nodes {
        let mut node = json::Node {
            name: Some(match &n.name {
                Some(name) => name.clone(),
                None => n.label.clone(),
            }),
            ..Default::default()
        };
        if let Some(trs) = decompose_trs(&n.local) {
            if trs.translation != DVec3::ZERO {
                node.translation = Some(f3(trs.translation));
            }
            if trs.rotation.angle_between(DQuat::IDENTITY) > 1e-12 {
                node.rotation = Some(quat(trs.rotation));
            }
            if trs.scale != DVec3::ONE {
                node.scale = Some(f3(trs.scale));
            }
        }
        if let Some(m) = n.mesh {
            node.mesh = mesh_index[m as usize];
        }
        if !n.children.is_empty() {
            node.children = Some(
                n.children
                    .iter()
                    .map(|&c| json::Index::new(base + c))
                    .collect(),
            );
        }
        node.extras = super::native::node_extras(ms, n);
        doc.root.push(node);
    }
    ms.roots
        .iter()
        .map(|&r| json::Index::new(base + r))
        .collect()
}
