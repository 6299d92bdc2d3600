//! The Boykov–Kolmogorov max-flow (Boykov & Kolmogorov 2004, "An experimental comparison of min-cut/max-flow
//! algorithms for energy minimization in vision"): two search trees grown from the terminals, augmentation along
//! the path where they meet, and adoption of the orphans the augmentation cuts off. It is the max-flow CGAL's
//! alpha-expansion uses by default, and on the face graphs of the segmentation (every node with a terminal arc,
//! short paths) it is far faster than Dinic's algorithm. Written from the paper.

use std::collections::VecDeque;

const NONE: u32 = u32::MAX;
const TERMINAL: u32 = u32::MAX - 1;
const ORPHAN: u32 = u32::MAX - 2;

#[derive(Clone, Copy)]
struct Node {
    first: u32,
    /// The arc to the parent in the search tree, or NONE (free), TERMINAL, ORPHAN.
    parent: u32,
    /// Residual terminal capacity: > 0 from the source, < 0 to the sink.
    tr_cap: f64,
    ts: u32,
    dist: u32,
    is_sink: bool,
    active: bool,
}

#[derive(Clone, Copy)]
struct Arc {
    head: u32,
    next: u32,
    r_cap: f64,
}

/// A graph with terminal capacities per node and pairs of arcs between nodes; [`Self::max_flow`] then
/// [`Self::is_source`] give a minimum s–t cut.
pub struct BkGraph {
    nodes: Vec<Node>,
    arcs: Vec<Arc>,
    flow: f64,
    active: VecDeque<u32>,
    orphans: VecDeque<u32>,
    time: u32,
}

impl BkGraph {
    /// `n` nodes, no arcs, no terminal capacity.
    pub fn new(n: usize) -> Self {
        let node = Node { first: NONE, parent: NONE, tr_cap: 0.0, ts: 0, dist: 0, is_sink: false, active: false };
        Self {
            nodes: vec![node; n],
            arcs: Vec::new(),
            flow: 0.0,
            active: VecDeque::new(),
            orphans: VecDeque::new(),
            time: 0,
        }
    }

    /// Clears to `n` nodes with no arcs, keeping the allocations.
    pub fn reset(&mut self, n: usize) {
        let node = Node { first: NONE, parent: NONE, tr_cap: 0.0, ts: 0, dist: 0, is_sink: false, active: false };
        self.nodes.clear();
        self.nodes.resize(n, node);
        self.arcs.clear();
        self.flow = 0.0;
        self.active.clear();
        self.orphans.clear();
        self.time = 0;
    }

    /// Adds capacity from the source to `i` and from `i` to the sink.
    pub fn add_tweights(&mut self, i: usize, source: f64, sink: f64) {
        let d = self.nodes[i].tr_cap;
        let (s, t) = (source.max(0.0) + d.max(0.0), sink.max(0.0) + (-d).max(0.0));
        self.flow += s.min(t);
        self.nodes[i].tr_cap = s - t;
    }

    /// An arc `i → j` of capacity `cap` and `j → i` of capacity `rev`.
    pub fn add_edge(&mut self, i: usize, j: usize, cap: f64, rev: f64) {
        let a = self.arcs.len() as u32;
        self.arcs.push(Arc { head: j as u32, next: self.nodes[i].first, r_cap: cap.max(0.0) });
        self.nodes[i].first = a;
        self.arcs.push(Arc { head: i as u32, next: self.nodes[j].first, r_cap: rev.max(0.0) });
        self.nodes[j].first = a + 1;
    }

    fn set_active(&mut self, i: u32) {
        let n = &mut self.nodes[i as usize];
        if !n.active {
            n.active = true;
            self.active.push_back(i);
        }
    }

    fn next_active(&mut self) -> Option<u32> {
        while let Some(i) = self.active.pop_front() {
            self.nodes[i as usize].active = false;
            if self.nodes[i as usize].parent != NONE {
                return Some(i);
            }
        }
        None
    }

    /// The maximum flow value.
    pub fn max_flow(&mut self) -> f64 {
        // Paths of length three first, source → i → j → sink, in one pass over the arcs: on the segmentation's
        // graphs (every node tied to a terminal) they carry much of the flow, and pushing them here is cheaper
        // than finding them by growing the trees.
        for i in 0..self.nodes.len() {
            let mut a = self.nodes[i].first;
            while a != NONE && self.nodes[i].tr_cap > 0.0 {
                let arc = self.arcs[a as usize];
                let j = arc.head as usize;
                if arc.r_cap > 0.0 && self.nodes[j].tr_cap < 0.0 {
                    let b = self.nodes[i].tr_cap.min(arc.r_cap).min(-self.nodes[j].tr_cap);
                    self.nodes[i].tr_cap -= b;
                    self.nodes[j].tr_cap += b;
                    self.arcs[a as usize].r_cap -= b;
                    self.arcs[(a ^ 1) as usize].r_cap += b;
                    self.flow += b;
                }
                a = arc.next;
            }
        }
        for i in 0..self.nodes.len() {
            let n = &mut self.nodes[i];
            if n.tr_cap != 0.0 {
                n.is_sink = n.tr_cap < 0.0;
                n.parent = TERMINAL;
                n.ts = 0;
                n.dist = 1;
                self.set_active(i as u32);
            }
        }
        let mut current: Option<u32> = None;
        loop {
            let i = match current.take() {
                Some(i) if self.nodes[i as usize].parent != NONE => i,
                _ => match self.next_active() {
                    Some(i) => i,
                    None => break,
                },
            };
            let found = self.grow(i);
            self.time += 1;
            if let Some(a) = found {
                // Keep growing from i after this augmentation.
                current = Some(i);
                self.augment(a);
                while let Some(o) = self.orphans.pop_front() {
                    if self.nodes[o as usize].is_sink {
                        self.adopt_sink(o);
                    } else {
                        self.adopt_source(o);
                    }
                }
            }
        }
        self.flow
    }

    /// Grows the tree of `i` over its free neighbours; returns an arc from the source tree to the sink tree.
    fn grow(&mut self, i: u32) -> Option<u32> {
        let ni = self.nodes[i as usize];
        let mut a = ni.first;
        while a != NONE {
            let arc = self.arcs[a as usize];
            let cap = if ni.is_sink { self.arcs[(a ^ 1) as usize].r_cap } else { arc.r_cap };
            if cap > 0.0 {
                let j = arc.head as usize;
                let nj = self.nodes[j];
                if nj.parent == NONE {
                    let n = &mut self.nodes[j];
                    n.is_sink = ni.is_sink;
                    n.parent = a ^ 1;
                    n.ts = ni.ts;
                    n.dist = ni.dist + 1;
                    self.set_active(j as u32);
                } else if nj.is_sink != ni.is_sink {
                    return Some(if ni.is_sink { a ^ 1 } else { a });
                } else if nj.ts <= ni.ts && nj.dist > ni.dist {
                    // A shorter path to the terminal (the paper's distance heuristic).
                    let n = &mut self.nodes[j];
                    n.parent = a ^ 1;
                    n.ts = ni.ts;
                    n.dist = ni.dist + 1;
                }
            }
            a = arc.next;
        }
        None
    }

    fn set_orphan(&mut self, i: u32) {
        self.nodes[i as usize].parent = ORPHAN;
        self.orphans.push_back(i);
    }

    /// Pushes the bottleneck along source → ... → tail(mid) → head(mid) → ... → sink.
    fn augment(&mut self, mid: u32) {
        let mut b = self.arcs[mid as usize].r_cap;
        // Source side.
        let mut i = self.arcs[(mid ^ 1) as usize].head;
        loop {
            let a = self.nodes[i as usize].parent;
            if a == TERMINAL {
                break;
            }
            b = b.min(self.arcs[(a ^ 1) as usize].r_cap);
            i = self.arcs[a as usize].head;
        }
        b = b.min(self.nodes[i as usize].tr_cap);
        // Sink side.
        let mut i = self.arcs[mid as usize].head;
        loop {
            let a = self.nodes[i as usize].parent;
            if a == TERMINAL {
                break;
            }
            b = b.min(self.arcs[a as usize].r_cap);
            i = self.arcs[a as usize].head;
        }
        b = b.min(-self.nodes[i as usize].tr_cap);

        self.arcs[(mid ^ 1) as usize].r_cap += b;
        self.arcs[mid as usize].r_cap -= b;
        let mut i = self.arcs[(mid ^ 1) as usize].head;
        loop {
            let a = self.nodes[i as usize].parent;
            if a == TERMINAL {
                break;
            }
            self.arcs[a as usize].r_cap += b;
            self.arcs[(a ^ 1) as usize].r_cap -= b;
            if self.arcs[(a ^ 1) as usize].r_cap <= 0.0 {
                self.set_orphan(i);
            }
            i = self.arcs[a as usize].head;
        }
        self.nodes[i as usize].tr_cap -= b;
        if self.nodes[i as usize].tr_cap <= 0.0 {
            self.set_orphan(i);
        }
        let mut i = self.arcs[mid as usize].head;
        loop {
            let a = self.nodes[i as usize].parent;
            if a == TERMINAL {
                break;
            }
            self.arcs[(a ^ 1) as usize].r_cap += b;
            self.arcs[a as usize].r_cap -= b;
            if self.arcs[a as usize].r_cap <= 0.0 {
                self.set_orphan(i);
            }
            i = self.arcs[a as usize].head;
        }
        self.nodes[i as usize].tr_cap += b;
        if self.nodes[i as usize].tr_cap >= 0.0 {
            self.set_orphan(i);
        }
        self.flow += b;
    }

    /// The distance of `j` to its terminal through valid parents, or None when its path ends at an orphan;
    /// marks the path with the current time.
    fn origin(&mut self, j: u32) -> Option<u32> {
        let mut d = 0u32;
        let mut k = j;
        loop {
            let nk = self.nodes[k as usize];
            if nk.ts == self.time {
                d += nk.dist;
                break;
            }
            let a = nk.parent;
            d += 1;
            if a == TERMINAL {
                let n = &mut self.nodes[k as usize];
                n.ts = self.time;
                n.dist = 1;
                break;
            }
            if a == ORPHAN || a == NONE {
                return None;
            }
            k = self.arcs[a as usize].head;
        }
        let mut k = j;
        let mut dd = d;
        while self.nodes[k as usize].ts != self.time {
            let n = &mut self.nodes[k as usize];
            n.ts = self.time;
            n.dist = dd;
            dd -= 1;
            k = self.arcs[n.parent as usize].head;
        }
        Some(d)
    }

    fn adopt_source(&mut self, i: u32) {
        self.adopt(i, false);
    }

    fn adopt_sink(&mut self, i: u32) {
        self.adopt(i, true);
    }

    /// Finds `i` a new parent in its tree, or frees it and orphans its children.
    fn adopt(&mut self, i: u32, sink: bool) {
        let mut best = NONE;
        let mut d_min = u32::MAX;
        let mut a = self.nodes[i as usize].first;
        while a != NONE {
            let arc = self.arcs[a as usize];
            // Source tree: flow j → i must be possible (the sister's capacity); sink tree: i → j.
            let cap = if sink { arc.r_cap } else { self.arcs[(a ^ 1) as usize].r_cap };
            if cap > 0.0 {
                let j = arc.head;
                let nj = self.nodes[j as usize];
                if nj.is_sink == sink
                    && nj.parent != NONE
                    && let Some(d) = self.origin(j)
                    && d < d_min
                {
                    best = a;
                    d_min = d;
                }
            }
            a = arc.next;
        }
        if best != NONE {
            let n = &mut self.nodes[i as usize];
            n.parent = best;
            n.ts = self.time;
            n.dist = d_min + 1;
            return;
        }
        // No parent: i becomes free; its neighbours in the tree may grow into it again, its children are orphans.
        let mut a = self.nodes[i as usize].first;
        while a != NONE {
            let arc = self.arcs[a as usize];
            let j = arc.head;
            let nj = self.nodes[j as usize];
            if nj.is_sink == sink && nj.parent != NONE {
                let cap = if sink { arc.r_cap } else { self.arcs[(a ^ 1) as usize].r_cap };
                if cap > 0.0 {
                    self.set_active(j);
                }
                if nj.parent != TERMINAL && nj.parent != ORPHAN && self.arcs[nj.parent as usize].head == i {
                    self.set_orphan(j);
                }
            }
            a = arc.next;
        }
        self.nodes[i as usize].parent = NONE;
    }

    /// After [`Self::max_flow`]: true when `i` is on the source side of the minimum cut (in the source tree; free
    /// nodes count to the sink side).
    pub fn is_source(&self, i: usize) -> bool {
        let n = &self.nodes[i];
        n.parent != NONE && !n.is_sink
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segmentation::graphcut::FlowGraph;
    use rand::{Rng, SeedableRng};

    #[test]
    fn agrees_with_dinic_on_random_graphs() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for trial in 0..300 {
            let n = rng.random_range(2..40);
            let (s, t) = (n, n + 1);
            let mut d = FlowGraph::new(n + 2);
            let mut b = BkGraph::new(n);
            let mut term = Vec::new();
            let mut arcs = Vec::new();
            for i in 0..n {
                let (cs, ct) = (rng.random_range(0.0..3.0f64), rng.random_range(0.0..3.0f64));
                let (cs, ct) = if rng.random_bool(0.3) { (cs, 0.0) } else { (cs, ct) };
                d.add_edge(s, i, cs, 0.0);
                d.add_edge(i, t, ct, 0.0);
                b.add_tweights(i, cs, ct);
                term.push((cs, ct));
            }
            for _ in 0..rng.random_range(0..4 * n) {
                let (i, j) = (rng.random_range(0..n), rng.random_range(0..n));
                if i == j {
                    continue;
                }
                let (c, r) = (rng.random_range(0.0..2.0f64), if rng.random_bool(0.5) { 0.0 } else { 1.0 });
                d.add_edge(i, j, c, r);
                b.add_edge(i, j, c, r);
                arcs.push((i, j, c, r));
            }
            let fd = d.max_flow(s, t);
            let fb = b.max_flow();
            assert!((fd - fb).abs() < 1e-9 * (1.0 + fd), "trial {trial}: dinic {fd}, bk {fb}");
            // The cut BK reports costs the max flow.
            let src: Vec<bool> = (0..n).map(|i| b.is_source(i)).collect();
            let mut cut = 0.0;
            for i in 0..n {
                cut += if src[i] { term[i].1 } else { term[i].0 };
            }
            for &(i, j, c, r) in &arcs {
                if src[i] && !src[j] {
                    cut += c;
                }
                if src[j] && !src[i] {
                    cut += r;
                }
            }
            assert!((cut - fb).abs() < 1e-9 * (1.0 + fb), "trial {trial}: cut {cut}, flow {fb}");
        }
    }
}
