//! Learning trajectories (paper 2.2.1.1): keyframes grouped into segments of one screw motion each, the segments
//! assigned to the four components, and a template averaged over the demonstrations.
//!
//! Every screw motion here is in the **body frame** of the pose where it begins: `t_world_b = t_world_a * exp([S] θ)`.

use std::f64::consts::TAU;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use tristar_geom::{AxisTolerance, GeomError, Pose, ScrewAxis, ScrewMotion, pose, pose_mean, screw_motion_mean};

use crate::error::LearnError;
use crate::{Demonstration, TaskCategory};

/// Thresholds for grouping keyframes into segments.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScrewSegmentParams {
    /// When adjacent motions have the same axis and are merged. Default: the authors' code's 5° between ω parts,
    /// 20° between v parts, 5° between translation directions.
    pub tolerance: AxisTolerance,
    /// A step between keyframes that rotates less than this is a pure translation (rad): its rotation is hand
    /// noise, whose axis is meaningless. Default 5° (the code's threshold is about 8°).
    pub translation_below: f64,
    /// A step that rotates less than this and moves less than [`still_distance`](Self::still_distance) is no
    /// motion (a repeated keyframe) and is skipped (rad). Default 0.5°.
    pub still_angle: f64,
    /// See [`still_angle`](Self::still_angle) (m). Default 1 mm.
    pub still_distance: f64,
    /// The hand noise of a keyframe's orientation (rad, standard deviation per axis). The angle between the axes of
    /// two adjacent steps that rotate by θ, through three noisy keyframes (the middle one shared), has a standard
    /// deviation of about √6·σ/θ, so the ω tolerance of short steps is widened to `noise_sigmas` times that, up to
    /// [`widened_limit`](Self::widened_limit). Default 0.5°.
    pub orientation_noise: f64,
    /// The hand noise of a keyframe's position (m); widens the direction tolerance of a short translation the same
    /// way. Default 1 mm.
    pub position_noise: f64,
    /// How many standard deviations of noise a tolerance is widened to. Default 3.
    pub noise_sigmas: f64,
    /// The widest a widened angle tolerance gets (rad). Default 20°.
    pub widened_limit: f64,
    /// The widest the v tolerance of a rotation gets (m per rad; two v parts closer than the tolerance agree).
    /// Default 0.05.
    pub widened_v_limit: f64,
    /// A part of a segment left over by the contact component of a Pose-Based task is dropped when it rotates
    /// less than this (rad) ... Default 3°.
    pub negligible_angle: f64,
    /// ... and moves the tool's origin less than this (m). Default 5 mm.
    pub negligible_distance: f64,
}

impl Default for ScrewSegmentParams {
    fn default() -> Self {
        Self {
            tolerance: AxisTolerance::default(),
            translation_below: 5f64.to_radians(),
            still_angle: 0.5f64.to_radians(),
            still_distance: 1e-3,
            orientation_noise: 0.5f64.to_radians(),
            position_noise: 1e-3,
            noise_sigmas: 3.0,
            widened_limit: 20f64.to_radians(),
            widened_v_limit: 0.05,
            negligible_angle: 3f64.to_radians(),
            negligible_distance: 5e-3,
        }
    }
}

impl ScrewSegmentParams {
    pub(crate) fn check(&self) -> Result<(), LearnError> {
        let t = &self.tolerance;
        let ok = |x: f64| x.is_finite() && x >= 0.0;
        let all = [
            t.omega_angle,
            t.v_angle,
            t.translation_angle,
            t.zero_norm,
            self.translation_below,
            self.still_angle,
            self.still_distance,
            self.orientation_noise,
            self.position_noise,
            self.noise_sigmas,
            self.widened_limit,
            self.widened_v_limit,
            self.negligible_angle,
            self.negligible_distance,
        ];
        if all.iter().all(|&x| ok(x)) {
            Ok(())
        } else {
            Err(LearnError::InvalidParameter { name: "segment", expected: "finite thresholds >= 0" })
        }
    }
}

/// Consecutive keyframes that one screw motion takes the tool through.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Index of the keyframe where the segment begins.
    pub first_keyframe: usize,
    /// Index of the keyframe where it ends.
    pub last_keyframe: usize,
    /// The merged motion (θ ≥ 0), in the body frame of the first keyframe: mean axis, summed angles.
    pub motion: ScrewMotion,
}

/// The motion of one step between keyframes, `None` when the tool did not move (see [`ScrewSegmentParams`]).
pub fn step_motion(t_world_a: &Pose, t_world_b: &Pose, params: &ScrewSegmentParams) -> Option<ScrewMotion> {
    let t_a_b = t_world_a.inverse() * t_world_b;
    let angle = t_a_b.rotation.angle();
    let dist = t_a_b.translation.vector.norm();
    if angle < params.translation_below {
        if dist < params.still_distance {
            return None;
        }
        let axis = ScrewAxis::translation(&t_a_b.translation.vector).ok()?;
        return Some(ScrewMotion::new(axis, dist));
    }
    ScrewMotion::between_body(t_world_a, t_world_b).map(|m| m.directed())
}

/// Whether two screw axes agree within `tol`, as [`ScrewAxis::agrees_with`] but without its cliff at
/// `zero_norm`: two v parts also agree when they differ by less than `zero_norm` in absolute terms. (With
/// tristar-geom's rule a v of norm 0.0099 and one of 0.0101 never agree, so a circle of 1 cm radius split into
/// random segments; see docs/decisions.md.)
pub(crate) fn axes_agree(a: &ScrewAxis, b: &ScrewAxis, tol: &AxisTolerance) -> bool {
    match (a.is_translation(), b.is_translation()) {
        (true, true) => vector_angle(a.v(), b.v()) <= tol.translation_angle,
        (false, false) => vector_angle(a.omega(), b.omega()) <= tol.omega_angle && v_agree(a.v(), b.v(), tol),
        _ => false,
    }
}

/// The v-part rule of [`axes_agree`], also used for the moment parts of goal screws.
pub(crate) fn v_agree(va: &Vector3<f64>, vb: &Vector3<f64>, tol: &AxisTolerance) -> bool {
    let (na, nb) = (va.norm(), vb.norm());
    if (na < tol.zero_norm && nb < tol.zero_norm) || (va - vb).norm() < tol.zero_norm {
        return true;
    }
    na >= tol.zero_norm && nb >= tol.zero_norm && vector_angle(va, vb) <= tol.v_angle
}

/// The angle between two vectors, in [0, π].
pub(crate) fn vector_angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Whether two motions turn or slide the same way about the same axis ([`axes_agree`] on the directed motions).
pub(crate) fn motions_agree(a: &ScrewMotion, b: &ScrewMotion, tol: &AxisTolerance) -> bool {
    axes_agree(&a.directed().axis, &b.directed().axis, tol)
}

/// The merging tolerance for a segment of motion `a` and a step `b`: [`ScrewSegmentParams::tolerance`], with the ω
/// (or translation-direction) angle and the v distance widened for short motions whose axis is mostly hand
/// noise.
pub(crate) fn merge_tolerance(a: &ScrewMotion, b: &ScrewMotion, params: &ScrewSegmentParams) -> AxisTolerance {
    let mut tol = params.tolerance;
    let widen = |base: f64, noise: f64, size: f64| {
        if size > 0.0 {
            base.max((params.noise_sigmas * 6f64.sqrt() * noise / size).min(params.widened_limit))
        } else {
            base
        }
    };
    let size = a.theta.abs().min(b.theta.abs());
    if a.axis.is_translation() {
        tol.translation_angle = widen(tol.translation_angle, params.position_noise, size);
    } else {
        tol.omega_angle = widen(tol.omega_angle, params.orientation_noise, size);
        // v is the velocity of the origin per radian: position noise δ over θ makes it uncertain by √6·δ/θ.
        if size > 0.0 {
            let dv = params.noise_sigmas * 6f64.sqrt() * params.position_noise / size;
            tol.zero_norm = tol.zero_norm.max(dv.min(params.widened_v_limit));
        }
    }
    tol
}

/// The θ-weighted mean of axes of one kind (all rotational or all translational), renormalised.
pub(crate) fn weighted_axis_mean(axes: &[(ScrewAxis, f64)]) -> Result<ScrewAxis, GeomError> {
    let Some((first, _)) = axes.first() else { return Err(GeomError::Empty { what: "screw axis average" }) };
    let reference = first.direction();
    let sum: nalgebra::Vector6<f64> = axes
        .iter()
        .map(|(s, w)| {
            let sign = if s.direction().dot(&reference) < 0.0 { -1.0 } else { 1.0 };
            s.to_vector() * (sign * w.abs())
        })
        .sum();
    ScrewAxis::from_vector(&sum)
}

/// Groups keyframes into segments (paper 2.2.1.1, the grouping stage): the motion between adjacent keyframes is
/// merged into the running segment while its axis agrees with the segment's mean axis (a θ-weighted mean, since a
/// short step's axis is mostly noise) within a tolerance widened for the hand noise of short steps
/// ([`ScrewSegmentParams::orientation_noise`]); angles are summed. Segments below the negligible thresholds are folded
/// into their neighbour.
pub fn segments(keyframes: &[Pose], params: &ScrewSegmentParams) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::new();
    let mut members: Vec<(ScrewAxis, f64)> = Vec::new();
    let mut open: Option<Segment> = None;
    for k in 0..keyframes.len().saturating_sub(1) {
        let Some(step) = step_motion(&keyframes[k], &keyframes[k + 1], params) else {
            if let Some(seg) = open.as_mut() {
                seg.last_keyframe = k + 1;
            }
            continue;
        };
        if let Some(seg) = open.as_mut()
            && motions_agree(
                &ScrewMotion::new(seg.motion.axis, 1.0),
                &step,
                &merge_tolerance(&seg.motion, &step, params),
            )
        {
            members.push((step.axis, step.theta));
            let axis = weighted_axis_mean(&members).unwrap_or(seg.motion.axis);
            seg.motion = ScrewMotion::new(axis, seg.motion.theta + step.theta);
            seg.last_keyframe = k + 1;
            continue;
        }
        if let Some(seg) = open.take() {
            out.push(seg);
        }
        members = vec![(step.axis, step.theta)];
        open = Some(Segment { first_keyframe: k, last_keyframe: k + 1, motion: step });
    }
    out.extend(open);
    absorb_negligible(out, params)
}

/// Folds segments that move less than the negligible thresholds (a last short step after a long motion, the hand
/// settling) into the segment before them (the first one into the one after it): they are noise, and would
/// otherwise count as a segment of their own.
fn absorb_negligible(segs: Vec<Segment>, params: &ScrewSegmentParams) -> Vec<Segment> {
    let negligible = |s: &Segment| {
        s.motion.rotation_angle() < params.negligible_angle
            && s.motion.origin_path_length() < params.negligible_distance
    };
    if segs.len() < 2 {
        return segs;
    }
    let mut out: Vec<Segment> = Vec::with_capacity(segs.len());
    let mut pending_first: Option<usize> = None;
    for seg in segs {
        if negligible(&seg) {
            match out.last_mut() {
                Some(prev) => prev.last_keyframe = seg.last_keyframe,
                None => pending_first = Some(pending_first.unwrap_or(seg.first_keyframe)),
            }
            continue;
        }
        let mut seg = seg;
        if let Some(first) = pending_first.take() {
            seg.first_keyframe = first;
        }
        out.push(seg);
    }
    out
}

/// The components of one demonstration (paper 2.2.1.1): the five poses that bound them, in the world frame, and the
/// functional segments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoComponents {
    /// The segments the keyframes were grouped into.
    pub segments: Vec<Segment>,
    /// Start of the preparation component (the first keyframe).
    pub t_world_prepstart: Pose,
    /// End of the preparation component, start of the contact component.
    pub t_world_prepend: Pose,
    /// Start of the functional component: the contact pose.
    pub t_world_funcstart: Pose,
    /// End of the functional component, start of the finishing component.
    pub t_world_funcend: Pose,
    /// End of the finishing component (the last keyframe).
    pub t_world_finend: Pose,
    /// The functional segments, each in the body frame of the pose where it begins.
    pub functional: Vec<ScrewMotion>,
    /// Pose-Based tasks: the demonstrated path of the contact component, from the preparation's end to the
    /// functional start, as segments each in the body frame of the pose where it begins (the whole segments after
    /// the preparation and the share of the partial one up to the functional start). Empty for Non-Pose-Based tasks.
    pub contact: Vec<ScrewMotion>,
}

/// The least number of segments a category's demonstration needs: preparation and finishing, and for Pose-Based
/// tasks a segment between them that holds the contact and functional components.
pub fn segments_needed(category: TaskCategory) -> usize {
    if category.is_pose_based() { 3 } else { 2 }
}

/// How finely a segment is searched for the functional start.
const PROJECTION_STEPS: usize = 200;

/// Distance between poses for locating the functional start on a segment: translation plus 0.1 m per radian.
fn pose_gap(a: &Pose, b: &Pose) -> f64 {
    let (angle, dist) = pose::distance(a, b);
    dist + 0.1 * angle
}

/// Finds the components of a validated demonstration (paper 2.2.1.1).
///
/// The first segment is the preparation and the last one the finishing. Non-Pose-Based: the contact component
/// has no motion and every segment between is functional. Pose-Based: the contact pose is held while in contact, so
/// `t_world_funcstart = t_world_man_start · t_world_man_goal⁻¹ · t_world_funcend`; the functional start is located
/// on the segment path it lies closest to (the partial segment shared with the contact component), and the
/// functional component is the rest of that segment (its axis, the remaining share of its angle: a segment of
/// several turns cannot be recomputed from its end poses) and every segment after it up to the finishing one.
pub fn components(
    demo: &Demonstration,
    index: usize,
    category: TaskCategory,
    params: &ScrewSegmentParams,
) -> Result<DemoComponents, LearnError> {
    let kf = &demo.keyframes;
    let segs = segments(kf, params);
    if segs.is_empty() {
        return Err(LearnError::NoMotion { index, keyframes: kf.len() });
    }
    let needed = segments_needed(category);
    if segs.len() < needed {
        return Err(LearnError::TooFewSegments { index, found: segs.len(), needed, category });
    }
    let m = segs.len();
    let t_world_prepstart = kf[0];
    let t_world_prepend = kf[segs[0].last_keyframe];
    let t_world_funcend = kf[segs[m - 1].first_keyframe];
    let t_world_finend = kf[kf.len() - 1];
    let negligible = |m: &ScrewMotion| {
        m.rotation_angle() < params.negligible_angle && m.origin_path_length() < params.negligible_distance
    };
    let (t_world_funcstart, functional, contact) = if !category.is_pose_based() {
        (t_world_prepend, segs[1..m - 1].iter().map(|s| s.motion).collect(), Vec::new())
    } else {
        let t_world_funcstart = demo.t_world_man_start * demo.t_world_man_goal.inverse() * t_world_funcend;
        // Where on the segments between preparation and finishing the functional start lies.
        let mut best = (f64::INFINITY, 1, 0.0);
        for (j, seg) in segs.iter().enumerate().take(m - 1).skip(1) {
            let start = kf[seg.first_keyframe];
            // Past the first turn of a segment of several, the tool's pose repeats: look within the first turn.
            let reach = if seg.motion.rotation_angle() > TAU { TAU / seg.motion.rotation_angle() } else { 1.0 };
            for s in 0..=PROJECTION_STEPS {
                let f = reach * s as f64 / PROJECTION_STEPS as f64;
                let gap = pose_gap(&(start * seg.motion.exp_fraction(f)), &t_world_funcstart);
                if gap < best.0 {
                    best = (gap, j, f);
                }
            }
        }
        let (_, j, f) = best;
        // The contact component: the segments before j and the share of j up to the functional start.
        let mut contact: Vec<ScrewMotion> = segs[1..j].iter().map(|s| s.motion).collect();
        let share = ScrewMotion::new(segs[j].motion.axis, segs[j].motion.theta * f);
        if !negligible(&share) {
            contact.push(share);
        }
        let mut functional = Vec::new();
        // The rest of segment j after the functional start: its own axis, the remaining share of its angle.
        let rest = ScrewMotion::new(segs[j].motion.axis, segs[j].motion.theta * (1.0 - f));
        if !negligible(&rest) {
            functional.push(rest);
        }
        functional.extend(segs[j + 1..m - 1].iter().map(|s| s.motion));
        (t_world_funcstart, functional, contact)
    };
    Ok(DemoComponents {
        segments: segs,
        t_world_prepstart,
        t_world_prepend,
        t_world_funcstart,
        t_world_funcend,
        t_world_finend,
        functional,
        contact,
    })
}

/// The learned trajectory of a skill (paper 2.1.2, Figure 2A): the peripheral components as end poses relative to
/// the functional component, and the functional component as screw motions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryTemplate {
    /// Start of the preparation component in the functional-start frame.
    pub t_funcstart_prepstart: Pose,
    /// End of the preparation component in the functional-start frame (the identity for Non-Pose-Based tasks,
    /// whose contact component has no motion). With a learned [`TrajectoryTemplate::contact`] path it is that
    /// path's start, `(Π exp(contact))⁻¹`, and [`TrajectoryTemplate::t_funcstart_prepend_of`] says which applies.
    pub t_funcstart_prepend: Pose,
    /// Pose-Based tasks whose demonstrations reach the contact pose through two or more segments (a scoop slid in
    /// under the object, then turned up): the contact component as those segments, each in the body frame of the
    /// pose where it begins, ending at the functional start. Empty: the contact component is the one screw
    /// interpolating the preparation's end and the functional start (paper 2.2.1.1). The paper interpolates
    /// always; one screw from a scoop's approach to its upright pose swings the cup along an arc that dips about
    /// a fifth of the approach's length below both ends, through the table.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub contact: Vec<ScrewMotion>,
    /// The functional segments, each in the body frame of the pose where it begins. Empty for Infinite-Goal tasks,
    /// whose functional component is set by the goal.
    pub functional: Vec<ScrewMotion>,
    /// End of the finishing component in the functional-end frame.
    pub t_funcend_finend: Pose,
}

impl TrajectoryTemplate {
    /// The functional end relative to the functional start, composing the template's segments.
    pub fn t_funcstart_funcend(&self) -> Pose {
        compose(&self.functional)
    }

    /// The end of the preparation in the functional-start frame: the start of the learned contact path when there
    /// is one (so that the path ends at the functional start exactly), else [`TrajectoryTemplate::t_funcstart_prepend`].
    pub fn t_funcstart_prepend_of(&self) -> Pose {
        if self.contact.is_empty() { self.t_funcstart_prepend } else { compose(&self.contact).inverse() }
    }
}

/// The motion of screw motions applied one after the other, each in the body frame of the pose where it begins.
fn compose(motions: &[ScrewMotion]) -> Pose {
    motions.iter().fold(Pose::identity(), |t, m| t * m.exp())
}

/// A demonstration left out of the template, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Exclusion {
    /// The demonstration's index in the input.
    pub index: usize,
    /// Which stage left it out: `"taxonomy"`, `"template"`, `"contact pose"`.
    pub stage: String,
    /// Why, in words.
    pub reason: String,
}

/// Builds the template from the components of the demonstrations (paper 2.2.1.1, parametrisation stage).
///
/// The functional components of Infinite-Goal tasks are ignored. For the other tasks the demonstrations whose
/// number of functional segments is the majority's are kept (a tie goes to the smaller number), each segment is
/// averaged over them ([`screw_motion_mean`]), and so are the three peripheral poses ([`pose_mean`]). Returns the
/// template and the indices kept; the others are pushed to `excluded`.
pub fn learn_template(
    demos: &[(usize, DemoComponents)],
    category: TaskCategory,
    excluded: &mut Vec<Exclusion>,
) -> Result<(TrajectoryTemplate, Vec<usize>), LearnError> {
    let kept: Vec<&(usize, DemoComponents)> = if category == TaskCategory::InfiniteGoal {
        demos.iter().collect()
    } else {
        let majority = most_common(demos.iter().map(|(_, c)| c.functional.len()));
        let mut kept = Vec::new();
        for d in demos {
            if d.1.functional.len() == majority {
                kept.push(d);
            } else {
                excluded.push(Exclusion {
                    index: d.0,
                    stage: "template".into(),
                    reason: format!(
                        "{} functional segment(s) where the majority of the demonstrations have {majority}",
                        d.1.functional.len()
                    ),
                });
            }
        }
        kept
    };
    if kept.is_empty() {
        return Err(LearnError::AllExcluded { stage: "template" });
    }
    let average = |what: &'static str, f: &dyn Fn(&DemoComponents) -> Pose| {
        let poses: Vec<Pose> = kept.iter().map(|(_, c)| f(c)).collect();
        pose_mean(&poses).map_err(|source| LearnError::Average { what, source })
    };
    let t_funcstart_prepstart =
        average("start of the preparation", &|c| c.t_world_funcstart.inverse() * c.t_world_prepstart)?;
    let mut t_funcstart_prepend =
        average("end of the preparation", &|c| c.t_world_funcstart.inverse() * c.t_world_prepend)?;
    let t_funcend_finend = average("end of the finishing", &|c| c.t_world_funcend.inverse() * c.t_world_finend)?;
    let functional = if category == TaskCategory::InfiniteGoal {
        Vec::new()
    } else {
        let n = kept[0].1.functional.len();
        (0..n)
            .map(|k| {
                let motions: Vec<ScrewMotion> = kept.iter().map(|(_, c)| c.functional[k]).collect();
                screw_motion_mean(&motions).map_err(|source| LearnError::Average { what: "functional segment", source })
            })
            .collect::<Result<Vec<_>, _>>()?
    };
    // A Finite-Goal or Non-Pose-Based skill moves the manipulandum (or acts on it) by its functional screw motions;
    // with none the skill would be a jump from the contact pose to the finishing, and its file unreadable
    // (`Skill::from_ron` refuses it). The demonstrations' functional component came out empty: say so.
    if category != TaskCategory::InfiniteGoal && functional.is_empty() {
        return Err(LearnError::NoFunctionalMotion { category });
    }
    let contact = contact_path(&kept)?;
    if !contact.is_empty() {
        t_funcstart_prepend = compose(&contact).inverse();
    }
    Ok((
        TrajectoryTemplate { t_funcstart_prepstart, t_funcstart_prepend, functional, t_funcend_finend, contact },
        kept.iter().map(|(i, _)| *i).collect(),
    ))
}

/// The most common of the numbers, a tie to the smaller; 0 for none.
fn most_common(numbers: impl Iterator<Item = usize>) -> usize {
    let mut counts: Vec<(usize, usize)> = Vec::new();
    for k in numbers {
        match counts.iter_mut().find(|(n, _)| *n == k) {
            Some(entry) => entry.1 += 1,
            None => counts.push((k, 1)),
        }
    }
    counts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    counts.first().map_or(0, |c| c.0)
}

/// The learned contact path ([`TrajectoryTemplate::contact`]): each segment averaged over the kept demonstrations
/// whose contact component has the most common number of segments (a tie goes to the smaller number), when that
/// number is two or more; otherwise none, and the contact component is interpolated as in the paper. The
/// demonstrations with another number still count for the rest of the template.
fn contact_path(kept: &[&(usize, DemoComponents)]) -> Result<Vec<ScrewMotion>, LearnError> {
    let n = most_common(kept.iter().map(|(_, c)| c.contact.len()));
    if n < 2 {
        return Ok(Vec::new());
    }
    let with_n: Vec<&DemoComponents> = kept.iter().map(|(_, c)| c).filter(|c| c.contact.len() == n).collect();
    (0..n)
        .map(|k| {
            let motions: Vec<ScrewMotion> = with_n.iter().map(|c| c.contact[k]).collect();
            screw_motion_mean(&motions).map_err(|source| LearnError::Average { what: "contact segment", source })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, UnitQuaternion};

    #[test]
    fn a_circle_in_eight_steps_is_one_segment_of_two_pi() {
        let axis = ScrewAxis::rotation(&Point3::new(0.04, 0.0, 0.0), &Vector3::z(), 0.0).unwrap();
        let start = Pose::translation(0.5, 0.1, 0.2);
        let mut kf: Vec<Pose> =
            (0..=8).map(|k| ScrewMotion::new(axis, TAU * k as f64 / 8.0).apply_body(&start)).collect();
        // Then a straight lift, and a repeated keyframe in between.
        let top = kf[8] * Pose::translation(0.0, 0.0, 0.1);
        kf.push(kf[8]);
        kf.push(top);
        let segs = segments(&kf, &ScrewSegmentParams::default());
        assert_eq!(segs.len(), 2);
        assert_eq!((segs[0].first_keyframe, segs[0].last_keyframe), (0, 9));
        assert!((segs[0].motion.theta - TAU).abs() < 1e-9);
        assert!((segs[0].motion.axis.to_vector() - axis.to_vector()).norm() < 1e-9);
        assert!(segs[1].motion.axis.is_translation() && (segs[1].motion.theta - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_small_rotation_with_a_move_is_a_translation() {
        let a = Pose::identity();
        let wobble = UnitQuaternion::from_scaled_axis(Vector3::new(0.02, 0.0, 0.0)); // 1.1°
        let b = Pose::from_parts(nalgebra::Translation3::new(0.0, 0.03, 0.0), wobble);
        let m = step_motion(&a, &b, &ScrewSegmentParams::default()).unwrap();
        assert!(m.axis.is_translation());
        assert!((m.theta - 0.03).abs() < 1e-15);
        assert!(step_motion(&a, &Pose::translation(0.0005, 0.0, 0.0), &ScrewSegmentParams::default()).is_none());
    }

    #[test]
    fn v_parts_near_the_zero_threshold_agree() {
        let tol = AxisTolerance::default();
        let r = |radius: f64| ScrewAxis::rotation(&Point3::new(radius, 0.0, 0.0), &Vector3::z(), 0.0).unwrap();
        // |v| = 0.0099 and 0.0101: both tristar-geom's rule and the absolute rule say yes.
        assert!(r(0.0099).agrees_with(&r(0.0101), &tol));
        assert!(axes_agree(&r(0.0099), &r(0.0101), &tol));
        assert!(!axes_agree(&r(0.0099), &r(-0.0101), &tol));
    }
}
