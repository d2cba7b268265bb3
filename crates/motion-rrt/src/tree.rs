//! A search tree with flat, contiguous storage: node `i` occupies
//! `points[i * dof .. (i + 1) * dof]`. Nearest-neighbour queries are a linear scan over
//! that one slice, which for the few hundred nodes RRT-Connect grows on typical
//! problems beats any index structure (no pointer chasing, vectorisable inner loop).

/// Parent index of a root.
pub(crate) const ROOT: u32 = u32::MAX;

/// A tree of joint configurations.
#[derive(Debug, Clone, Default)]
pub(crate) struct Tree {
    dof: usize,
    points: Vec<f64>,
    parents: Vec<u32>,
    /// Per node: its dynamic-domain radius (`+inf`: unbounded).
    radii: Vec<f64>,
}

impl Tree {
    /// Empties the tree for configurations of `dof` joints, keeping its memory.
    pub(crate) fn reset(&mut self, dof: usize) {
        self.dof = dof;
        self.points.clear();
        self.parents.clear();
        self.radii.clear();
    }

    /// Reserves memory for `n` more nodes.
    pub(crate) fn reserve(&mut self, n: usize) {
        self.points.reserve(n * self.dof);
        self.parents.reserve(n);
        self.radii.reserve(n);
    }

    /// Number of nodes.
    pub(crate) fn len(&self) -> usize {
        self.parents.len()
    }

    /// Adds `q` with parent `parent` (or [`ROOT`]); returns its index.
    pub(crate) fn push(&mut self, q: &[f64], parent: u32) -> u32 {
        debug_assert_eq!(q.len(), self.dof);
        self.points.extend_from_slice(q);
        self.parents.push(parent);
        self.radii.push(f64::INFINITY);
        (self.parents.len() - 1) as u32
    }

    /// The configuration of node `i`.
    pub(crate) fn point(&self, i: u32) -> &[f64] {
        let i = i as usize * self.dof;
        &self.points[i..i + self.dof]
    }

    /// The dynamic-domain radius of node `i` (`+inf` until an extension from it failed).
    pub(crate) fn radius(&self, i: u32) -> f64 {
        self.radii[i as usize]
    }

    /// Sets the dynamic-domain radius of node `i`.
    pub(crate) fn set_radius(&mut self, i: u32, r: f64) {
        self.radii[i as usize] = r;
    }

    /// The parent of node `i` ([`ROOT`] for a root).
    pub(crate) fn parent(&self, i: u32) -> u32 {
        self.parents[i as usize]
    }

    /// Index of the node nearest to `q` (Euclidean) and the squared distance.
    /// The tree must not be empty.
    pub(crate) fn nearest(&self, q: &[f64]) -> (u32, f64) {
        match self.dof {
            2 => self.nearest_fixed::<2>(q),
            3 => self.nearest_fixed::<3>(q),
            6 => self.nearest_fixed::<6>(q),
            7 => self.nearest_fixed::<7>(q),
            _ => self.nearest_dyn(q),
        }
    }

    fn nearest_fixed<const N: usize>(&self, q: &[f64]) -> (u32, f64) {
        let mut target = [0.0; N];
        target.copy_from_slice(&q[..N]);
        let mut best = (0u32, f64::INFINITY);
        for (i, p) in self.points.chunks_exact(N).enumerate() {
            let mut d = 0.0;
            for k in 0..N {
                let e = p[k] - target[k];
                d += e * e;
            }
            if d < best.1 {
                best = (i as u32, d);
            }
        }
        best
    }

    fn nearest_dyn(&self, q: &[f64]) -> (u32, f64) {
        let mut best = (0u32, f64::INFINITY);
        for (i, p) in self.points.chunks_exact(self.dof.max(1)).enumerate() {
            let d: f64 = p.iter().zip(q).map(|(a, b)| (a - b) * (a - b)).sum();
            if d < best.1 {
                best = (i as u32, d);
            }
        }
        best
    }

    /// Appends the configurations from node `i` up to its root (inclusive) to `out`,
    /// and returns the root's index.
    pub(crate) fn trace(&self, mut i: u32, out: &mut Vec<Vec<f64>>) -> u32 {
        loop {
            out.push(self.point(i).to_vec());
            let p = self.parent(i);
            if p == ROOT {
                return i;
            }
            i = p;
        }
    }
}

/// The path through two trees joined at a connection: `node_a` of tree `a` meets
/// `node_b` of tree `b`. Returns the path from the start tree's root to the goal tree's
/// root (the connection node once) and the goal tree's root index.
pub(crate) fn joined_path(
    a: &Tree,
    node_a: u32,
    b: &Tree,
    node_b: u32,
    a_is_start: bool,
) -> (Vec<Vec<f64>>, u32) {
    let (st, si, gt, gi) = if a_is_start {
        (a, node_a, b, node_b)
    } else {
        (b, node_b, a, node_a)
    };
    let mut path = Vec::new();
    st.trace(si, &mut path);
    path.reverse();
    let mut rest = Vec::new();
    let root = gt.trace(gi, &mut rest);
    // The connection node appears in both trees: keep one copy.
    path.extend(rest.into_iter().skip(1));
    (path, root)
}

/// Squared Euclidean distance.
pub(crate) fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_matches_brute_force_for_every_dimension() {
        for dof in [1usize, 2, 3, 4, 6, 7, 9] {
            let mut t = Tree::default();
            t.reset(dof);
            let mut x = 0.37f64;
            let mut next = || {
                x = (x * 9301.0 + 49297.0) % 233280.0;
                x / 233280.0
            };
            let pts: Vec<Vec<f64>> = (0..50)
                .map(|_| (0..dof).map(|_| next()).collect())
                .collect();
            for p in &pts {
                t.push(p, ROOT);
            }
            let q: Vec<f64> = (0..dof).map(|_| next()).collect();
            let (i, d) = t.nearest(&q);
            let (bi, bd) = pts
                .iter()
                .enumerate()
                .map(|(i, p)| (i, dist2(p, &q)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((0, 0.0));
            assert_eq!(i as usize, bi, "dof {dof}");
            assert!((d - bd).abs() < 1e-15);
        }
    }

    #[test]
    fn trace_walks_to_the_root() {
        let mut t = Tree::default();
        t.reset(1);
        let r = t.push(&[0.0], ROOT);
        let a = t.push(&[1.0], r);
        let b = t.push(&[2.0], a);
        let mut out = Vec::new();
        assert_eq!(t.trace(b, &mut out), r);
        assert_eq!(out, vec![vec![2.0], vec![1.0], vec![0.0]]);
    }
}
