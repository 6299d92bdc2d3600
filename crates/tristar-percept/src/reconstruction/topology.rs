//! Mesh connectivity used by reconstruction: directed-edge maps, boundary loops, closedness, vertex rings.
//!
//! A face `[a, b, c]` owns the directed edges a→b, b→c and c→a. In a consistently oriented, edge-manifold mesh every
//! directed edge appears at most once; an edge whose reverse is missing is a **boundary** edge, and a mesh is
//! **closed** when it has none.

use std::collections::{BTreeSet, HashMap};

/// Every directed edge of `faces` with the number of faces that own it.
pub fn directed_edges(faces: &[[u32; 3]]) -> HashMap<(u32, u32), u32> {
    let mut m = HashMap::with_capacity(faces.len() * 3);
    for f in faces {
        for k in 0..3 {
            *m.entry((f[k], f[(k + 1) % 3])).or_insert(0) += 1;
        }
    }
    m
}

/// The directed boundary edges (owned by a face, reverse owned by none), sorted.
pub fn boundary_edges(faces: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let m = directed_edges(faces);
    let mut out: Vec<(u32, u32)> = m.keys().filter(|&&(a, b)| !m.contains_key(&(b, a))).copied().collect();
    out.sort_unstable();
    out
}

/// True when every directed edge is owned by exactly one face and its reverse by exactly one other: a closed,
/// consistently oriented, edge-manifold surface.
pub fn is_closed(faces: &[[u32; 3]]) -> bool {
    let m = directed_edges(faces);
    !faces.is_empty() && m.iter().all(|(&(a, b), &n)| n == 1 && m.get(&(b, a)) == Some(&1))
}

/// The boundary loops, each a simple cycle of vertices along directed boundary edges (the faces lie to the left of
/// a loop walked in this order, so a loop runs clockwise seen from outside around its hole). At a vertex where
/// several boundary loops meet (a pinch), the walk takes the smallest unused outgoing edge, and any return to a
/// vertex already on the walk closes a loop there, so every loop is simple and every boundary edge lies on exactly
/// one loop. An edge set that does not close (a non-manifold input) leaves its open chains out. Deterministic.
pub fn boundary_loops(faces: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let edges = boundary_edges(faces);
    let mut out_edges: HashMap<u32, BTreeSet<u32>> = HashMap::new();
    for &(a, b) in &edges {
        out_edges.entry(a).or_default().insert(b);
    }
    let mut take = |v: u32| -> Option<u32> {
        let s = out_edges.get_mut(&v)?;
        let n = s.iter().next().copied()?;
        s.remove(&n);
        Some(n)
    };
    let mut loops = Vec::new();
    for &(a0, _) in &edges {
        // walk from a0 while it has unused outgoing boundary edges
        loop {
            let mut path: Vec<u32> = vec![a0];
            let mut pos: HashMap<u32, usize> = HashMap::from([(a0, 0)]);
            let Some(mut b) = take(a0) else { break };
            loop {
                if let Some(&k) = pos.get(&b) {
                    // closed a simple loop path[k..]
                    let lp: Vec<u32> = path.drain(k..).collect();
                    for v in &lp {
                        pos.remove(v);
                    }
                    loops.push(lp);
                    path.push(b);
                    pos.insert(b, path.len() - 1);
                    if path.len() == 1 && b == a0 {
                        break;
                    }
                } else {
                    pos.insert(b, path.len());
                    path.push(b);
                }
                match take(b) {
                    Some(n) => b = n,
                    None => break, // an open chain: left out
                }
            }
        }
    }
    loops
}

/// The sorted, de-duplicated neighbours of every vertex (over `n` vertices).
pub fn vertex_rings(n: usize, faces: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut r: Vec<Vec<u32>> = vec![Vec::new(); n];
    for f in faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            r[a as usize].push(b);
            r[b as usize].push(a);
        }
    }
    for v in &mut r {
        v.sort_unstable();
        v.dedup();
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tetrahedron with outward faces.
    const TET: [[u32; 3]; 4] = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]];

    #[test]
    fn tetrahedron_is_closed_and_open_one_is_not() {
        assert!(is_closed(&TET));
        assert!(boundary_loops(&TET).is_empty());
        let open = &TET[1..];
        assert!(!is_closed(open));
        let loops = boundary_loops(open);
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].len(), 3);
        // a flipped face breaks orientation consistency
        let mut flipped = TET;
        flipped[0] = [0, 1, 2];
        assert!(!is_closed(&flipped));
    }

    #[test]
    fn two_holes_pinched_at_a_vertex_give_two_simple_loops() {
        // a fan of 6 triangles around vertex 0 with two opposite triangles removed: vertex 0 is on two loops
        let fan: Vec<[u32; 3]> = (0..6).map(|i| [0, 1 + i, 1 + (i + 1) % 6]).collect();
        let cut: Vec<[u32; 3]> = fan.iter().enumerate().filter(|(i, _)| *i != 0 && *i != 3).map(|(_, f)| *f).collect();
        let loops = boundary_loops(&cut);
        let total: usize = loops.iter().map(|l| l.len()).sum();
        assert_eq!(total, boundary_edges(&cut).len());
        for l in &loops {
            let mut s = l.clone();
            s.sort_unstable();
            s.dedup();
            assert_eq!(s.len(), l.len(), "loop {l:?} is not simple");
        }
        assert!(loops.len() >= 2);
    }

    #[test]
    fn rings_are_symmetric() {
        let r = vertex_rings(4, &TET);
        for (v, ring) in r.iter().enumerate() {
            assert_eq!(ring.len(), 3);
            for &u in ring {
                assert!(r[u as usize].contains(&(v as u32)));
            }
        }
    }
}
