//! A calibrated camera as a real depth sensor's driver describes it: pinhole intrinsics (`fx`, `fy`, `cx`, `cy`,
//! optionally Brown-Conrady distortion) and the pose of its optical frame in the world, `t_world_camera`.
//!
//! Conventions are ROS's and OpenCV's: the optical frame has z forward, x right and y down; pixel `(u, v)` is column
//! `u`, row `v`, and the centre of the top-left pixel is `(0, 0)`, so a point at `(x, y, z)` in the camera frame lands
//! at `u = fx x' + cx`, `v = fy y' + cy` with `(x', y')` the distorted `(x / z, y / z)`.
//!
//! Files: a RON [`Camera`] (`read_camera`, `write_camera`), or the intrinsics from a ROS `sensor_msgs/CameraInfo`
//! in either YAML shape, the calibration file `camera_calibration` writes (`image_width`, `camera_matrix: {data}`,
//! `distortion_coefficients: {data}`) or the message as `ros2 topic echo` prints it (`width`, `k`, `d`; ROS 1's `K`,
//! `D`) ([`read_camera_info`]). A YAML camera file carries its pose as an extra key `t_world_camera: [x, y, z, qx, qy,
//! qz, qw]` (metres, a unit quaternion); `camera_info` has no pose.

use std::path::Path;

use nalgebra::{Point2, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tristar_geom::Pose;

use crate::error::{PerceptError, Result};

/// The version of the camera file format written by this build.
pub const CAMERA_VERSION: u32 = 1;

/// Brown-Conrady lens distortion, OpenCV's `plumb_bob` order: radial `k1`, `k2`, `k3`, tangential `p1`, `p2`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BrownConrady {
    /// Radial, r².
    pub k1: f64,
    /// Radial, r⁴.
    pub k2: f64,
    /// Tangential.
    pub p1: f64,
    /// Tangential.
    pub p2: f64,
    /// Radial, r⁶.
    #[serde(default)]
    pub k3: f64,
}

impl BrownConrady {
    /// The distorted normalised coordinates of the undistorted `(x, y)` (`x = X / Z`, `y = Y / Z`).
    pub fn distort(&self, p: &Point2<f64>) -> Point2<f64> {
        let (x, y) = (p.x, p.y);
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        Point2::new(
            x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x),
            y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y,
        )
    }

    /// The undistorted normalised coordinates whose distortion is `p`: Gauss-Newton on [`BrownConrady::distort`]
    /// from `p`, to 1e-12 or 20 steps (a calibrated lens converges in a few inside its image).
    pub fn undistort(&self, p: &Point2<f64>) -> Point2<f64> {
        let mut q = *p;
        for _ in 0..20 {
            let e = self.distort(&q) - p;
            if e.norm() < 1e-12 {
                break;
            }
            // the Jacobian of distort at q, by central differences (the map is smooth and 2 x 2)
            let h = 1e-7;
            let dx = (self.distort(&Point2::new(q.x + h, q.y)) - self.distort(&Point2::new(q.x - h, q.y))) / (2.0 * h);
            let dy = (self.distort(&Point2::new(q.x, q.y + h)) - self.distort(&Point2::new(q.x, q.y - h))) / (2.0 * h);
            let j = nalgebra::Matrix2::from_columns(&[dx, dy]);
            match j.try_inverse() {
                Some(inv) => q -= inv * e,
                None => break,
            }
        }
        q
    }
}

/// Pinhole intrinsics of an image of `width` x `height` pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PinholeIntrinsics {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point, column (pixels; the top-left pixel's centre is 0).
    pub cx: f64,
    /// Principal point, row.
    pub cy: f64,
    /// Lens distortion; `None` for a rectified or ideal image.
    #[serde(default)]
    pub distortion: Option<BrownConrady>,
}

impl PinholeIntrinsics {
    /// Checks every field: a non-empty image, finite positive focal lengths, a finite principal point and finite
    /// distortion coefficients.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &'static str, message: String| Err(PerceptError::InvalidParameter { name, message });
        if self.width == 0 || self.height == 0 {
            return bad("width/height", format!("must be at least 1 pixel, got {} x {}", self.width, self.height));
        }
        for (name, f) in [("fx", self.fx), ("fy", self.fy)] {
            if !(f.is_finite() && f > 0.0) {
                return bad(name, format!("a focal length must be finite and > 0 pixels, got {f}"));
            }
        }
        if !(self.cx.is_finite() && self.cy.is_finite()) {
            return bad("cx/cy", format!("the principal point must be finite, got ({}, {})", self.cx, self.cy));
        }
        if let Some(d) = &self.distortion
            && ![d.k1, d.k2, d.k3, d.p1, d.p2].iter().all(|c| c.is_finite())
        {
            return bad("distortion", format!("coefficients must be finite, got {d:?}"));
        }
        Ok(())
    }

    /// The pixel `(u, v)` a point of the camera frame projects to; `None` behind the camera (z <= 0). The pixel may
    /// lie outside the image.
    pub fn project(&self, p_camera: &Point3<f64>) -> Option<Point2<f64>> {
        if p_camera.z.is_nan() || p_camera.z <= 0.0 {
            return None;
        }
        let n = Point2::new(p_camera.x / p_camera.z, p_camera.y / p_camera.z);
        let d = self.distortion.map_or(n, |k| k.distort(&n));
        Some(Point2::new(self.fx * d.x + self.cx, self.fy * d.y + self.cy))
    }

    /// The ray through pixel `(u, v)`: the camera-frame direction with z = 1 (a point at depth `z` is `z` times it).
    pub fn ray(&self, u: f64, v: f64) -> Vector3<f64> {
        let d = Point2::new((u - self.cx) / self.fx, (v - self.cy) / self.fy);
        let n = self.distortion.map_or(d, |k| k.undistort(&d));
        Vector3::new(n.x, n.y, 1.0)
    }
}

/// A calibrated camera: its intrinsics and where its optical frame is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Format version ([`CAMERA_VERSION`]).
    pub version: u32,
    /// Intrinsics.
    pub intrinsics: PinholeIntrinsics,
    /// Pose of the optical frame (z forward, x right, y down) in the world frame.
    pub t_world_camera: Pose,
}

impl Camera {
    /// A camera of `intrinsics` at `t_world_camera`.
    pub fn new(intrinsics: PinholeIntrinsics, t_world_camera: Pose) -> Self {
        Self { version: CAMERA_VERSION, intrinsics, t_world_camera }
    }

    /// Checks the intrinsics and that the pose is finite.
    pub fn validate(&self) -> Result<()> {
        self.intrinsics.validate()?;
        if !tristar_geom::pose::is_finite(&self.t_world_camera) {
            return Err(PerceptError::InvalidParameter {
                name: "t_world_camera",
                message: "the camera pose holds a non-finite number".into(),
            });
        }
        Ok(())
    }
}

fn parse_err(path: &Path, location: impl Into<String>, message: impl Into<String>) -> PerceptError {
    PerceptError::Parse { path: path.to_path_buf(), location: location.into(), message: message.into() }
}

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| PerceptError::Io { path: path.to_path_buf(), source })
}

fn is_yaml(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("yaml") || e.eq_ignore_ascii_case("yml"))
}

/// Reads a camera: a RON [`Camera`], or (`.yaml` / `.yml`) a ROS `camera_info` YAML with a `t_world_camera` key.
/// Errors name the file and the field at fault: a missing or malformed field, a distortion model other than
/// `plumb_bob` (or `rational_polynomial` with k4-k6 zero), invalid intrinsics, a pose that is not a unit quaternion.
pub fn read_camera(path: impl AsRef<Path>) -> Result<Camera> {
    let path = path.as_ref();
    let text = read_text(path)?;
    let camera = if is_yaml(path) {
        let intrinsics = camera_info_from_yaml(path, &text)?;
        let doc: YamlPose = serde_yaml_ng::from_str(&text).map_err(|e| yaml_err(path, &e))?;
        let pose = doc.t_world_camera.ok_or_else(|| {
            parse_err(
                path,
                "t_world_camera",
                "missing: a camera_info has no pose; add `t_world_camera: [x, y, z, qx, qy, qz, qw]`",
            )
        })?;
        Camera::new(intrinsics, pose_from_xyzquat(path, &pose)?)
    } else {
        let camera: Camera = ron::from_str(&text)
            .map_err(|e| parse_err(path, format!("line {}", e.span.start.line), e.code.to_string()))?;
        if camera.version != CAMERA_VERSION {
            return Err(parse_err(
                path,
                "version",
                format!(
                    "camera format version {} is not supported (this build reads {CAMERA_VERSION})",
                    camera.version
                ),
            ));
        }
        camera
    };
    camera.validate().map_err(|e| parse_err(path, "camera", e.to_string()))?;
    Ok(camera)
}

/// Writes `camera` as RON.
pub fn write_camera(path: impl AsRef<Path>, camera: &Camera) -> Result<()> {
    let path = path.as_ref();
    let text = ron::ser::to_string_pretty(camera, ron::ser::PrettyConfig::default())
        .map_err(|e| parse_err(path, "camera", e.to_string()))?;
    std::fs::write(path, text + "\n").map_err(|source| PerceptError::Io { path: path.to_path_buf(), source })
}

/// Reads the intrinsics of a ROS `camera_info` YAML, in either shape (module docs).
pub fn read_camera_info(path: impl AsRef<Path>) -> Result<PinholeIntrinsics> {
    let path = path.as_ref();
    let text = read_text(path)?;
    camera_info_from_yaml(path, &text)
}

#[derive(Deserialize)]
struct YamlPose {
    #[serde(default)]
    t_world_camera: Option<Vec<f64>>,
}

#[derive(Deserialize)]
struct YamlMatrix {
    data: Vec<f64>,
}

/// Both shapes of a `sensor_msgs/CameraInfo` in YAML; unknown keys (header, binning, roi, ...) are ignored.
#[derive(Deserialize)]
struct CameraInfoYaml {
    // the calibration file's names
    image_width: Option<u32>,
    image_height: Option<u32>,
    camera_matrix: Option<YamlMatrix>,
    distortion_coefficients: Option<YamlMatrix>,
    // the message's names (ROS 2 lower case, ROS 1 upper case)
    width: Option<u32>,
    height: Option<u32>,
    #[serde(alias = "K")]
    k: Option<Vec<f64>>,
    #[serde(alias = "D")]
    d: Option<Vec<f64>>,
    distortion_model: Option<String>,
}

fn yaml_err(path: &Path, e: &serde_yaml_ng::Error) -> PerceptError {
    let location = e.location().map_or_else(|| "file".to_string(), |l| format!("line {}", l.line()));
    parse_err(path, location, e.to_string())
}

fn camera_info_from_yaml(path: &Path, text: &str) -> Result<PinholeIntrinsics> {
    let info: CameraInfoYaml = serde_yaml_ng::from_str(text).map_err(|e| yaml_err(path, &e))?;
    let width =
        info.image_width.or(info.width).ok_or_else(|| parse_err(path, "width", "missing (image_width or width)"))?;
    let height = info
        .image_height
        .or(info.height)
        .ok_or_else(|| parse_err(path, "height", "missing (image_height or height)"))?;
    let k = info
        .camera_matrix
        .map(|m| m.data)
        .or(info.k)
        .ok_or_else(|| parse_err(path, "camera_matrix", "missing (camera_matrix.data or k)"))?;
    if k.len() != 9 {
        return Err(parse_err(path, "camera_matrix", format!("expected 9 numbers (row-major 3 x 3), got {}", k.len())));
    }
    if k[1] != 0.0 || k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0 {
        return Err(parse_err(
            path,
            "camera_matrix",
            format!("expected [fx, 0, cx, 0, fy, cy, 0, 0, 1] (no skew), got {k:?}"),
        ));
    }
    let d = info.distortion_coefficients.map(|m| m.data).or(info.d).unwrap_or_default();
    let model = info.distortion_model.unwrap_or_else(|| "plumb_bob".into());
    let distortion = match (model.as_str(), d.len()) {
        (_, 0) => None,
        ("plumb_bob", 4 | 5) | ("rational_polynomial", 8) => {
            if d.len() == 8 && d[5..].iter().any(|c| *c != 0.0) {
                return Err(parse_err(
                    path,
                    "distortion_coefficients",
                    "rational_polynomial with non-zero k4-k6 is not supported (plumb_bob only)",
                ));
            }
            let at = |i: usize| d.get(i).copied().unwrap_or(0.0);
            let b = BrownConrady { k1: at(0), k2: at(1), p1: at(2), p2: at(3), k3: at(4) };
            (b != BrownConrady::default()).then_some(b)
        }
        (m, n) => {
            return Err(parse_err(
                path,
                "distortion_model",
                format!("`{m}` with {n} coefficients is not supported (expected plumb_bob with 5)"),
            ));
        }
    };
    let intrinsics = PinholeIntrinsics { width, height, fx: k[0], fy: k[4], cx: k[2], cy: k[5], distortion };
    intrinsics.validate().map_err(|e| parse_err(path, "camera_matrix", e.to_string()))?;
    Ok(intrinsics)
}

fn pose_from_xyzquat(path: &Path, v: &[f64]) -> Result<Pose> {
    let [x, y, z, qx, qy, qz, qw] = v else {
        return Err(parse_err(
            path,
            "t_world_camera",
            format!("expected 7 numbers [x, y, z, qx, qy, qz, qw], got {}", v.len()),
        ));
    };
    let q = Quaternion::new(*qw, *qx, *qy, *qz);
    if !(v.iter().all(|c| c.is_finite()) && (q.norm() - 1.0).abs() < 1e-3) {
        return Err(parse_err(
            path,
            "t_world_camera",
            format!("expected finite numbers and a unit quaternion, got {v:?}"),
        ));
    }
    Ok(Pose::from_parts(Translation3::new(*x, *y, *z), UnitQuaternion::new_normalize(q)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lens() -> PinholeIntrinsics {
        PinholeIntrinsics {
            width: 640,
            height: 480,
            fx: 600.0,
            fy: 605.0,
            cx: 319.5,
            cy: 239.5,
            distortion: Some(BrownConrady { k1: 0.1, k2: -0.05, p1: 0.001, p2: -0.002, k3: 0.01 }),
        }
    }

    #[test]
    fn a_pixel_ray_projects_back_to_its_pixel() {
        let k = lens();
        for (u, v) in [(0.0, 0.0), (319.5, 239.5), (639.0, 479.0), (100.0, 400.0)] {
            let p = Point3::from(k.ray(u, v) * 0.8);
            let back = k.project(&p).unwrap();
            assert!((back - Point2::new(u, v)).norm() < 1e-6, "({u}, {v}) -> {back}");
        }
        assert_eq!(k.project(&Point3::new(0.0, 0.0, -1.0)), None);
    }

    #[test]
    fn both_camera_info_shapes_read_the_same_intrinsics() {
        let dir = std::env::temp_dir().join(format!("tristar-camera-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let calibration = dir.join("ost.yaml");
        std::fs::write(
            &calibration,
            "image_width: 640\nimage_height: 480\ncamera_name: depth\ncamera_matrix:\n  rows: 3\n  cols: 3\n  \
             data: [600.0, 0.0, 319.5, 0.0, 605.0, 239.5, 0.0, 0.0, 1.0]\ndistortion_model: plumb_bob\n\
             distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0.1, -0.05, 0.001, -0.002, 0.01]\n\
             rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n\
             t_world_camera: [0.1, 0.45, 0.4, 0.0, 0.0, 0.0, 1.0]\n",
        )
        .unwrap();
        let message = dir.join("echo.yaml");
        std::fs::write(
            &message,
            "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: depth_optical\nheight: 480\nwidth: 640\n\
             distortion_model: plumb_bob\nd: [0.1, -0.05, 0.001, -0.002, 0.01]\n\
             k: [600.0, 0.0, 319.5, 0.0, 605.0, 239.5, 0.0, 0.0, 1.0]\nr: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\n\
             p: [600.0, 0.0, 319.5, 0.0, 0.0, 605.0, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0]\nbinning_x: 0\nbinning_y: 0\n",
        )
        .unwrap();
        assert_eq!(read_camera_info(&calibration).unwrap(), lens());
        assert_eq!(read_camera_info(&message).unwrap(), lens());
        let camera = read_camera(&calibration).unwrap();
        assert_eq!(camera.t_world_camera.translation.vector, Vector3::new(0.1, 0.45, 0.4));
        let err = read_camera(&message).unwrap_err().to_string();
        assert!(err.contains("t_world_camera") && err.contains("missing"), "{err}");
        let ron = dir.join("camera.ron");
        write_camera(&ron, &camera).unwrap();
        assert_eq!(read_camera(&ron).unwrap(), camera);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn wrong_intrinsics_files_are_named_errors() {
        let dir = std::env::temp_dir().join(format!("tristar-camera-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let cases = [
            ("width: 640\nheight: 480\nk: [600, 0, 320, 0, 600]\n", "9 numbers"),
            ("width: 640\nheight: 480\nk: [0, 0, 320, 0, 600, 240, 0, 0, 1]\n", "focal length"),
            ("width: 640\nk: [600, 0, 320, 0, 600, 240, 0, 0, 1]\n", "height"),
            (
                "width: 640\nheight: 480\nk: [600, 0, 320, 0, 600, 240, 0, 0, 1]\ndistortion_model: equidistant\nd: [1, 2, 3, 4]\n",
                "equidistant",
            ),
            ("width: [\n", "line"),
        ];
        for (i, (text, expected)) in cases.iter().enumerate() {
            let path = dir.join(format!("bad{i}.yaml"));
            std::fs::write(&path, text).unwrap();
            let err = read_camera_info(&path).unwrap_err().to_string();
            assert!(err.contains(expected) && err.contains("bad"), "{text}: {err}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
