//! Cloud filters: voxel down-sampling, statistical and radius outlier removal, Euclidean clustering, box crop.

use std::collections::HashMap;

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result, check_positive};
use crate::kdtree::KdTree;

/// One point per occupied voxel of edge `voxel_size`: the centroid of the voxel's points (normals averaged and
/// renormalised; covariances dropped). Voxels come out in the order of their first point, so the result is
/// deterministic.
pub fn voxel_down_sample(cloud: &PointCloud, voxel_size: f64) -> Result<PointCloud> {
    check_positive("voxel_size", voxel_size)?;
    if cloud.is_empty() {
        return Err(PerceptError::Empty { what: "cloud" });
    }
    let inv = 1.0 / voxel_size;
    let mut map: HashMap<[i64; 3], usize> = HashMap::new();
    let mut sums: Vec<(Vector3<f64>, Vector3<f64>, usize)> = Vec::new();
    let normals = cloud.normals();
    for (i, p) in cloud.points().iter().enumerate() {
        let key = [(p.x * inv).floor() as i64, (p.y * inv).floor() as i64, (p.z * inv).floor() as i64];
        let slot = *map.entry(key).or_insert_with(|| {
            sums.push((Vector3::zeros(), Vector3::zeros(), 0));
            sums.len() - 1
        });
        let s = &mut sums[slot];
        s.0 += p.coords;
        if let Some(ns) = normals {
            // align signs with the first normal of the voxel before averaging
            let n = ns[i];
            s.1 += if s.2 > 0 && s.1.dot(&n) < 0.0 { -n } else { n };
        }
        s.2 += 1;
    }
    let pts = sums.iter().map(|s| Point3::from(s.0 / s.2 as f64)).collect();
    let ns = normals.map(|_| sums.iter().map(|s| s.1.try_normalize(0.0).unwrap_or_else(Vector3::z)).collect());
    Ok(PointCloud::from_parts_unchecked(pts, ns, None))
}

/// Indices of points whose mean distance to their `k` nearest neighbours is within `std_ratio` standard deviations
/// of the cloud-wide mean (PCL/Open3D statistical outlier removal). Returns the kept indices, ascending.
pub fn statistical_outlier_indices(cloud: &PointCloud, k: usize, std_ratio: f64) -> Result<Vec<usize>> {
    if k == 0 {
        return Err(PerceptError::InvalidParameter { name: "k", message: "must be >= 1".into() });
    }
    if cloud.len() <= k {
        return Err(PerceptError::TooFewPoints {
            what: "statistical outlier removal",
            needed: k + 1,
            got: cloud.len(),
        });
    }
    let tree = KdTree::new(cloud.points())?;
    let mean_d: Vec<f64> = cloud
        .points()
        .par_iter()
        .with_min_len(256)
        .map(|p| {
            let nn = tree.knn(p, k + 1);
            nn.iter().skip(1).map(|n| n.distance_squared.sqrt()).sum::<f64>() / k as f64
        })
        .collect();
    let n = mean_d.len() as f64;
    let mu = mean_d.iter().sum::<f64>() / n;
    let sd = (mean_d.iter().map(|d| (d - mu) * (d - mu)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
    let lim = mu + std_ratio * sd;
    Ok((0..mean_d.len()).filter(|&i| mean_d[i] <= lim).collect())
}

/// The cloud without statistical outliers (see [`statistical_outlier_indices`]).
pub fn remove_statistical_outliers(cloud: &PointCloud, k: usize, std_ratio: f64) -> Result<PointCloud> {
    cloud.select(&statistical_outlier_indices(cloud, k, std_ratio)?)
}

/// The cloud without points that have fewer than `min_neighbors` other points within `radius`.
pub fn remove_radius_outliers(cloud: &PointCloud, radius: f64, min_neighbors: usize) -> Result<PointCloud> {
    check_positive("radius", radius)?;
    if cloud.is_empty() {
        return Err(PerceptError::Empty { what: "cloud" });
    }
    let tree = KdTree::new(cloud.points())?;
    let keep: Vec<bool> = cloud
        .points()
        .par_iter()
        .map_init(Vec::new, |buf, p| {
            tree.within_unsorted_into(p, radius, buf);
            buf.len() > min_neighbors
        })
        .collect();
    cloud.filter_mask(&keep)
}

/// Euclidean clustering: connected components of the graph linking points closer than `tolerance`. Clusters with
/// fewer than `min_size` or more than `max_size` points are dropped. Clusters come largest first (ties: by
/// smallest point index); indices inside a cluster ascend.
pub fn euclidean_clusters(
    cloud: &PointCloud,
    tolerance: f64,
    min_size: usize,
    max_size: usize,
) -> Result<Vec<Vec<usize>>> {
    check_positive("tolerance", tolerance)?;
    if cloud.is_empty() {
        return Ok(Vec::new());
    }
    let tree = KdTree::new(cloud.points())?;
    let n = cloud.len();
    let mut label = vec![usize::MAX; n];
    let mut clusters = Vec::new();
    let mut buf = Vec::new();
    for seed in 0..n {
        if label[seed] != usize::MAX {
            continue;
        }
        let id = clusters.len();
        label[seed] = id;
        let mut members = vec![seed];
        let mut head = 0;
        while head < members.len() {
            let i = members[head];
            head += 1;
            tree.within_unsorted_into(&cloud.points()[i], tolerance, &mut buf);
            for &j in &buf {
                if label[j] == usize::MAX {
                    label[j] = id;
                    members.push(j);
                }
            }
        }
        members.sort_unstable();
        clusters.push(members);
    }
    clusters.retain(|c| c.len() >= min_size && c.len() <= max_size);
    clusters.sort_by(|a, b| b.len().cmp(&a.len()).then(a[0].cmp(&b[0])));
    Ok(clusters)
}

/// The points inside the axis-aligned box `[min, max]` (inclusive).
pub fn crop_box(cloud: &PointCloud, min: &Point3<f64>, max: &Point3<f64>) -> Result<PointCloud> {
    let keep: Vec<bool> = cloud.points().iter().map(|p| (0..3).all(|a| p[a] >= min[a] && p[a] <= max[a])).collect();
    cloud.filter_mask(&keep)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize, step: f64, offset: Vector3<f64>) -> Vec<Point3<f64>> {
        let mut v = Vec::new();
        for i in 0..n {
            for j in 0..n {
                v.push(Point3::new(i as f64 * step, j as f64 * step, 0.0) + offset);
            }
        }
        v
    }

    #[test]
    fn voxel_grid_averages() {
        let c = PointCloud::new(grid(10, 0.01, Vector3::new(0.0005, 0.0005, 0.0))).unwrap();
        let d = voxel_down_sample(&c, 0.02).unwrap();
        assert_eq!(d.len(), 25);
        assert!((d.points()[0].x - 0.0055).abs() < 1e-12);
    }

    #[test]
    fn outliers_are_removed() {
        let mut pts = grid(20, 0.01, Vector3::zeros());
        pts.push(Point3::new(0.1, 0.1, 0.5));
        pts.push(Point3::new(-0.4, 0.1, 0.0));
        let c = PointCloud::new(pts).unwrap();
        let keep = statistical_outlier_indices(&c, 8, 2.0).unwrap();
        assert_eq!(keep.len(), 400);
        assert!(keep.iter().all(|&i| i < 400));
        assert_eq!(remove_radius_outliers(&c, 0.015, 2).unwrap().len(), 400);
    }

    #[test]
    fn clusters_split_by_gap() {
        let mut pts = grid(5, 0.01, Vector3::zeros());
        pts.extend(grid(4, 0.01, Vector3::new(1.0, 0.0, 0.0)));
        pts.push(Point3::new(5.0, 5.0, 5.0));
        let c = PointCloud::new(pts).unwrap();
        let cl = euclidean_clusters(&c, 0.015, 2, usize::MAX).unwrap();
        assert_eq!(cl.len(), 2);
        assert_eq!(cl[0].len(), 25);
        assert_eq!(cl[1].len(), 16);
        assert_eq!(crop_box(&c, &Point3::new(0.5, -1.0, -1.0), &Point3::new(2.0, 1.0, 1.0)).unwrap().len(), 16);
    }
}
