//! Closed-form inverse kinematics for UR-family 6-DoF arms, every branch (up to 8).
//!
//! A chain is UR-family when its six revolute axes have the UR geometry: axes 1 and 2 meet at a right angle,
//! axes 2, 3 and 4 are parallel (with non-zero link lengths between them), axis 5 meets axis 4 at a right angle
//! and axis 6 meets axis 5 at a right angle. [`UrKinematics::from_chain`] reads the equivalent standard-DH
//! parameters off the chain itself (a2, a3, d4, d5 with d1 = d6 = 0 by the choice of the DH base and flange
//! frames, which go into two constant transforms), the sign and offset of each joint, and then checks the DH
//! model against the chain's FK at several configurations; nothing about the UR5e is hard-coded.
//!
//! The solution follows the classic derivation (wrist point on the shoulder plane for θ1, the tool axis against
//! the shoulder axis for θ5, the shoulder axis in the tool frame for θ6, then a planar 2-link problem for θ2, θ3
//! and θ4). At the wrist singularity (sin θ5 = 0) θ6 is taken from a hint (the seed) and θ2..θ4 absorb the rest.

use std::f64::consts::PI;

use nalgebra::{Matrix3, Vector3};
use tristar_geom::Pose;
use tristar_geom::angle::wrap_exact as wrap;

use crate::chain::{Chain, JointKind};
use crate::fk::Xf;

/// Closed-form IK data of a UR-family chain (derived from the chain, see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct UrKinematics {
    t_base_dh0: Xf,
    t_dh0_base: Xf,
    t_dh6_tip: Xf,
    t_tip_dh6: Xf,
    /// Standard-DH link length a2 (m, positive by construction).
    pub a2: f64,
    /// Standard-DH link length a3 (m).
    pub a3: f64,
    /// Standard-DH offset d4 (m): total offset along the three parallel axes.
    pub d4: f64,
    /// Standard-DH offset d5 (m).
    pub d5: f64,
    sign: [f64; 6],
    offset: [f64; 6],
    limits: [(f64, f64); 6],
}

fn rz(t: f64) -> Matrix3<f64> {
    let (s, c) = crate::fk::sin_cos(t);
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

fn rx(t: f64) -> Matrix3<f64> {
    let (s, c) = crate::fk::sin_cos(t);
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

fn inv(x: &Xf) -> Xf {
    let rt = x.r.transpose();
    Xf { r: rt, p: -(rt * x.p) }
}

fn angle_about(u: &Vector3<f64>, v: &Vector3<f64>, axis: &Vector3<f64>) -> f64 {
    u.cross(v).dot(axis).atan2(u.dot(v))
}

/// Closest points of two lines; `None` when (nearly) parallel.
fn closest(
    p1: &Vector3<f64>,
    d1: &Vector3<f64>,
    p2: &Vector3<f64>,
    d2: &Vector3<f64>,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let w = p1 - p2;
    let b = d1.dot(d2);
    let denom = 1.0 - b * b;
    if denom < 1e-12 {
        return None;
    }
    let d = d1.dot(&w);
    let e = d2.dot(&w);
    let s = (b * e - d) / denom;
    let t = (e - b * d) / denom;
    Some((p1 + d1 * s, p2 + d2 * t))
}

impl UrKinematics {
    /// Recognises a UR-family chain and derives its closed-form parameters; `None` when the chain is not one.
    pub fn from_chain(chain: &Chain) -> Option<UrKinematics> {
        const TOL: f64 = 1e-6;
        if chain.dof() != 6 || chain.joints().iter().any(|j| j.kind == JointKind::Prismatic) {
            return None;
        }
        // joint axis lines at q = 0 in the base frame
        let mut acc = Xf::IDENTITY;
        let mut c = [Vector3::zeros(); 6];
        let mut a = [Vector3::zeros(); 6];
        for i in 0..6 {
            acc = chain.step(&acc, i, 0.0);
            c[i] = acc.p;
            a[i] = acc.r.column(2).into_owned();
        }
        let perp = |u: &Vector3<f64>, v: &Vector3<f64>| u.dot(v).abs() < TOL;
        let par = |u: &Vector3<f64>, v: &Vector3<f64>| u.dot(v).abs() > 1.0 - TOL;
        if !(perp(&a[0], &a[1]) && par(&a[1], &a[2]) && par(&a[1], &a[3]) && perp(&a[3], &a[4]) && perp(&a[4], &a[5])) {
            return None;
        }
        let z0 = a[0];
        let z1 = a[1];
        let (p, q) = closest(&c[0], &z0, &c[1], &z1)?;
        if (p - q).norm() > TOL {
            return None;
        }
        let o1 = q;
        let x1 = z0.cross(&z1).normalize();
        let o2 = c[2] + z1 * (o1 - c[2]).dot(&z1);
        let v2 = o2 - o1;
        let a2 = v2.norm();
        let o3 = c[3] + z1 * (o2 - c[3]).dot(&z1);
        let v3 = o3 - o2;
        let a3 = v3.norm();
        if a2 < TOL || a3 < TOL {
            return None;
        }
        let x2 = v2 / a2;
        let x3 = v3 / a3;
        let z4 = a[4];
        let (p, q) = closest(&o3, &z1, &c[4], &z4)?;
        if (p - q).norm() > TOL {
            return None;
        }
        let o4 = p;
        let d4 = (o4 - o3).dot(&z1);
        let x4 = z1.cross(&z4).normalize();
        let z5 = a[5];
        let (p, q) = closest(&o4, &z4, &c[5], &z5)?;
        if (p - q).norm() > TOL {
            return None;
        }
        let o5 = p;
        let d5 = (o5 - o4).dot(&z4);
        let x5 = z5.cross(&z4).normalize();
        let sign = [1.0, 1.0, a[2].dot(&z1).signum(), a[3].dot(&z1).signum(), 1.0, 1.0];
        let offset = [
            0.0,
            angle_about(&x1, &x2, &z1),
            angle_about(&x2, &x3, &z1),
            angle_about(&x3, &x4, &z1),
            angle_about(&x4, &x5, &z4),
            0.0,
        ];
        let t_base_dh0 = Xf { r: Matrix3::from_columns(&[x1, z0.cross(&x1), z0]), p: o1 };
        let f6 = Xf { r: Matrix3::from_columns(&[x5, z5.cross(&x5), z5]), p: o5 };
        let tip0 = chain.fk_xf(&[0.0; 6]);
        let t_dh6_tip = inv(&f6).mul(&tip0);
        let mut limits = [(0.0, 0.0); 6];
        for (l, j) in limits.iter_mut().zip(chain.joints()) {
            *l = (j.lower, j.upper);
        }
        let ur = UrKinematics {
            t_base_dh0,
            t_dh0_base: inv(&t_base_dh0),
            t_dh6_tip,
            t_tip_dh6: inv(&t_dh6_tip),
            a2,
            a3,
            d4,
            d5,
            sign,
            offset,
            limits,
        };
        // verify the DH model against the chain
        let probes: [[f64; 6]; 5] = [
            [0.3, -1.1, 0.7, 2.0, -0.4, 1.3],
            [-2.1, 0.4, -1.9, -0.3, 1.7, -2.6],
            [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
            [2.9, -2.5, 2.2, -1.6, 0.05, 0.4],
            [-0.7, -1.57, 0.0, 3.0, -2.2, -1.0],
        ];
        for q in &probes {
            let want = chain.fk_xf(q);
            let got = ur.fk_xf(q);
            let err = (want.p - got.p).amax().max((want.r - got.r).amax());
            if err > 1e-6 {
                return None;
            }
        }
        Some(ur)
    }

    fn theta(&self, q: &[f64; 6]) -> [f64; 6] {
        let mut t = [0.0; 6];
        for i in 0..6 {
            t[i] = self.sign[i] * q[i] + self.offset[i];
        }
        t
    }

    /// FK of the DH model (equals the chain's FK up to the chain's own rounding).
    pub(crate) fn fk_xf(&self, q: &[f64; 6]) -> Xf {
        let t = self.theta(q);
        let dh = |theta: f64, d: f64, a: f64, alpha: f64| {
            let r = rz(theta) * rx(alpha);
            let p = rz(theta) * Vector3::new(a, 0.0, 0.0) + Vector3::new(0.0, 0.0, d);
            Xf { r, p }
        };
        let h = PI / 2.0;
        let m = self
            .t_base_dh0
            .mul(&dh(t[0], 0.0, 0.0, h))
            .mul(&dh(t[1], 0.0, self.a2, 0.0))
            .mul(&dh(t[2], 0.0, self.a3, 0.0))
            .mul(&dh(t[3], self.d4, 0.0, h))
            .mul(&dh(t[4], self.d5, 0.0, -h))
            .mul(&dh(t[5], 0.0, 0.0, 0.0));
        m.mul(&self.t_dh6_tip)
    }

    /// Every branch for the tip pose `t_base_tip`, as joint values wrapped into (-π, π] (limits not applied).
    /// Writes up to 8 solutions into `out` and returns how many. `theta6_hint` is used at the wrist singularity.
    /// Allocates nothing.
    pub fn solve_raw(&self, t_base_tip: &Pose, theta6_hint: f64, out: &mut [[f64; 6]; 8]) -> usize {
        self.solve_raw_xf(&Xf::from_pose(t_base_tip), theta6_hint, out)
    }

    pub(crate) fn solve_raw_xf(&self, target: &Xf, theta6_hint: f64, out: &mut [[f64; 6]; 8]) -> usize {
        let t06 = self.t_dh0_base.mul(target).mul(&self.t_tip_dh6);
        let (r, p) = (t06.r, t06.p);
        let (a2, a3, d4, d5) = (self.a2, self.a3, self.d4, self.d5);
        let rho = p.x.hypot(p.y);
        if rho < d4.abs() - 1e-12 || rho < 1e-12 {
            return 0;
        }
        let phi = p.y.atan2(p.x);
        let asn = (d4 / rho).clamp(-1.0, 1.0).asin();
        let mut n = 0;
        let hint6 = (theta6_hint - self.offset[5]) * self.sign[5];
        for th1 in [phi + asn, phi + PI - asn] {
            let (s1, c1) = th1.sin_cos();
            let z1 = Vector3::new(s1, -c1, 0.0);
            let c5 = r.column(2).dot(&z1).clamp(-1.0, 1.0);
            let base5 = c5.acos();
            for th5 in [base5, -base5] {
                let s5 = th5.sin();
                let w = r.transpose() * z1;
                // at (or within rounding of) the wrist singularity θ6 is free: take the hint; a θ5 below 1e-7 left
                // over is absorbed by θ4 and removed by the caller's polish
                let th6 = if s5.abs() > 1e-7 { (-w.y / s5).atan2(w.x / s5) } else { hint6 };
                // T04 = T06 * Rz(th6)^-1 * A5^-1, A5 = Rz(th5) Tz(d5) Rx(-pi/2)
                let a6inv = Xf { r: rz(-th6), p: Vector3::zeros() };
                let a5 = Xf { r: rz(th5) * rx(-PI / 2.0), p: Vector3::new(0.0, 0.0, d5) };
                let t04 = t06.mul(&a6inv).mul(&inv(&a5));
                // T14 = A1^-1 T04, A1 = Rz(th1) Rx(pi/2)
                let a1inv = Xf { r: rx(-PI / 2.0) * rz(-th1), p: Vector3::zeros() };
                let t14 = a1inv.mul(&t04);
                let (px, py) = (t14.p.x, t14.p.y);
                let c3 = (px * px + py * py - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
                if c3.abs() > 1.0 + 1e-9 {
                    continue;
                }
                let base3 = c3.clamp(-1.0, 1.0).acos();
                let th234 = t14.r[(1, 0)].atan2(t14.r[(0, 0)]);
                for th3 in [base3, -base3] {
                    let s3 = th3.sin();
                    let th2 = py.atan2(px) - (a3 * s3).atan2(a2 + a3 * th3.cos());
                    let th4 = th234 - th2 - th3;
                    let th = [th1, th2, th3, th4, th5, th6];
                    let mut q = [0.0; 6];
                    for i in 0..6 {
                        q[i] = wrap(self.sign[i] * (th[i] - self.offset[i]));
                    }
                    if n < 8 {
                        out[n] = q;
                        n += 1;
                    }
                }
            }
        }
        n
    }

    /// Every branch for `t_base_tip` that fits the joint limits, each joint moved by a multiple of 2π to the
    /// representative nearest `seed` within its limits. Branches with no representative within the limits are
    /// dropped. Not yet polished: see [`IkSolver`](crate::IkSolver) for the checked, polished form.
    pub fn solve(&self, t_base_tip: &Pose, seed: &[f64; 6]) -> Vec<[f64; 6]> {
        let mut raw = [[0.0; 6]; 8];
        let n = self.solve_raw(t_base_tip, seed[5], &mut raw);
        raw[..n].iter().filter_map(|q| self.nearest_within_limits(q, seed)).collect()
    }

    /// Moves each joint of `q` by multiples of 2π to the value nearest `seed` within the joint limits.
    pub fn nearest_within_limits(&self, q: &[f64; 6], seed: &[f64; 6]) -> Option<[f64; 6]> {
        let mut out = [0.0; 6];
        for i in 0..6 {
            out[i] = nearest_equivalent(q[i], seed[i], self.limits[i].0, self.limits[i].1)?;
        }
        Some(out)
    }
}

/// The value `v + 2πk` nearest `seed` within `[lower, upper]`, if any.
pub(crate) fn nearest_equivalent(v: f64, seed: f64, lower: f64, upper: f64) -> Option<f64> {
    let tau = 2.0 * PI;
    let s = if seed.is_finite() { seed } else { 0.0 };
    let k = ((s - v) / tau).round();
    let mut best: Option<f64> = None;
    for dk in [-1.0, 0.0, 1.0, -2.0, 2.0] {
        let cand = v + (k + dk) * tau;
        if cand >= lower - 1e-12 && cand <= upper + 1e-12 {
            let cand = cand.clamp(lower, upper);
            if best.is_none_or(|b| (cand - s).abs() < (b - s).abs()) {
                best = Some(cand);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::{Joint, JointKind};
    use nalgebra::{Translation3, UnitQuaternion};

    /// A UR-type chain from standard DH rows (d, a, alpha), built like `bench_kin.py` does: joint origin i =
    /// Tz(d)Tx(a)Rx(alpha) of row i-1; `flip` turns some joint axes to -z.
    fn dh_chain(rows: [(f64, f64, f64); 6], flip: [bool; 6]) -> Chain {
        let mut joints = Vec::new();
        let mut prev = (0.0, 0.0, 0.0);
        for (i, row) in rows.iter().enumerate() {
            let (d, a, al) = prev;
            let t = Pose::from_parts(Translation3::new(a, 0.0, d), UnitQuaternion::from_euler_angles(al, 0.0, 0.0));
            joints.push(Joint {
                name: format!("j{i}"),
                kind: JointKind::Revolute,
                axis: if flip[i] { -Vector3::z() } else { Vector3::z() },
                t_prev_joint: t,
                lower: -2.0 * PI,
                upper: 2.0 * PI,
                velocity: 1.0,
                child_link: format!("l{i}"),
            });
            prev = *row;
        }
        let (d, a, al) = prev;
        let tip = Pose::from_parts(Translation3::new(a, 0.0, d), UnitQuaternion::from_euler_angles(al, 0.0, 0.0))
            * Pose::translation(0.01, -0.02, 0.15); // a tool offset the solver must carry
        Chain::from_parts("dh", "base", "tip", joints, Vec::new(), tip).expect("valid test chain")
    }

    const H: f64 = PI / 2.0;
    // UR10e (ur_kin.cpp UR10e_PARAMS)
    const UR10E: [(f64, f64, f64); 6] = [
        (0.1807, 0.0, H),
        (0.0, -0.6127, 0.0),
        (0.0, -0.57155, 0.0),
        (0.17415, 0.0, H),
        (0.11985, 0.0, -H),
        (0.11655, 0.0, 0.0),
    ];

    #[test]
    fn other_ur_geometries_are_recognised_and_solved() {
        for flip in [[false; 6], [false, true, false, true, false, true], [true, false, true, false, true, false]] {
            let chain = dh_chain(UR10E, flip);
            let ur = UrKinematics::from_chain(&chain).expect("UR10e geometry is UR-family");
            assert!((ur.a2 - 0.6127).abs() < 1e-12 && (ur.a3 - 0.57155).abs() < 1e-12, "{ur:?}");
            let q = [0.4, -1.3, 1.1, -0.7, 2.2, -0.9];
            let target = chain.fk(&q).unwrap();
            let mut out = [[0.0; 6]; 8];
            let n = ur.solve_raw(&target, 0.0, &mut out);
            assert!(n >= 2, "{n} branches");
            let mut found = false;
            for s in &out[..n] {
                let t = chain.fk(s).unwrap();
                assert!((t.translation.vector - target.translation.vector).norm() < 1e-9);
                assert!(t.rotation.angle_to(&target.rotation) < 1e-9);
                found |= s.iter().zip(&q).all(|(a, b)| (wrap(a - b)).abs() < 1e-9);
            }
            assert!(found, "the true configuration is one of the 8 branches (flip {flip:?})");
        }
    }

    #[test]
    fn non_ur_chains_are_refused() {
        // a spherical wrist (d5 on the same axis): axes 4 and 5 still meet, but 2-3 lengths zero
        let mut rows = UR10E;
        rows[2].1 = 0.0;
        assert!(UrKinematics::from_chain(&dh_chain(rows, [false; 6])).is_none());
        // axis 3 not parallel to axis 2
        let mut rows = UR10E;
        rows[1].2 = 0.3;
        assert!(UrKinematics::from_chain(&dh_chain(rows, [false; 6])).is_none());
        // axes 1 and 2 do not meet
        let mut rows = UR10E;
        rows[0].1 = 0.05;
        assert!(UrKinematics::from_chain(&dh_chain(rows, [false; 6])).is_none());
    }

    #[test]
    fn wrist_singularity_uses_the_hint() {
        let chain = dh_chain(UR10E, [false; 6]);
        let ur = UrKinematics::from_chain(&chain).unwrap();
        let q = [0.4, -1.3, 1.1, -0.7, 0.0, 0.5]; // θ5 = 0: axes 4 and 6 parallel
        let target = chain.fk(&q).unwrap();
        let mut out = [[0.0; 6]; 8];
        let n = ur.solve_raw(&target, 0.5, &mut out);
        assert!(n > 0);
        for s in &out[..n] {
            let t = chain.fk(s).unwrap();
            assert!((t.translation.vector - target.translation.vector).norm() < 1e-9);
            assert!(t.rotation.angle_to(&target.rotation) < 1e-9);
        }
    }

    #[test]
    fn equivalents_within_limits() {
        assert!((wrap(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap(-PI) - PI).abs() < 1e-12);
        assert_eq!(nearest_equivalent(-2.0, 5.0, -2.0 * PI, 2.0 * PI), Some(-2.0 + 2.0 * PI));
        assert_eq!(nearest_equivalent(2.0, -5.0, -2.0 * PI, 2.0 * PI), Some(2.0 - 2.0 * PI));
        // the nearest representative (0.5 + 2π) is beyond the limit: the next one
        assert_eq!(nearest_equivalent(0.5, 6.0, -2.0 * PI, 2.0 * PI), Some(0.5));
        assert_eq!(nearest_equivalent(3.0, 0.0, -1.0, 1.0), None);
        assert_eq!(nearest_equivalent(1.0, 0.0, 0.0, 2.0), Some(1.0));
    }
}
