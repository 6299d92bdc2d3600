//! The priors of the three-step alignment (paper 2.3.1 leaves them out; the robot knows them): a manipulandum
//! stays upright, and a tool is held the same way (its grasp point, the anchor, stays with the source's).

use nalgebra::Point3;

use super::{AlignmentObject, ObjectRole, ScaledMapping, ThreeStepAlignment};

/// How far (rad) the direction from the contact area to the grasp point may turn under a mapping (see
/// `ThreeStepAlignment::admissible`): 45°.
pub const ANCHOR_DIRECTION_TOLERANCE: f64 = std::f64::consts::FRAC_PI_4;

impl ThreeStepAlignment {
    /// Whether a mapping keeps the priors: a manipulandum upright ([`Self::manipulandum_up`]), the anchors
    /// together ([`AlignmentObject::anchor`]). `diagonal` is the source box's diagonal; `source_centre` the centroid
    /// of the source's contact area.
    ///
    /// The anchors are together when the scaled mapping brings the substitute's within [`Self::anchor_share`] of
    /// the diagonal of the source's, **and** the substitute is held the same way relative to the part that acts:
    /// under the mapping's rotation alone (what the robot executes: the rigid mapping), the direction from the
    /// substitute point the mapping puts on the source's contact centroid to the substitute's anchor lies within
    /// [`ANCHOR_DIRECTION_TOLERANCE`] of the direction from that centroid to the source's anchor. The scaled test
    /// alone passes orientations whose per-axis scale crushes a long tool across a short side (a chopstick mapped
    /// across a spatula's blade, 20 × scaled in thickness, ⅕ in length, lands its handle near the spatula's; rigidly
    /// it then lies across the stroke).
    pub(super) fn admissible(
        &self,
        mapping: &ScaledMapping,
        source: &AlignmentObject,
        substitute: &AlignmentObject,
        role: ObjectRole,
        diagonal: f64,
        source_centre: &Point3<f64>,
    ) -> bool {
        if role == ObjectRole::Manipulandum
            && let Some(up) = self.manipulandum_up.and_then(|u| u.try_normalize(1e-12))
            && (mapping.rotation() * up).dot(&up) < std::f64::consts::FRAC_1_SQRT_2
        {
            return false;
        }
        if let (Some(a_src), Some(a_sub)) = (source.anchor, substitute.anchor) {
            if (mapping.apply(&a_sub) - a_src).norm() > self.anchor_share * diagonal {
                return false;
            }
            let v_src = a_src - source_centre;
            let v_sub = mapping.rotation() * (a_sub - mapping.invert(source_centre));
            if let (Some(a), Some(b)) = (v_src.try_normalize(1e-9), v_sub.try_normalize(1e-9))
                && a.dot(&b) < ANCHOR_DIRECTION_TOLERANCE.cos()
            {
                return false;
            }
        }
        true
    }
}
