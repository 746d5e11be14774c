//! The node hierarchy of a glTF document as the specification requires it
//! (glTF 2.0 §3.5.3): a set of disjoint trees, each node the child of at
//! most one node, no node its own ancestor. A document is not trusted to
//! be one: a node that is its own child made the reader loop forever, and
//! a node listing the same child twice doubled at every level (4 GB from
//! 81 bytes). The edges that break the rule are dropped, each with its
//! problem, so the reader walks a forest: every node once.

/// A child link the reader leaves out, and why.
pub(super) struct Problem {
    pub message: String,
    /// gltf-json path of the value, for its span.
    pub path: String,
    pub label: &'static str,
}

/// The children of each node that form a forest (in the document's
/// order), and the links dropped to make it one.
pub(super) fn node_forest(children: &[Vec<usize>]) -> (Vec<Vec<usize>>, Vec<Problem>) {
    let n = children.len();
    let mut parent: Vec<Option<usize>> = vec![None; n];
    let mut kids: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut problems = Vec::new();
    for (p, list) in children.iter().enumerate() {
        for (k, &c) in list.iter().enumerate() {
            let path = format!("nodes[{p}].children[{k}]");
            if c >= n {
                // Reported by the validation already.
                continue;
            }
            if c == p {
                problems.push(Problem {
                    message: format!("node {p} is its own child; the link is left out"),
                    path,
                    label: "itself",
                });
            } else if let Some(first) = parent[c] {
                problems.push(Problem {
                    message: format!(
                        "node {c} is already a child of node {first} (a node has at most one parent); this link is left out"
                    ),
                    path,
                    label: "a second parent",
                });
            } else {
                parent[c] = Some(p);
                kids[p].push(c);
            }
        }
    }
    // With one parent each, a cycle is a loop of parent links: walk up
    // from each node, marking the path, and cut the link into the node
    // where the walk meets its own path.
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        OnPath,
        Done,
    }
    let mut mark = vec![Mark::New; n];
    let mut path = Vec::new();
    for start in 0..n {
        let mut v = start;
        loop {
            match mark[v] {
                Mark::Done => break,
                Mark::OnPath => {
                    // `v` is its own ancestor: cut it from its parent.
                    if let Some(p) = parent[v].take() {
                        let k = children[p].iter().position(|&c| c == v).unwrap_or(0);
                        kids[p].retain(|&c| c != v);
                        problems.push(Problem {
                            message: format!(
                                "node {v} is its own ancestor (a cycle through node {p}); the link is left out"
                            ),
                            path: format!("nodes[{p}].children[{k}]"),
                            label: "closes a cycle",
                        });
                    }
                    break;
                }
                Mark::New => {
                    mark[v] = Mark::OnPath;
                    path.push(v);
                    match parent[v] {
                        Some(p) => v = p,
                        None => break,
                    }
                }
            }
        }
        for &v in &path {
            mark[v] = Mark::Done;
        }
        path.clear();
    }
    (kids, problems)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk(kids: &[Vec<usize>], roots: &[usize]) -> usize {
        let mut stack = roots.to_vec();
        let mut seen = 0;
        while let Some(v) = stack.pop() {
            seen += 1;
            assert!(seen <= kids.len(), "a node visited twice");
            stack.extend(&kids[v]);
        }
        seen
    }

    #[test]
    fn cycles_and_second_parents_are_cut() {
        let (kids, p) = node_forest(&[vec![0]]);
        assert_eq!((kids, p.len()), (vec![vec![]], 1));
        let (kids, p) = node_forest(&[vec![0, 0]]);
        assert_eq!((kids, p.len()), (vec![vec![]], 2));
        // 0 → 1 → 2 → 0: one link cut, every node reached once from 0.
        let (kids, p) = node_forest(&[vec![1], vec![2], vec![0]]);
        assert_eq!(p.len(), 1);
        let roots: Vec<usize> = (0..3)
            .filter(|&v| !kids.iter().any(|k| k.contains(&v)))
            .collect();
        assert_eq!(walk(&kids, &roots), 3);
        // A diamond: 3 keeps its first parent.
        let (kids, p) = node_forest(&[vec![1, 2], vec![3], vec![3], vec![]]);
        assert_eq!(p.len(), 1);
        assert_eq!(kids[2], Vec::<usize>::new());
        assert_eq!(walk(&kids, &[0]), 4);
    }
}
