//! A small SVG picture of sampled objects and their contact areas (the shape of the paper's Figure 9): one panel
//! per object, its points projected onto the plane of its two longest bounding-box axes, contact points in red over
//! the others in grey.

use std::fmt::Write as _;

use nalgebra::Point3;

/// One panel: a title, the points (any frame) and the indices of the contact area among them.
pub struct Panel<'a> {
    /// Shown above the panel.
    pub title: String,
    /// The points.
    pub points: &'a [Point3<f64>],
    /// Indices into `points` drawn as contact.
    pub contact: &'a [usize],
}

const SIZE: f64 = 320.0;
const MARGIN: f64 = 20.0;

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// The SVG document: panels in rows of `columns`.
pub fn picture(panels: &[Panel], columns: usize) -> String {
    let columns = columns.max(1);
    let rows = panels.len().div_ceil(columns).max(1);
    let (w, h) = (columns as f64 * SIZE, rows as f64 * (SIZE + MARGIN));
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    for (i, p) in panels.iter().enumerate() {
        let (ox, oy) = ((i % columns) as f64 * SIZE, (i / columns) as f64 * (SIZE + MARGIN));
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"13\" text-anchor=\"middle\">{}</text>",
            ox + SIZE / 2.0,
            oy + 15.0,
            escape(&p.title)
        );
        if p.points.is_empty() {
            continue;
        }
        // The two axes of largest extent.
        let mut lo = p.points[0].coords;
        let mut hi = lo;
        for q in p.points {
            lo = lo.inf(&q.coords);
            hi = hi.sup(&q.coords);
        }
        let ext = hi - lo;
        let mut axes = [0usize, 1, 2];
        axes.sort_by(|&a, &b| ext[b].total_cmp(&ext[a]));
        let (u, v) = (axes[0], axes[1]);
        let scale = (SIZE - 2.0 * MARGIN) / ext[u].max(ext[v]).max(1e-12);
        let cx = ox + SIZE / 2.0;
        let cy = oy + MARGIN + SIZE / 2.0;
        let mid = (lo + hi) / 2.0;
        let map = |q: &Point3<f64>| (cx + (q[u] - mid[u]) * scale, cy - (q[v] - mid[v]) * scale);
        let contact: std::collections::HashSet<usize> = p.contact.iter().copied().collect();
        s += "<g fill=\"#b0b0b0\">\n";
        for (k, q) in p.points.iter().enumerate() {
            if !contact.contains(&k) {
                let (x, y) = map(q);
                let _ = writeln!(s, "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"1.2\"/>");
            }
        }
        s += "</g>\n<g fill=\"#d62728\">\n";
        for &k in p.contact {
            if let Some(q) = p.points.get(k) {
                let (x, y) = map(q);
                let _ = writeln!(s, "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"1.8\"/>");
            }
        }
        s += "</g>\n";
    }
    s += "</svg>\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_points_are_red_and_inside_their_panel() {
        let pts: Vec<Point3<f64>> =
            (0..10).map(|i| Point3::new(i as f64 * 0.01, 0.0, (i % 2) as f64 * 0.005)).collect();
        let svg = picture(&[Panel { title: "a <b>".into(), points: &pts, contact: &[9] }], 2);
        assert!(svg.contains("a &lt;b&gt;"));
        let red = svg.split("#d62728").nth(1).unwrap();
        assert_eq!(red.matches("<circle").count(), 1);
        // the last point lies at the right end of the 0..0.09 m extent: x = 160 + 0.045 * 280 / 0.09 = 300
        assert!(red.contains("cx=\"300.0\""), "{red}");
        assert_eq!(svg.matches("<circle").count(), 10);
    }
}
