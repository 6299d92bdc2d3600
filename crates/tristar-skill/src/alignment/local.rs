//! Step 2 of the three-step alignment (paper 2.3.1), the local alignment: the two action parts, the substitute's
//! scaled uniformly (the ratio of their longest box sides), registered by tristar-percept's FPFH + RANSAC, then
//! point-to-plane ICP.

use nalgebra::{Point3, Vector3};
use tristar_geom::Pose;
use tristar_percept::bbox::min_volume_obb_of_subset;
use tristar_percept::filter::voxel_down_sample;
use tristar_percept::normals::{NormalOrientation, with_estimated_normals};
use tristar_percept::registration::{
    Fpfh, FpfhParams, IcpParams, RansacParams, compute_fpfh, icp_point_to_plane, register_ransac,
};
use tristar_percept::{PerceptError, PointCloud};

use serde::{Deserialize, Serialize};

use super::{
    AlignmentCandidate, AlignmentError, AlignmentStep, BOX_POINTS, ObjectRole, Problem, ScaledMapping,
    ThreeStepAlignment,
};

/// Parameters of the local step's registration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LocalRegistration {
    /// The voxel of the FPFH + RANSAC stage as a share of the source action part's longest box side. Default 1/22.
    pub voxel_fraction: f64,
    /// RANSAC hypothesis cap. Default 1,000 (the code: 400,000 at five voxel sizes).
    pub ransac_iterations: usize,
    /// ICP iterations of the refinement. Default 30.
    pub icp_iterations: usize,
    /// Seed of RANSAC.
    pub seed: u64,
}

impl Default for LocalRegistration {
    fn default() -> Self {
        Self { voxel_fraction: 1.0 / 22.0, ransac_iterations: 1_000, icp_iterations: 30, seed: 0 }
    }
}

/// Neighbours per FPFH descriptor in step 2 (the nearest within the radius; `register_global` takes 100). On
/// clouds down-sampled at 1/22 of the part, 40 neighbours of a 5-voxel radius still span the part's local
/// shape, and the features cost less than half.
const FPFH_NEIGHBOURS: usize = 40;

/// Step 2's registration: the uniformly scaled mapping of the substitute's action part onto the source's.
pub(super) struct LocalFit {
    /// The mapping.
    pub(super) mapping: ScaledMapping,
    /// The RMSE of the registration's inliers (m).
    pub(super) inlier_rmse: f64,
}

/// The longest side of `points`' box (m).
fn longest_side(points: &[Point3<f64>]) -> Result<f64, AlignmentError> {
    Ok(2.0 * min_volume_obb_of_subset(points, BOX_POINTS)?.half_extents.x)
}

/// A cloud down-sampled at `voxel`, with normals and FPFH features (what `register_global` does before RANSAC).
fn features(cloud: &PointCloud, voxel: f64) -> Result<(PointCloud, Vec<Fpfh>), PerceptError> {
    let d = with_estimated_normals(&voxel_down_sample(cloud, voxel)?, 20, NormalOrientation::AwayFromCentroid)?;
    let f = compute_fpfh(&d, &FpfhParams { radius: 5.0 * voxel, max_neighbors: FPFH_NEIGHBOURS })?;
    Ok((d, f))
}

impl ThreeStepAlignment {
    /// Step 2's registration: the action parts, the substitute's scaled uniformly, registered globally then by ICP.
    fn local_step(
        &self,
        p: &Problem,
        source_action: &[usize],
        sub_action: &[usize],
    ) -> Result<LocalFit, AlignmentError> {
        let a_src: Vec<Point3<f64>> = source_action.iter().map(|&i| p.source.points[i]).collect();
        let a_sub: Vec<Point3<f64>> = sub_action.iter().map(|&i| p.substitute.points[i]).collect();
        // The whole object's box is step 1's; a part needs its own.
        let l_src =
            if a_src.len() == p.source.points.len() { 2.0 * p.obb_src.half_extents.x } else { longest_side(&a_src)? };
        let l_sub = if a_sub.len() == p.substitute.points.len() {
            2.0 * p.obb_sub.half_extents.x
        } else {
            longest_side(&a_sub)?
        };
        if !(l_src > 0.0 && l_sub > 0.0) {
            return Err(AlignmentError::InvalidParameter { name: "action part", expected: "a part with extent" });
        }
        let sigma = l_src / l_sub;
        let scaled: Vec<Point3<f64>> = a_sub.iter().map(|p| Point3::from(p.coords * sigma)).collect();
        let voxel = l_src * self.local.voxel_fraction;
        let (scaled, a_src) = (PointCloud::new(scaled)?, PointCloud::new(a_src)?);
        // Coarse: FPFH + RANSAC on clouds down-sampled at `voxel` (what `register_global` does).
        let (sd, sf) = features(&scaled, voxel)?;
        let (td, tf) = features(&a_src, voxel)?;
        let ransac = RansacParams {
            max_correspondence_distance: 1.5 * voxel,
            max_iterations: self.local.ransac_iterations,
            seed: self.local.seed,
            ..Default::default()
        };
        let coarse = register_ransac(&sd, &td, &sf, &tf, &ransac)?;
        // Fine: point-to-plane ICP on clouds down-sampled at half the voxel, so that the target's normals (k = 10)
        // and the correspondence searches stay cheap; on the bench's pair the full clouds moved the result by
        // less than 0.1°.
        let fine = voxel / 2.0;
        let fs = voxel_down_sample(&scaled, fine)?;
        let ft = with_estimated_normals(&voxel_down_sample(&a_src, fine)?, 10, NormalOrientation::Unoriented)?;
        let icp = IcpParams {
            max_correspondence_distance: 2.0 * voxel,
            max_iterations: self.local.icp_iterations,
            ..Default::default()
        };
        let reg = icp_point_to_plane(&fs, &ft, None, &coarse.t_target_source, &icp)?;
        let mapping = ScaledMapping {
            t_src_frame: reg.t_target_source,
            scale: Vector3::repeat(sigma),
            t_frame_sub: Pose::identity(),
        };
        Ok(LocalFit { mapping, inlier_rmse: reg.inlier_rmse })
    }
}

/// Step 2's candidate, and why the action parts could not be registered when the whole objects were instead.
pub(super) struct LocalStep {
    /// The candidate, or why step 2 failed.
    pub(super) candidate: Result<AlignmentCandidate, String>,
    /// Why the segmented action parts could not be registered ([`super::AlignmentResult::local_fallback`]).
    pub(super) fallback: Option<String>,
}

impl ThreeStepAlignment {
    /// Step 2 on the action parts; when parts cut out by a segmentation cannot be registered (too unlike for
    /// RANSAC's checks: a contact patch against a whole segment), on the whole objects, which is step 2 as it is
    /// without segments.
    pub(super) fn local_with_fallback(
        &self,
        p: &Problem,
        source_action_part: &[usize],
        substitute_action_part: &[usize],
    ) -> LocalStep {
        let all_src: Vec<usize> = (0..p.source.points.len()).collect();
        let all_sub: Vec<usize> = (0..p.substitute.points.len()).collect();
        let segmented = p.role == ObjectRole::Tool && (p.source.segments.is_some() || p.substitute.segments.is_some());
        let parts_are_whole =
            source_action_part.len() == all_src.len() && substitute_action_part.len() == all_sub.len();
        let mut fallback = None;
        let candidate = match self.local_candidate(p, source_action_part, substitute_action_part) {
            Err(e) if segmented && !parts_are_whole => {
                fallback = Some(e.to_string());
                self.local_candidate(p, &all_src, &all_sub)
            }
            r => r,
        }
        .map_err(|e| e.to_string());
        LocalStep { candidate, fallback }
    }

    /// Step 2's candidate from the parts `src_part` and `sub_part`: refused when the mapping does not keep the
    /// priors; contact area 2 is found among `sub_part`.
    fn local_candidate(
        &self,
        p: &Problem,
        src_part: &[usize],
        sub_part: &[usize],
    ) -> Result<AlignmentCandidate, AlignmentError> {
        let fit = self.local_step(p, src_part, sub_part)?;
        let mapping = fit.mapping;
        if !self.admissible(&mapping, p.source, p.substitute, p.role, p.diagonal, &p.c_src) {
            return Err(AlignmentError::InvalidParameter {
                name: "local registration",
                expected: "a mapping that keeps the manipulandum upright and the anchors together",
            });
        }
        let mapped: Vec<Point3<f64>> = p.substitute.points.iter().map(|q| mapping.apply(q)).collect();
        let contact = self.contact_area(p.source_contact, &mapped, sub_part)?;
        Ok(AlignmentCandidate {
            step: AlignmentStep::Local,
            mapping,
            t_src_sub: p.placement.rigid(&mapping, p.source.points, p.source_contact, p.substitute.points, &contact),
            similarity: self.similarity(p.source_contact, &mapped, &contact),
            contact,
            alignment_score: fit.inlier_rmse,
        })
    }
}
