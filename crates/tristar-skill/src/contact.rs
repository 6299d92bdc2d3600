//! Learning contact poses (paper 2.1.2, 2.2.1.2): the class of equivalent manipulandum poses in the tool frame,
//! {exp(\[S_cp\] θ) · t_tool_man_origin : θ ∈ {θ}}, and the goal-based frame of Infinite-Goal tasks.

use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tristar_geom::{AngleArc, AxisTolerance, Pose, ScrewAxis, ScrewMotion, angle, pose_mean};

use crate::error::LearnError;
use crate::stats::{dbscan, ks_uniform};
use crate::trajectory::{Exclusion, vector_angle, weighted_axis_mean};

/// The angles of a contact-pose class about its axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ContactAngles {
    /// A few contact poses: one angle per DBSCAN cluster (its circular mean), in radians. A unique contact pose
    /// is the single angle 0.
    Discrete(Vec<f64>),
    /// Infinitely many: every angle of the arc, sampled at 1° when the skill is applied.
    Range(AngleArc),
}

/// A class of contact poses (paper 2.1.2, Figure 2B): the manipulandum's pose in the tool frame at the start of
/// the functional component, `t_tool_man(θ) = exp([S_cp] θ) · t_tool_man_origin`.
///
/// For Infinite-Goal tasks "man" is the goal-based frame of the manipulandum ([`goal_based_frame`]), not its own
/// frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactPoseClass {
    /// The class axis S_cp, in the tool frame.
    pub axis: ScrewAxis,
    /// The origin of the class: the first kept demonstration's contact pose, denoised (the mean of the kept
    /// contact poses, each turned back about the axis to the first one's angle).
    pub t_tool_man_origin: Pose,
    /// The angles about the axis.
    pub angles: ContactAngles,
    /// The Kolmogorov–Smirnov p-value of the angles against the uniform distribution on their enclosing arc, when
    /// the test was run.
    pub ks_p_value: Option<f64>,
}

impl ContactPoseClass {
    /// The contact pose at angle `theta` (rad) about the class axis.
    pub fn pose(&self, theta: f64) -> Pose {
        ScrewMotion::new(self.axis, theta).exp() * self.t_tool_man_origin
    }

    /// The angles to try (paper 2.2.2.2): the discrete values, or the range sampled every `range_step` radians.
    pub fn candidate_angles(&self, range_step: f64) -> Result<Vec<f64>, tristar_geom::GeomError> {
        match &self.angles {
            ContactAngles::Discrete(a) => Ok(a.clone()),
            ContactAngles::Range(arc) => arc.sample(range_step),
        }
    }
}

/// Thresholds of contact-pose learning.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactParams {
    /// Two contact poses whose relative rotation is below this angle are the same pose up to noise, and their
    /// relative axis is not used (rad). Default 5° (the code's value).
    pub same_pose_angle: f64,
    /// Only pairs of contact poses that rotate at least this much vote on the class axis (rad): the axis of a
    /// small relative rotation is mostly hand noise (1 mm over 10° moves the axis by 6 mm). Default 15°.
    pub axis_min_angle: f64,
    /// When two relative axes count as the same: only the angle between their directions is used (ω parts, or
    /// translation directions), up to sign. Default 10°.
    pub axis_tolerance: AxisTolerance,
    /// The significance level of the Kolmogorov–Smirnov test: the angles are a range unless p < this. Default 0.01:
    /// truly uniform angles are then called discrete in 1% of skills (the code's p > 0.9 rule does so in 90%).
    pub significance: f64,
    /// A set of angles spread over less than this is never a range (rad). Default 20°.
    pub min_range_width: f64,
    /// The test needs at least this many angles. Default 5.
    pub min_test_samples: usize,
    /// DBSCAN neighbourhood on the circle (rad). Default 10°.
    pub cluster_eps: f64,
    /// DBSCAN minimum cluster size. Default 2.
    pub cluster_min_points: usize,
}

impl Default for ContactParams {
    fn default() -> Self {
        Self {
            same_pose_angle: 5f64.to_radians(),
            axis_min_angle: 15f64.to_radians(),
            axis_tolerance: AxisTolerance {
                omega_angle: 10f64.to_radians(),
                v_angle: 30f64.to_radians(),
                translation_angle: 10f64.to_radians(),
                zero_norm: 0.01,
            },
            significance: 0.01,
            min_range_width: 20f64.to_radians(),
            min_test_samples: 5,
            cluster_eps: 10f64.to_radians(),
            cluster_min_points: 2,
        }
    }
}

impl ContactParams {
    pub(crate) fn check(&self) -> Result<(), LearnError> {
        let ok = |x: f64| x.is_finite() && x >= 0.0;
        let t = &self.axis_tolerance;
        if ![
            self.same_pose_angle,
            self.axis_min_angle,
            self.min_range_width,
            self.cluster_eps,
            t.omega_angle,
            t.v_angle,
            t.zero_norm,
        ]
        .iter()
        .all(|&x| ok(x))
        {
            return Err(LearnError::InvalidParameter { name: "contact", expected: "finite thresholds >= 0" });
        }
        if !(self.significance > 0.0 && self.significance < 1.0) {
            return Err(LearnError::InvalidParameter { name: "contact.significance", expected: "a level in (0, 1)" });
        }
        Ok(())
    }
}

/// The goal-based frame of an Infinite-Goal manipulandum (paper 2.2.1.2): at the manipulandum's start position,
/// x along its moving direction, z as near the direction of gravity as x allows, y = z × x.
///
/// The moving direction is the v part of the manipulandum's start→goal screw in its body frame (the initial
/// velocity of its origin; for a pure translation the displacement), mapped to the world. When it is within
/// 0.01 rad of gravity, y is taken from the world y axis instead (the code's fallback). `None` when the
/// manipulandum's origin does not move.
pub fn goal_based_frame(t_world_man_start: &Pose, t_world_man_goal: &Pose, gravity: &Vector3<f64>) -> Option<Pose> {
    let motion = ScrewMotion::between_body(t_world_man_start, t_world_man_goal)?;
    let v_body = motion.axis.v() * motion.theta;
    if v_body.norm() < 1e-9 {
        return None;
    }
    let x = (t_world_man_start.rotation * v_body).normalize();
    let g = gravity.try_normalize(1e-12)?;
    let (y, z) = if x.cross(&g).norm() < 0.01_f64.sin() {
        let z = x.cross(&Vector3::y()).normalize();
        (z.cross(&x), z)
    } else {
        let y = g.cross(&x).normalize();
        (y, x.cross(&y))
    };
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Some(Pose::from_parts(
        Translation3::from(t_world_man_start.translation.vector),
        UnitQuaternion::from_rotation_matrix(&r),
    ))
}

/// The rotation angle of `q` about the unit direction `axis` (the twist of a swing–twist decomposition), in
/// (−π, π].
pub fn twist_angle(q: &UnitQuaternion<f64>, axis: &Vector3<f64>) -> f64 {
    angle::wrap(2.0 * q.imag().dot(axis).atan2(q.w))
}

/// Whether two relative axes have the same direction, up to sign (ω parts, or translation directions). The vote
/// compares directions only: the position of the axis of a pair that rotates by θ is uncertain by the hand noise
/// over θ (1 mm at 15° is 4 mm, plus as much again in pitch), more than a test on v can tell from a real offset.
fn same_line(a: &ScrewAxis, b: &ScrewAxis, tol: &AxisTolerance) -> bool {
    let limit = if a.is_translation() { tol.translation_angle } else { tol.omega_angle };
    a.is_translation() == b.is_translation() && {
        let angle = vector_angle(&a.direction(), &b.direction());
        angle.min(std::f64::consts::PI - angle) <= limit
    }
}

/// Learns the class of contact poses from one contact pose per demonstration, `(index, t_tool_man)` (paper
/// 2.2.1.2).
///
/// The axis between every two contact poses is found; pairs that rotate less than
/// [`ContactParams::axis_min_angle`] carry no axis. The axis that agrees
/// with the most others is the majority axis, and a demonstration whose axes to the others mostly disagree with it
/// is excluded. The first kept pose is the origin (then denoised, see [`ContactPoseClass::t_tool_man_origin`]);
/// the class axis is the angle-weighted mean of the kept poses'
/// axes to it, and their angles about it are tested for uniformity on their enclosing arc (Kolmogorov–Smirnov,
/// [`ContactParams::significance`]): a range when not rejected, otherwise the means of DBSCAN clusters on the
/// circle. Returns the class and the indices kept.
pub fn learn_contact_class(
    poses: &[(usize, Pose)],
    params: &ContactParams,
    excluded: &mut Vec<Exclusion>,
) -> Result<(ContactPoseClass, Vec<usize>), LearnError> {
    let n = poses.len();
    if n == 0 {
        return Err(LearnError::AllExcluded { stage: "contact pose" });
    }
    let tol = &params.axis_tolerance;
    // Pairwise axes, in the tool frame: T_j · T_i⁻¹ = exp([S] θ).
    let mut pairs: Vec<(usize, usize, ScrewAxis, f64)> = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let rel = poses[j].1 * poses[i].1.inverse();
            if rel.rotation.angle() >= params.axis_min_angle.max(params.same_pose_angle)
                && let Some(m) = ScrewMotion::log(&rel)
            {
                pairs.push((i, j, m.axis, m.theta));
            }
        }
    }
    let mut kept: Vec<usize> = (0..n).collect();
    let mut majority: Option<ScrewAxis> = None;
    if !pairs.is_empty() {
        let support = |a: &ScrewAxis| pairs.iter().filter(|(_, _, b, _)| same_line(a, b, tol)).count();
        let best =
            pairs.iter().map(|p| (support(&p.2), p.2)).fold(None, |acc: Option<(usize, ScrewAxis)>, x| match acc {
                Some(a) if a.0 >= x.0 => Some(a),
                _ => Some(x),
            });
        let axis = best.map(|b| b.1).unwrap_or(pairs[0].2);
        majority = Some(axis);
        kept.retain(|&i| {
            let mine: Vec<&ScrewAxis> =
                pairs.iter().filter(|(a, b, _, _)| *a == i || *b == i).map(|(_, _, s, _)| s).collect();
            let agree = mine.iter().filter(|s| same_line(&axis, s, tol)).count();
            let keep = mine.is_empty() || 2 * agree >= mine.len();
            if !keep {
                excluded.push(Exclusion {
                    index: poses[i].0,
                    stage: "contact pose".into(),
                    reason: format!(
                        "its rotations to the other contact poses are about axes away from the class axis ({agree} \
                         of {} agree)",
                        mine.len()
                    ),
                });
            }
            keep
        });
    }
    let Some(&origin_k) = kept.first() else { return Err(LearnError::AllExcluded { stage: "contact pose" }) };
    let origin = poses[origin_k].1;
    // The class axis: the angle-weighted mean of the axes of every pair of kept poses that votes, aligned with the
    // majority axis. (Pairs with the origin alone would share the origin's hand noise, which shifts every one of
    // their axes the same way.)
    let members: Vec<(ScrewAxis, f64)> = pairs
        .iter()
        .filter(|(i, j, _, _)| kept.contains(i) && kept.contains(j))
        .map(|&(_, _, s, theta)| {
            let aligned = match majority {
                Some(a) if s.direction().dot(&a.direction()) < 0.0 => s.reversed(),
                _ => s,
            };
            (aligned, theta)
        })
        .collect();
    let axis = match (members.is_empty(), majority) {
        (false, _) => {
            weighted_axis_mean(&members).map_err(|source| LearnError::Average { what: "contact axis", source })?
        }
        (true, Some(a)) => a,
        // A unique contact pose: any axis will do; the tool's z axis through the manipulandum's origin.
        (true, None) => ScrewAxis::rotation(&nalgebra::Point3::from(origin.translation.vector), &Vector3::z(), 0.0)
            .map_err(|source| LearnError::Average { what: "contact axis", source })?,
    };
    let omega = axis.direction();
    let angles_to = |origin: &Pose| -> Vec<f64> {
        kept.iter().map(|&k| twist_angle(&(poses[k].1 * origin.inverse()).rotation, &omega)).collect()
    };
    // The origin, denoised: the mean of the kept poses, each turned back about the class axis to the first one's
    // angle (the paper takes "an arbitrary pose, generally the first demonstration's"; the mean is that pose
    // without its hand noise).
    let back: Vec<Pose> = kept
        .iter()
        .zip(angles_to(&origin))
        .map(|(&k, theta)| ScrewMotion::new(axis, -theta).exp() * poses[k].1)
        .collect();
    let origin = pose_mean(&back).map_err(|source| LearnError::Average { what: "contact pose", source })?;
    let angles = angles_to(&origin);
    let (class_angles, p_value) = classify_angles(&angles, params, |k, theta| {
        excluded.push(Exclusion {
            index: poses[kept[k]].0,
            stage: "contact pose".into(),
            reason: format!("its angle about the class axis, {:.1}°, is in no cluster", theta.to_degrees()),
        });
    });
    Ok((
        ContactPoseClass { axis, t_tool_man_origin: origin, angles: class_angles, ks_p_value: p_value },
        kept.iter().map(|&k| poses[k].0).collect(),
    ))
}

/// A range when the angles spread enough and the KS test does not reject uniformity on their enclosing arc;
/// otherwise the circular means of the DBSCAN clusters (noise angles reported through `noise`).
fn classify_angles(
    angles: &[f64],
    params: &ContactParams,
    mut noise: impl FnMut(usize, f64),
) -> (ContactAngles, Option<f64>) {
    let mut p_value = None;
    if angles.len() >= params.min_test_samples
        && let Ok(arc) = AngleArc::enclosing(angles)
        && arc.width >= params.min_range_width
    {
        let u: Vec<f64> =
            angles.iter().map(|a| (a - arc.start).rem_euclid(std::f64::consts::TAU) / arc.width).collect();
        if let Some((_, p)) = ks_uniform(&u) {
            p_value = Some(p);
            if p >= params.significance {
                return (ContactAngles::Range(arc), p_value);
            }
        }
    }
    let mut labels = dbscan(angles.len(), params.cluster_min_points, |i, j| {
        angle::distance(angles[i], angles[j]) <= params.cluster_eps
    });
    if labels.iter().all(|l| l.is_none()) {
        labels = dbscan(angles.len(), 1, |i, j| angle::distance(angles[i], angles[j]) <= params.cluster_eps);
    }
    let clusters = labels.iter().flatten().max().map_or(0, |m| m + 1);
    let mut means = Vec::with_capacity(clusters);
    for c in 0..clusters {
        let members: Vec<f64> = (0..angles.len()).filter(|&i| labels[i] == Some(c)).map(|i| angles[i]).collect();
        // A cluster within eps of its members cannot balance out; fall back to its first angle regardless.
        means.push(angle::mean(&members).unwrap_or(members[0]));
    }
    for (i, l) in labels.iter().enumerate() {
        if l.is_none() {
            noise(i, angles[i]);
        }
    }
    (ContactAngles::Discrete(means), p_value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn goal_based_frame_is_right_handed_with_z_along_gravity() {
        let start = Pose::translation(0.5, 0.2, 0.0) * Pose::rotation(Vector3::z() * 1.0);
        let goal = nalgebra::Translation3::new(0.0, 0.2, 0.0) * start;
        let g = -Vector3::z();
        let f = goal_based_frame(&start, &goal, &g).unwrap();
        let r = f.rotation.to_rotation_matrix();
        assert!((r * Vector3::x() - Vector3::y()).norm() < 1e-12, "x along the push");
        assert!((r * Vector3::z() - g).norm() < 1e-12, "z along gravity");
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
        assert_eq!(f.translation, start.translation);
        // Pushed straight down: the fallback keeps a right-handed frame with x down.
        let down = nalgebra::Translation3::new(0.0, 0.0, -0.1) * start;
        let f = goal_based_frame(&start, &down, &g).unwrap();
        let r = f.rotation.to_rotation_matrix();
        assert!((r * Vector3::x() - g).norm() < 1e-12);
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
        // Turning in place has no moving direction.
        assert!(goal_based_frame(&start, &(start * Pose::rotation(Vector3::z() * 0.5)), &g).is_none());
    }

    #[test]
    fn twist_angle_is_exact_at_half_a_turn() {
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI - 1e-9);
        assert!((twist_angle(&q, &Vector3::z()).abs() - std::f64::consts::PI).abs() < 1e-8);
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -0.7);
        assert!((twist_angle(&q, &Vector3::z()) + 0.7).abs() < 1e-12);
        assert!((twist_angle(&q, &-Vector3::z()) - 0.7).abs() < 1e-12);
    }
}
