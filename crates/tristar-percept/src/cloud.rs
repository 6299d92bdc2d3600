//! Point clouds: points with optional per-point normals and covariances.

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{PerceptError, Result};

/// The centroid (the mean) of `points`, or `None` for none.
pub fn centroid(points: impl IntoIterator<Item = Point3<f64>>) -> Option<Point3<f64>> {
    let (s, n) = points.into_iter().fold((Vector3::zeros(), 0usize), |(s, n), p| (s + p.coords, n + 1));
    (n > 0).then(|| Point3::from(s / n as f64))
}

/// A point cloud in metres, with optional unit normals and 3x3 covariances (one per point).
///
/// Every constructor checks that coordinates are finite and that attribute arrays have one entry per point, so
/// the algorithms downstream never see a NaN from outside input.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PointCloud {
    points: Vec<Point3<f64>>,
    normals: Option<Vec<Vector3<f64>>>,
    covariances: Option<Vec<Matrix3<f64>>>,
}

impl PointCloud {
    /// A cloud of points without normals. Fails with [`PerceptError::NonFinite`] on a NaN or infinite coordinate.
    pub fn new(points: Vec<Point3<f64>>) -> Result<Self> {
        check_finite_points("point", &points)?;
        Ok(Self { points, normals: None, covariances: None })
    }

    /// A cloud of points with normals (normalised here; a zero normal stays zero).
    pub fn with_normals(points: Vec<Point3<f64>>, normals: Vec<Vector3<f64>>) -> Result<Self> {
        let mut c = Self::new(points)?;
        c.set_normals(normals)?;
        Ok(c)
    }

    /// A cloud from `[x, y, z]` rows.
    pub fn from_slice(points: &[[f64; 3]]) -> Result<Self> {
        Self::new(points.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect())
    }

    /// Internal constructor for data the crate produced itself (already finite).
    pub(crate) fn from_parts_unchecked(
        points: Vec<Point3<f64>>,
        normals: Option<Vec<Vector3<f64>>>,
        covariances: Option<Vec<Matrix3<f64>>>,
    ) -> Self {
        Self { points, normals, covariances }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the cloud has no point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The points.
    pub fn points(&self) -> &[Point3<f64>] {
        &self.points
    }

    /// The normals, if any.
    pub fn normals(&self) -> Option<&[Vector3<f64>]> {
        self.normals.as_deref()
    }

    /// The covariances, if any.
    pub fn covariances(&self) -> Option<&[Matrix3<f64>]> {
        self.covariances.as_deref()
    }

    /// Sets normals (one per point, normalised here).
    pub fn set_normals(&mut self, mut normals: Vec<Vector3<f64>>) -> Result<()> {
        if normals.len() != self.points.len() {
            return Err(PerceptError::LengthMismatch {
                what: "normals",
                got: normals.len(),
                expected: self.points.len(),
            });
        }
        for (i, n) in normals.iter_mut().enumerate() {
            if !(n.x.is_finite() && n.y.is_finite() && n.z.is_finite()) {
                return Err(PerceptError::NonFinite { what: "normal", index: i });
            }
            let l = n.norm();
            if l > 0.0 {
                *n /= l;
            }
        }
        self.normals = Some(normals);
        Ok(())
    }

    /// Sets covariances (one per point).
    pub fn set_covariances(&mut self, covariances: Vec<Matrix3<f64>>) -> Result<()> {
        if covariances.len() != self.points.len() {
            return Err(PerceptError::LengthMismatch {
                what: "covariances",
                got: covariances.len(),
                expected: self.points.len(),
            });
        }
        if let Some(i) = covariances.iter().position(|c| c.iter().any(|v| !v.is_finite())) {
            return Err(PerceptError::NonFinite { what: "covariance", index: i });
        }
        self.covariances = Some(covariances);
        Ok(())
    }

    /// Drops the normals.
    pub fn clear_normals(&mut self) {
        self.normals = None;
    }

    /// Drops the covariances.
    pub fn clear_covariances(&mut self) {
        self.covariances = None;
    }

    /// Points as `[x, y, z]` rows (the layout the k-d tree stores).
    pub fn to_arrays(&self) -> Vec<[f64; 3]> {
        self.points.iter().map(|p| [p.x, p.y, p.z]).collect()
    }

    /// The centroid, or `None` for an empty cloud.
    pub fn centroid(&self) -> Option<Point3<f64>> {
        centroid(self.points.iter().copied())
    }

    /// The cloud with every point (and normal, and covariance) moved by `t_b_a`: a cloud given in frame a comes
    /// back in frame b.
    pub fn transformed(&self, t_b_a: &Isometry3<f64>) -> Self {
        let points = self.points.iter().map(|p| t_b_a * p).collect();
        let normals = self.normals.as_ref().map(|ns| ns.iter().map(|n| t_b_a.rotation * n).collect());
        let covariances = self.covariances.as_ref().map(|cs| {
            let r = t_b_a.rotation.to_rotation_matrix().into_inner();
            cs.iter().map(|c| r * c * r.transpose()).collect()
        });
        Self { points, normals, covariances }
    }

    /// The sub-cloud of the given indices, in that order (attributes kept). Indices out of range are an error.
    pub fn select(&self, indices: &[usize]) -> Result<Self> {
        if let Some(&bad) = indices.iter().find(|&&i| i >= self.points.len()) {
            return Err(PerceptError::InvalidParameter {
                name: "indices",
                message: format!("index {bad} out of range for {} points", self.points.len()),
            });
        }
        Ok(Self {
            points: indices.iter().map(|&i| self.points[i]).collect(),
            normals: self.normals.as_ref().map(|v| indices.iter().map(|&i| v[i]).collect()),
            covariances: self.covariances.as_ref().map(|v| indices.iter().map(|&i| v[i]).collect()),
        })
    }

    /// The sub-cloud of the points where `keep[i]` is true.
    pub fn filter_mask(&self, keep: &[bool]) -> Result<Self> {
        if keep.len() != self.len() {
            return Err(PerceptError::LengthMismatch { what: "mask", got: keep.len(), expected: self.len() });
        }
        let idx: Vec<usize> = keep.iter().enumerate().filter(|(_, k)| **k).map(|(i, _)| i).collect();
        self.select(&idx)
    }

    /// Appends another cloud. Attributes survive only when both clouds have them.
    pub fn extend(&mut self, other: &PointCloud) {
        let both_n = self.normals.is_some() && other.normals.is_some();
        let both_c = self.covariances.is_some() && other.covariances.is_some();
        self.points.extend_from_slice(&other.points);
        if both_n {
            if let (Some(a), Some(b)) = (self.normals.as_mut(), other.normals.as_ref()) {
                a.extend_from_slice(b);
            }
        } else {
            self.normals = None;
        }
        if both_c {
            if let (Some(a), Some(b)) = (self.covariances.as_mut(), other.covariances.as_ref()) {
                a.extend_from_slice(b);
            }
        } else {
            self.covariances = None;
        }
    }
}

pub(crate) fn check_finite_points(what: &'static str, points: &[Point3<f64>]) -> Result<()> {
    match points.iter().position(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite())) {
        Some(index) => Err(PerceptError::NonFinite { what, index }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn nan_point_is_an_error() {
        let e = PointCloud::new(vec![Point3::new(0.0, 0.0, 0.0), Point3::new(f64::NAN, 0.0, 0.0)]).unwrap_err();
        assert!(matches!(e, PerceptError::NonFinite { what: "point", index: 1 }));
    }

    #[test]
    fn normals_length_mismatch() {
        let e = PointCloud::with_normals(vec![Point3::origin()], vec![]).unwrap_err();
        assert!(matches!(e, PerceptError::LengthMismatch { .. }));
    }

    #[test]
    fn transform_moves_points_and_rotates_normals() {
        let c = PointCloud::with_normals(vec![Point3::new(1.0, 0.0, 0.0)], vec![Vector3::new(0.0, 0.0, 2.0)]).unwrap();
        let t = Isometry3::from_parts(
            Translation3::new(0.0, 1.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
        );
        let m = c.transformed(&t);
        assert_relative_eq!(m.points()[0], Point3::new(1.0, 1.0, 0.0), epsilon = 1e-12);
        assert_relative_eq!(m.normals().unwrap()[0], Vector3::new(0.0, -1.0, 0.0), epsilon = 1e-12);
    }

    #[test]
    fn extend_drops_attribute_missing_on_one_side() {
        let mut a = PointCloud::with_normals(vec![Point3::origin()], vec![Vector3::z()]).unwrap();
        let b = PointCloud::new(vec![Point3::new(1.0, 0.0, 0.0)]).unwrap();
        a.extend(&b);
        assert_eq!(a.len(), 2);
        assert!(a.normals().is_none());
    }
}
