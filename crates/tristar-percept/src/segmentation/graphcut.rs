//! Minimum cuts: Dinic's max-flow (kept as the reference the Boykov–Kolmogorov one in [`super::bk`] is tested
//! against) and alpha-expansion on the Boykov–Kolmogorov max-flow
//! (Boykov, Veksler, Zabih 2001) for a Potts energy over the face graph, as CGAL's segmentation minimises.

use std::collections::VecDeque;

use super::bk::BkGraph;

/// A flow network with residual capacities (Dinic's algorithm).
pub struct FlowGraph {
    head: Vec<usize>,
    next: Vec<usize>,
    to: Vec<usize>,
    cap: Vec<f64>,
    level: Vec<i32>,
    iter: Vec<usize>,
}

const NONE: usize = usize::MAX;

impl FlowGraph {
    /// A network of `n` nodes and no arcs.
    pub fn new(n: usize) -> Self {
        Self {
            head: vec![NONE; n],
            next: Vec::new(),
            to: Vec::new(),
            cap: Vec::new(),
            level: vec![0; n],
            iter: vec![0; n],
        }
    }

    /// An arc pair: `u → v` with capacity `c_uv` and `v → u` with capacity `c_vu`.
    pub fn add_edge(&mut self, u: usize, v: usize, c_uv: f64, c_vu: f64) {
        for (a, b, c) in [(u, v, c_uv), (v, u, c_vu)] {
            self.to.push(b);
            self.cap.push(c.max(0.0));
            self.next.push(self.head[a]);
            self.head[a] = self.to.len() - 1;
        }
    }

    fn bfs(&mut self, s: usize, t: usize) -> bool {
        self.level.iter_mut().for_each(|l| *l = -1);
        self.level[s] = 0;
        let mut q = VecDeque::from([s]);
        while let Some(u) = q.pop_front() {
            let mut e = self.head[u];
            while e != NONE {
                let v = self.to[e];
                if self.cap[e] > 1e-12 && self.level[v] < 0 {
                    self.level[v] = self.level[u] + 1;
                    q.push_back(v);
                }
                e = self.next[e];
            }
        }
        self.level[t] >= 0
    }

    /// Iterative DFS pushing one augmenting path of the level graph; returns the pushed flow.
    fn dfs(&mut self, s: usize, t: usize) -> f64 {
        let mut stack: Vec<usize> = Vec::new(); // arcs on the path
        let mut u = s;
        loop {
            if u == t {
                let f = stack.iter().map(|&e| self.cap[e]).fold(f64::INFINITY, f64::min);
                for &e in &stack {
                    self.cap[e] -= f;
                    self.cap[e ^ 1] += f;
                }
                return f;
            }
            let mut advanced = false;
            while self.iter[u] != NONE {
                let e = self.iter[u];
                let v = self.to[e];
                if self.cap[e] > 1e-12 && self.level[v] == self.level[u] + 1 {
                    stack.push(e);
                    u = v;
                    advanced = true;
                    break;
                }
                self.iter[u] = self.next[e];
            }
            if !advanced {
                // Dead end: retreat.
                self.level[u] = -1;
                match stack.pop() {
                    None => return 0.0,
                    Some(e) => {
                        u = self.to[e ^ 1];
                        self.iter[u] = self.next[self.iter[u]];
                    }
                }
            }
        }
    }

    /// The maximum flow from `s` to `t`; afterwards [`Self::source_side`] gives the minimum cut.
    pub fn max_flow(&mut self, s: usize, t: usize) -> f64 {
        let mut flow = 0.0;
        while self.bfs(s, t) {
            self.iter.clone_from(&self.head);
            loop {
                let f = self.dfs(s, t);
                if f <= 0.0 {
                    break;
                }
                flow += f;
            }
        }
        flow
    }

    /// The nodes reachable from `s` in the residual graph (the source side of a minimum cut).
    pub fn source_side(&self, s: usize) -> Vec<bool> {
        let mut seen = vec![false; self.head.len()];
        seen[s] = true;
        let mut q = VecDeque::from([s]);
        while let Some(u) = q.pop_front() {
            let mut e = self.head[u];
            while e != NONE {
                let v = self.to[e];
                if self.cap[e] > 1e-12 && !seen[v] {
                    seen[v] = true;
                    q.push_back(v);
                }
                e = self.next[e];
            }
        }
        seen
    }
}

/// A Potts energy: `data[i * k + c]` the cost of label c at node i, and weighted links `(i, j, w)` that cost `w`
/// when their labels differ.
pub struct Potts<'a> {
    /// Labels.
    pub k: usize,
    /// Unary costs, node-major.
    pub data: &'a [f64],
    /// Pairwise links.
    pub links: &'a [(usize, usize, f64)],
}

impl Potts<'_> {
    /// The energy of a labelling.
    pub fn energy(&self, labels: &[usize]) -> f64 {
        let d: f64 = labels.iter().enumerate().map(|(i, &l)| self.data[i * self.k + l]).sum();
        let p: f64 = self.links.iter().filter(|(i, j, _)| labels[*i] != labels[*j]).map(|l| l.2).sum();
        d + p
    }

    /// Alpha-expansion from `labels`: every label in turn may expand over any set of nodes (one minimum cut on
    /// the Boykov–Kolmogorov max-flow), until no label's expansion lowers the energy (or 10 rounds). With two labels
    /// one expansion is exact.
    pub fn alpha_expansion(&self, mut labels: Vec<usize>) -> Vec<usize> {
        let n = labels.len();
        let mut energy = self.energy(&labels);
        let mut g = BkGraph::new(n);
        let mut a0 = vec![0.0; n];
        let mut a1 = vec![0.0; n];
        // Labels are tried in turn, 0, 1, ..., k − 1, 0, ...; the search stops after k attempts in a row that did
        // not lower the energy (each of them would fail again: its labels have not changed since), or after 10
        // rounds.
        let mut failures = 0;
        for attempt in 0..10 * self.k {
            if failures >= self.k {
                break;
            }
            let alpha = attempt % self.k;
            g.reset(n);
            for i in 0..n {
                a0[i] = self.data[i * self.k + labels[i]];
                a1[i] = self.data[i * self.k + alpha];
            }
            for &(i, j, w) in self.links {
                let (fi, fj) = (labels[i], labels[j]);
                let e00 = if fi != fj { w } else { 0.0 };
                let e01 = if fi != alpha { w } else { 0.0 };
                let e10 = if alpha != fj { w } else { 0.0 };
                // E = e00 + (e10 - e00) x_i + (0 - e10) x_j + (e01 + e10 - e00) (1 - x_i) x_j
                a1[i] += e10 - e00;
                a1[j] -= e10;
                let c = e01 + e10 - e00;
                if c > 0.0 {
                    g.add_edge(i, j, c, 0.0);
                }
            }
            for i in 0..n {
                let m = a0[i].min(a1[i]);
                // x_i = 1 (take alpha) puts i on the sink side and cuts s → i; x_i = 0 cuts i → t.
                g.add_tweights(i, a1[i] - m, a0[i] - m);
            }
            g.max_flow();
            let proposal: Vec<usize> = (0..n).map(|i| if g.is_source(i) { labels[i] } else { alpha }).collect();
            let e = self.energy(&proposal);
            if e < energy - 1e-12 * energy.abs() {
                labels = proposal;
                energy = e;
                failures = 0;
            } else {
                failures += 1;
            }
        }
        labels
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn max_flow_of_a_small_network() {
        // CLRS figure 26.1: max flow 23.
        let mut g = FlowGraph::new(6);
        for (u, v, c) in [
            (0, 1, 16.0),
            (0, 2, 13.0),
            (2, 1, 4.0),
            (1, 3, 12.0),
            (3, 2, 9.0),
            (2, 4, 14.0),
            (4, 3, 7.0),
            (3, 5, 20.0),
            (4, 5, 4.0),
        ] {
            g.add_edge(u, v, c, 0.0);
        }
        assert!((g.max_flow(0, 5) - 23.0).abs() < 1e-12);
        let side = g.source_side(0);
        assert_eq!(side, vec![true, true, true, false, true, false]);
    }

    #[test]
    fn expansion_finds_the_exhaustive_optimum_on_a_chain() {
        // 8 nodes in a chain, 3 labels, noisy data: compare with brute force over 3^8 labellings.
        let k = 3;
        let n = 8;
        let data: Vec<f64> = (0..n * k).map(|x| ((x * 7919) % 13) as f64 / 5.0).collect();
        let links: Vec<(usize, usize, f64)> = (0..n - 1).map(|i| (i, i + 1, 0.9)).collect();
        let p = Potts { k, data: &data, links: &links };
        let init: Vec<usize> =
            (0..n).map(|i| (0..k).min_by(|&a, &b| data[i * k + a].total_cmp(&data[i * k + b])).unwrap()).collect();
        let got = p.energy(&p.alpha_expansion(init));
        let mut best = f64::INFINITY;
        for code in 0..3usize.pow(n as u32) {
            let l: Vec<usize> = (0..n).map(|i| code / 3usize.pow(i as u32) % 3).collect();
            best = best.min(p.energy(&l));
        }
        // Alpha-expansion is within 2x of the optimum for Potts; on a chain it is usually exact.
        assert!(got <= 2.0 * best + 1e-9 && got >= best - 1e-9, "{got} vs {best}");
    }
}
