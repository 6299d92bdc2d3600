use nalgebra::{Point3, Vector3};
fn mt(o: &Point3<f64>, d: &Vector3<f64>, t: [Point3<f64>; 3]) -> Option<f64> {
    let e1 = t[1] - t[0];
    let e2 = t[2] - t[0];
    let p = d.cross(&e2);
    let det = e1.dot(&p);
    if det.abs() < 1e-300 {
        return None;
    }
    let s = o - t[0];
    let u = s.dot(&p) / det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(&e1);
    let v = d.dot(&q) / det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let tt = e2.dot(&q) / det;
    (tt > 0.0).then_some(tt)
}
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let m = tristar_percept::io::read_mesh(&args[1]).unwrap();
    let f: usize = args[2].parse().unwrap();
    let tri = m.triangle(f);
    let n = -m.face_normal(f);
    let c = Point3::from((tri[0].coords + tri[1].coords + tri[2].coords) / 3.0);
    let (b1, b2) = {
        let a = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
        let b1 = n.cross(&a).normalize();
        (b1, n.cross(&b1))
    };
    let golden = 3.0 - 5f64.sqrt();
    for i in 0..25 {
        let q = i as f64 * golden * std::f64::consts::PI;
        let r = i as f64 / 25.0;
        let d = (n * 0.5 + (b1 * q.cos() + b2 * q.sin()) * r * 0.75f64.sqrt()).normalize();
        let o = c + d * 1e-12;
        let ph = m.cast_ray(&o, &d, 1.0);
        let mut best = (f64::INFINITY, usize::MAX);
        for g in 0..m.faces().len() {
            if g == f {
                continue;
            }
            if let Some(t) = mt(&o, &d, m.triangle(g)) {
                if t < best.0 {
                    best = (t, g);
                }
            }
        }
        println!(
            "ray {i}: parry {:?} face {:?} ok {:?} | brute {:.4} face {} ok {}",
            ph.as_ref().map(|h| (h.distance * 1e3 * 1e4).round() / 1e4),
            ph.as_ref().and_then(|h| h.face),
            ph.as_ref().and_then(|h| h.face).map(|g| m.face_normal(g).dot(&d) > 0.0),
            best.0 * 1e3,
            best.1,
            best.1 != usize::MAX && m.face_normal(best.1).dot(&d) > 0.0
        );
    }
}
