//! Contact areas by proximity (paper 2.2.1.2) and the Pose-Based touch adjustment (2.2.2.2), on sampled surface
//! points with tristar-percept's k-d tree. Distances are the exact nearest ones
//! ([`KdTree::nearest_exact`]): they are compared with thresholds.

use nalgebra::{Point3, Translation3, Vector3};
use serde::{Deserialize, Serialize};
use tristar_geom::Pose;
use tristar_percept::KdTree;

/// Thresholds of contact areas by proximity, those of the authors' code (`pointcloud_util.contact_surface`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ProximityParams {
    /// A tool point is in contact when its distance to the manipulandum is below max(`factor` · d_min,
    /// `tool_min_distance`), d_min being the least distance between the two objects. Default 1.2.
    pub factor: f64,
    /// Default 5 mm.
    pub tool_min_distance: f64,
    /// A manipulandum point is in contact when its distance to the tool's contact points is below
    /// max(`factor` · d_min, `manipulandum_min_distance`). Default 3 mm.
    pub manipulandum_min_distance: f64,
    /// The container case: when the overlap of the two bounding boxes (in the manipulandum frame) holds more than
    /// this share of the tool's box, the tool's contact points are those inside the manipulandum's box. Default 0.3.
    pub container_overlap: f64,
}

impl Default for ProximityParams {
    fn default() -> Self {
        Self { factor: 1.2, tool_min_distance: 5e-3, manipulandum_min_distance: 3e-3, container_overlap: 0.3 }
    }
}

/// The learned contact areas: indices into the skill's [`ObjectGeometry`](crate::ObjectGeometry) point sets, the
/// union over the demonstrations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactAreas {
    /// Indices of the tool's contact points, sorted.
    pub tool: Vec<usize>,
    /// Indices of the manipulandum's contact points, sorted.
    pub manipulandum: Vec<usize>,
    /// The median over the demonstrations of the least distance between the tool and the manipulandum at the
    /// contact pose (m): what "touching" means for these point samples.
    pub contact_distance: f64,
}

/// The distance from `q` to the nearest point of `cloud` (m).
fn nearest_distance(cloud: &KdTree, q: &Point3<f64>) -> f64 {
    cloud.nearest_exact(q).distance_squared.max(0.0).sqrt()
}

fn aabb(points: impl Iterator<Item = Point3<f64>>) -> (Vector3<f64>, Vector3<f64>) {
    points.fold((Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY)), |(lo, hi), p| {
        (lo.inf(&p.coords), hi.sup(&p.coords))
    })
}

fn volume(lo: &Vector3<f64>, hi: &Vector3<f64>) -> f64 {
    (hi - lo).map(|x| x.max(0.0)).product()
}

/// The contact area of one demonstration: the tool points near the manipulandum and the manipulandum points near
/// those, given the manipulandum's pose in the tool frame. Returns (tool indices, manipulandum indices, d_min).
pub(crate) fn contact_area(
    tool_points: &[Point3<f64>],
    man_points: &[Point3<f64>],
    man_cloud: &KdTree,
    t_tool_man: &Pose,
    params: &ProximityParams,
) -> (Vec<usize>, Vec<usize>, f64) {
    let t_man_tool = t_tool_man.inverse();
    let tool_in_man: Vec<Point3<f64>> = tool_points.iter().map(|p| t_man_tool * p).collect();
    let dist: Vec<f64> = tool_in_man.iter().map(|p| nearest_distance(man_cloud, p)).collect();
    let d_min = dist.iter().copied().fold(f64::INFINITY, f64::min);
    let (tlo, thi) = aabb(tool_in_man.iter().copied());
    let (mlo, mhi) = aabb(man_points.iter().copied());
    let overlap = volume(&tlo.sup(&mlo), &thi.inf(&mhi));
    let tool_volume = volume(&tlo, &thi);
    let tool: Vec<usize> = if tool_volume > 0.0 && overlap / tool_volume > params.container_overlap {
        (0..tool_points.len())
            .filter(|&i| {
                let p = tool_in_man[i].coords;
                (0..3).all(|a| p[a] >= mlo[a] && p[a] <= mhi[a])
            })
            .collect()
    } else {
        let r = (params.factor * d_min).max(params.tool_min_distance);
        (0..tool_points.len()).filter(|&i| dist[i] < r).collect()
    };
    let contact_points: Vec<Point3<f64>> = tool.iter().map(|&i| tool_in_man[i]).collect();
    let man: Vec<usize> = match KdTree::new(&contact_points) {
        Ok(contact) if !tool.is_empty() => {
            let r = (params.factor * d_min).max(params.manipulandum_min_distance);
            // Only points in the contact set's box, grown by r, can be within r of it.
            let (lo, hi) = aabb(contact_points.iter().copied());
            let (lo, hi) = (lo.add_scalar(-r), hi.add_scalar(r));
            (0..man_points.len())
                .filter(|&i| {
                    let p = man_points[i].coords;
                    (0..3).all(|a| p[a] >= lo[a] && p[a] <= hi[a]) && nearest_distance(&contact, &man_points[i]) < r
                })
                .collect()
        }
        _ => Vec::new(),
    };
    (tool, man, d_min)
}

/// The least distance from the given tool points (tool frame) to the manipulandum, with the tool at `t_man_tool`.
pub(crate) fn least_distance(tool_points: &[Point3<f64>], man_cloud: &KdTree, t_man_tool: &Pose) -> f64 {
    tool_points.iter().map(|p| nearest_distance(man_cloud, &(t_man_tool * p))).fold(f64::INFINITY, f64::min)
}

/// The touch adjustment of a Pose-Based contact pose (paper 2.2.2.2): how far to slide the tool along the unit
/// world direction `direction` (m, negative = back) so that its contact points come to `target` of the
/// manipulandum, approaching from `search` behind.
///
/// Sphere tracing: the least distance changes by at most the slide, so sliding by (distance − target) never passes
/// the first touch; it stops within 0.01 mm of it. `None` when the tool is already that close at `search` behind,
/// or never comes that close within `search` ahead.
pub(crate) fn touch_offset(
    tool_contact: &[Point3<f64>],
    man_cloud: &KdTree,
    t_world_man: &Pose,
    t_world_tool: &Pose,
    direction: &Vector3<f64>,
    target: f64,
    search: f64,
) -> Option<f64> {
    let t_man_world = t_world_man.inverse();
    let at = |s: f64| {
        let moved = Translation3::from(direction * s) * t_world_tool;
        least_distance(tool_contact, man_cloud, &(t_man_world * moved))
    };
    let mut s = -search;
    if at(s) <= target {
        return None;
    }
    for _ in 0..10_000 {
        let gap = at(s) - target;
        if gap <= 1e-5 {
            return Some(s);
        }
        s += gap.max(1e-5);
        if s > search {
            return None;
        }
    }
    None
}

/// The object models, when the caller has them: the touch adjustment is then measured on the meshes, not on the
/// skill's point samples ([`touch_offset_on_meshes`]).
#[derive(Debug, Clone, Copy)]
pub struct ContactMeshes<'a> {
    /// The tool's closed mesh, in the tool frame (the frame of [`crate::ObjectGeometry::tool_points`]).
    pub tool: &'a tristar_percept::TriangleMesh,
    /// The manipulandum's closed mesh, in its frame.
    pub manipulandum: &'a tristar_percept::TriangleMesh,
}

/// The touch adjustment on the object models: how far to slide the tool along the unit world direction `direction`
/// (m, negative = back) so that the two meshes just touch, approaching from `search` behind.
///
/// The time of impact of the tool's mesh translated towards the manipulandum's
/// ([`tristar_percept::TriangleMesh::translation_to_touch`]): exact for every pair of features, where the 3 mm
/// spacing of point samples is not (two 3,000-point samples of a puck and a plunger measured the same gap 0.3-0.5 mm
/// differently depending on the puck's yaw), and where the vertices alone are not either: a rake's bar pressed
/// flat on a can's side touches it between the bar's corners and the can's rims, and a gap measured from vertices
/// let the bar 1 cm into the can. `None` when the meshes already touch at `search` behind, or never within `search`
/// ahead.
pub fn touch_offset_on_meshes(
    meshes: &ContactMeshes,
    t_world_man: &Pose,
    t_world_tool: &Pose,
    direction: &Vector3<f64>,
    search: f64,
) -> Option<f64> {
    let back = Translation3::from(-direction * search) * t_world_tool;
    let t_man_tool = t_world_man.inverse() * back;
    // The surfaces are cast: one inside the other (surfaces apart) already touches too.
    let inside = meshes.tool.vertices().first().is_some_and(|v| meshes.manipulandum.contains(&(t_man_tool * v)))
        || meshes.manipulandum.vertices().first().is_some_and(|v| meshes.tool.contains(&(t_man_tool.inverse() * v)));
    if inside {
        return None;
    }
    let d_man = t_world_man.rotation.inverse() * direction;
    match meshes.manipulandum.translation_to_touch(&t_man_tool, meshes.tool, &d_man, 2.0 * search)? {
        0.0 => None,
        t => Some(t - search),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(z: f64, half: f64, n: usize) -> Vec<Point3<f64>> {
        let mut pts = Vec::new();
        for i in 0..=n {
            for j in 0..=n {
                let f = |k: usize| -half + 2.0 * half * k as f64 / n as f64;
                pts.push(Point3::new(f(i), f(j), z));
            }
        }
        pts
    }

    #[test]
    fn contact_area_of_a_plate_on_a_plate() {
        // Tool: a 2 cm plate 1.5 mm above a 10 cm plate (the manipulandum, at z = 0), both sampled every 2 mm.
        let tool = grid(0.0, 0.01, 10);
        let man = grid(0.0, 0.05, 50);
        let cloud = KdTree::new(&man).unwrap();
        let t_tool_man = Pose::translation(0.0, 0.0, -0.0015);
        let (t, m, d) = contact_area(&tool, &man, &cloud, &t_tool_man, &ProximityParams::default());
        assert!((d - 0.0015).abs() < 1e-9);
        assert_eq!(t.len(), tool.len());
        // Manipulandum points within 3 mm of the tool plate (2.6 mm sideways at 1.5 mm below): the 11 × 11 points
        // under the plate, one more ring around them, less the ring's four corners (2.8 mm away diagonally).
        assert_eq!(m.len(), 13 * 13 - 4);
        assert!(m.iter().all(|&i| man[i].x.abs() < 0.0121 && man[i].y.abs() < 0.0121));
    }

    #[test]
    fn container_case_takes_the_tool_points_inside() {
        // An open 10 cm box (bottom and two walls sampled) and a tool mostly inside it: the container case.
        let mut bowl = grid(-0.05, 0.05, 20);
        for p in grid(0.0, 0.05, 20) {
            bowl.push(Point3::new(p.z - 0.05, p.x, p.y));
            bowl.push(Point3::new(p.z + 0.05, p.x, p.y));
        }
        let cloud = KdTree::new(&bowl).unwrap();
        // The tool: a 1 cm square rod along its z axis, 10 cm long, its tip 3 cm below the box's centre: 80% of it is
        // inside the box.
        let mut tool = Vec::new();
        for k in 0..=100 {
            for (x, y) in [(-0.005, -0.005), (-0.005, 0.005), (0.005, -0.005), (0.005, 0.005)] {
                tool.push(Point3::new(x, y, 0.001 * k as f64));
            }
        }
        let t_man_tool = Pose::translation(0.0, 0.0, -0.03);
        let (t, m, _) = contact_area(&tool, &bowl, &cloud, &t_man_tool.inverse(), &ProximityParams::default());
        let inside: Vec<usize> = (0..tool.len()).filter(|&i| (t_man_tool * tool[i]).z <= 0.05 + 1e-12).collect();
        assert_eq!(inside.len(), 4 * 81);
        assert_eq!(t, inside);
        // The box's contact points: d_min is the 2 cm from the tip to the bottom, so the bottom points within
        // 1.2 · 2 cm of the rod; the walls are 4.5 cm away.
        assert!(!m.is_empty() && m.iter().all(|&i| bowl[i].z < -0.049), "{}", m.len());
    }

    #[test]
    fn touch_on_meshes_finds_the_exact_gap() {
        // A 2 cm cube (the tool) 7.3 mm above a 10 cm cube's top face, moving down: it touches after 7.3 mm, to
        // 0.01 mm, whatever the samples would say.
        let tool = tristar_percept::shapes::box_mesh(&Vector3::new(0.02, 0.02, 0.02)).unwrap();
        let man = tristar_percept::shapes::box_mesh(&Vector3::new(0.1, 0.1, 0.1)).unwrap();
        let meshes = ContactMeshes { tool: &tool, manipulandum: &man };
        let t_world_man = Pose::translation(0.3, 0.2, 0.0);
        let t_world_tool = Pose::translation(0.3, 0.2, 0.05 + 0.01 + 0.0073);
        let s = touch_offset_on_meshes(&meshes, &t_world_man, &t_world_tool, &-Vector3::z(), 0.05).unwrap();
        assert!((s - 0.0073).abs() < 2e-5, "{s}");
        // Moving sideways it never touches; pulled back 5 cm from inside it is already touching: no offset.
        assert!(touch_offset_on_meshes(&meshes, &t_world_man, &t_world_tool, &Vector3::x(), 0.05).is_none());
        let inside = Pose::translation(0.3, 0.2, 0.0);
        assert!(touch_offset_on_meshes(&meshes, &t_world_man, &inside, &Vector3::x(), 0.05).is_none());
    }

    #[test]
    fn touch_on_meshes_meets_an_edge_between_vertices() {
        // A 10 cm tall box turned 45° about z offers a vertical edge at 2√2 cm from its axis; a plate 1 cm tall and
        // 10 cm wide slides along -x onto it, starting 7 mm away. No vertex meets a face (the edge's ends are 5 cm
        // above and below the plate, the plate's corners pass beside the box): only the edge on the plate's face
        // says where they touch, as a rake's bar meets a can's side.
        let man = tristar_percept::shapes::box_mesh(&Vector3::new(0.04, 0.04, 0.10)).unwrap();
        let tool = tristar_percept::shapes::box_mesh(&Vector3::new(0.004, 0.10, 0.01)).unwrap();
        let meshes = ContactMeshes { tool: &tool, manipulandum: &man };
        let turn = nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_4);
        let t_world_man = Pose::from_parts(Translation3::new(0.3, 0.2, 0.0), turn);
        let edge = 0.02 * std::f64::consts::SQRT_2;
        let t_world_tool = Pose::translation(0.3 + edge + 0.002 + 0.007, 0.2, 0.0);
        let s = touch_offset_on_meshes(&meshes, &t_world_man, &t_world_tool, &-Vector3::x(), 0.05).unwrap();
        assert!((s - 0.007).abs() < 2e-5, "{s}");
    }

    #[test]
    fn touch_slides_the_tool_onto_the_manipulandum() {
        let tool = grid(0.0, 0.01, 10);
        let man = grid(0.0, 0.05, 50);
        let cloud = KdTree::new(&man).unwrap();
        // The tool hovers 20 mm above and moves down: it touches (1 mm) after sliding 19 mm.
        let t_world_tool = Pose::translation(0.3, 0.2, 0.02);
        let t_world_man = Pose::translation(0.3, 0.2, 0.0);
        let s = touch_offset(&tool, &cloud, &t_world_man, &t_world_tool, &-Vector3::z(), 0.001, 0.05).unwrap();
        assert!((s - 0.019).abs() < 2e-5, "{s}");
        // Sliding further would not find the first touch: from 5 cm back it is found again.
        let again = touch_offset(
            &tool,
            &cloud,
            &t_world_man,
            &(Translation3::new(0.0, 0.0, 0.01) * t_world_tool),
            &-Vector3::z(),
            0.001,
            0.05,
        )
        .unwrap();
        assert!((again - 0.029).abs() < 2e-5, "{again}");
        // Already through the plate when pulled 5 cm back upwards? No: pulled back it is 7 cm away.
        assert!(touch_offset(&tool, &cloud, &t_world_man, &t_world_tool, &Vector3::x(), 0.001, 0.05).is_none());
    }
}
