//! Depth images as depth cameras write them, and their back-projection to clouds that keep the image's grid.
//!
//! A [`DepthImage`] holds, per pixel, the depth along the optical axis (the camera frame's z, metres; not the range
//! along the ray), row by row from the top-left pixel; a pixel that measured nothing holds `NaN`. Files:
//! - 16-bit grayscale PNG, each value times a scale in metres per unit (0.001 for the millimetres of Kinect, RealSense
//!   and ROS `16UC1` images), 0 meaning no measurement ([`read_depth_png`], [`write_depth_png`]);
//! - NumPy `.npy`, a 2-D C-order array of height x width: `float32` or `float64` in metres (`NaN` or 0 for none), or
//!   `uint16` times the scale ([`read_depth_npy`], [`write_depth_npy`]). The reader takes format versions 1-3 and
//!   either byte order.
//!
//! [`DepthImage::back_project`] turns an image and its [`Camera`] into an [`OrganizedCloud`] in the world frame:
//! pixels with no depth or a depth outside the asked range give no point, and every other pixel keeps its place.

use std::io::{BufWriter, Read, Write};
use std::path::Path;

use nalgebra::Point3;

use crate::camera::Camera;
use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result};

/// The scale of a depth PNG in millimetres, m per unit.
pub const MILLIMETRES: f64 = 0.001;

/// A depth image: depth along the optical axis per pixel, metres, `NaN` where nothing was measured.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    width: u32,
    height: u32,
    depth: Vec<f32>,
}

impl DepthImage {
    /// An image of `width` x `height` pixels from its depths, row by row. A depth that is not finite and > 0 is
    /// taken as no measurement. Fails when the sizes disagree or the image is empty.
    pub fn new(width: u32, height: u32, mut depth: Vec<f32>) -> Result<Self> {
        let n = width as usize * height as usize;
        if n == 0 {
            return Err(PerceptError::Empty { what: "depth image" });
        }
        if depth.len() != n {
            return Err(PerceptError::LengthMismatch { what: "depth values", got: depth.len(), expected: n });
        }
        for d in &mut depth {
            if !(d.is_finite() && *d > 0.0) {
                *d = f32::NAN;
            }
        }
        Ok(Self { width, height, depth })
    }

    /// Width, pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height, pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The depths, row by row (`NaN` for none).
    pub fn depths(&self) -> &[f32] {
        &self.depth
    }

    /// The depth of pixel `(u, v)` (column, row), m; `None` outside the image or where nothing was measured.
    pub fn get(&self, u: u32, v: u32) -> Option<f64> {
        (u < self.width && v < self.height)
            .then(|| self.depth[v as usize * self.width as usize + u as usize])
            .filter(|d| !d.is_nan())
            .map(f64::from)
    }

    /// The points of the pixels with a depth in `[min_depth, max_depth]` (m), in the world frame by `camera`, each
    /// at its pixel. Fails when the camera's image size is not this image's, on invalid intrinsics, or on a range
    /// that is not `0 <= min_depth < max_depth`.
    pub fn back_project(&self, camera: &Camera, min_depth: f64, max_depth: f64) -> Result<OrganizedCloud> {
        camera.validate()?;
        let k = &camera.intrinsics;
        if (k.width, k.height) != (self.width, self.height) {
            return Err(PerceptError::InvalidParameter {
                name: "camera",
                message: format!(
                    "the intrinsics are for {} x {} pixels, the image has {} x {}",
                    k.width, k.height, self.width, self.height
                ),
            });
        }
        if !(min_depth.is_finite() && max_depth.is_finite() && 0.0 <= min_depth && min_depth < max_depth) {
            return Err(PerceptError::InvalidParameter {
                name: "depth range",
                message: format!("need 0 <= min_depth < max_depth, got {min_depth} and {max_depth} m"),
            });
        }
        let w = self.width as usize;
        let points = self
            .depth
            .iter()
            .enumerate()
            .map(|(i, d)| {
                let d = f64::from(*d);
                (d >= min_depth && d <= max_depth).then(|| {
                    let ray = k.ray((i % w) as f64, (i / w) as f64);
                    camera.t_world_camera * Point3::from(ray * d)
                })
            })
            .collect();
        Ok(OrganizedCloud { width: self.width, height: self.height, points })
    }
}

/// A cloud on an image's grid: per pixel, row by row, its point or `None`.
#[derive(Debug, Clone, PartialEq)]
pub struct OrganizedCloud {
    width: u32,
    height: u32,
    points: Vec<Option<Point3<f64>>>,
}

impl OrganizedCloud {
    /// A grid of `width` x `height` from its points, row by row. Fails when the sizes disagree or a point is not
    /// finite.
    pub fn new(width: u32, height: u32, points: Vec<Option<Point3<f64>>>) -> Result<Self> {
        let n = width as usize * height as usize;
        if points.len() != n {
            return Err(PerceptError::LengthMismatch { what: "grid points", got: points.len(), expected: n });
        }
        if let Some(index) = points.iter().position(|p| p.is_some_and(|p| !p.coords.iter().all(|c| c.is_finite()))) {
            return Err(PerceptError::NonFinite { what: "point", index });
        }
        Ok(Self { width, height, points })
    }

    /// Width of the grid.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height of the grid (1 for an unorganised cloud).
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The grid, row by row.
    pub fn grid(&self) -> &[Option<Point3<f64>>] {
        &self.points
    }

    /// The point at `(u, v)` (column, row), if that cell has one.
    pub fn get(&self, u: u32, v: u32) -> Option<Point3<f64>> {
        (u < self.width && v < self.height)
            .then(|| self.points[v as usize * self.width as usize + u as usize])
            .flatten()
    }

    /// Number of cells with a point.
    pub fn valid_count(&self) -> usize {
        self.points.iter().flatten().count()
    }

    /// The cells with a point, in grid order, as a plain cloud. Fails when no cell has one.
    pub fn to_cloud(&self) -> Result<PointCloud> {
        let points: Vec<Point3<f64>> = self.points.iter().flatten().copied().collect();
        if points.is_empty() {
            return Err(PerceptError::Empty { what: "the organised cloud (no cell has a point)" });
        }
        PointCloud::new(points)
    }
}

fn io_err(path: &Path, source: std::io::Error) -> PerceptError {
    PerceptError::Io { path: path.to_path_buf(), source }
}

fn parse_err(path: &Path, location: impl Into<String>, message: impl Into<String>) -> PerceptError {
    PerceptError::Parse { path: path.to_path_buf(), location: location.into(), message: message.into() }
}

fn check_scale(scale: f64) -> Result<()> {
    crate::error::check_positive("depth scale", scale)
}

/// The world points of the depth image file `path` (read by [`read_depth`] at `scale`) seen by `camera`, its
/// pixels with a depth in `[min_depth, max_depth]` (m): what a calibrated camera's view holds. Errors name the file:
/// an unreadable image, a camera for another image size, a range that is not `0 <= min < max`, no pixel in range.
pub fn read_world_cloud(
    path: impl AsRef<Path>,
    camera: &Camera,
    scale: f64,
    min_depth: f64,
    max_depth: f64,
) -> Result<PointCloud> {
    let path = path.as_ref();
    let grid = read_depth(path, scale)?
        .back_project(camera, min_depth, max_depth)
        .map_err(|e| parse_err(path, "image", e.to_string()))?;
    grid.to_cloud()
        .map_err(|_| parse_err(path, "image", format!("no pixel has a depth within {min_depth}-{max_depth} m")))
}

/// Reads a depth image by extension: `.png` ([`read_depth_png`]) or `.npy` ([`read_depth_npy`]); `scale` is the
/// metres per unit of integer depths.
pub fn read_depth(path: impl AsRef<Path>, scale: f64) -> Result<DepthImage> {
    let path = path.as_ref();
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => read_depth_png(path, scale),
        Some("npy") => read_depth_npy(path, scale),
        _ => Err(parse_err(path, "file name", "a depth image must be a 16-bit .png or a .npy")),
    }
}

/// Reads a 16-bit grayscale PNG depth image, `scale` m per unit, 0 for no measurement. An 8-bit or colour PNG is
/// refused (it is not a depth image).
pub fn read_depth_png(path: impl AsRef<Path>, scale: f64) -> Result<DepthImage> {
    let path = path.as_ref();
    check_scale(scale)?;
    let file = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    let decoder = png::Decoder::new(std::io::BufReader::new(file));
    let mut reader = decoder.read_info().map_err(|e| parse_err(path, "header", e.to_string()))?;
    let info = reader.info();
    let (width, height) = (info.width, info.height);
    if info.color_type != png::ColorType::Grayscale || info.bit_depth != png::BitDepth::Sixteen {
        return Err(parse_err(
            path,
            "header",
            format!(
                "a depth PNG is 16-bit grayscale; this one is {:?} at {} bits",
                info.color_type, info.bit_depth as u8
            ),
        ));
    }
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).map_err(|e| parse_err(path, "image data", e.to_string()))?;
    let bytes = &buf[..frame.buffer_size()];
    let depth = bytes.chunks_exact(2).map(|b| f32::from(u16::from_be_bytes([b[0], b[1]])) * scale as f32).collect();
    DepthImage::new(width, height, depth).map_err(|e| parse_err(path, "image", e.to_string()))
}

/// Writes `image` as a 16-bit grayscale PNG at `scale` m per unit (depth rounded to the nearest unit; no
/// measurement as 0). Fails on a depth beyond 65535 units.
pub fn write_depth_png(path: impl AsRef<Path>, image: &DepthImage, scale: f64) -> Result<()> {
    let path = path.as_ref();
    check_scale(scale)?;
    let mut data = Vec::with_capacity(image.depth.len() * 2);
    for (i, d) in image.depth.iter().enumerate() {
        let units = if d.is_nan() { 0.0 } else { (f64::from(*d) / scale).round() };
        if units > f64::from(u16::MAX) {
            return Err(PerceptError::InvalidParameter {
                name: "depth scale",
                message: format!("pixel {i}'s depth {d} m is beyond 65535 units of {scale} m"),
            });
        }
        data.extend_from_slice(&(units as u16).to_be_bytes());
    }
    let file = std::fs::File::create(path).map_err(|e| io_err(path, e))?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), image.width, image.height);
    encoder.set_color(png::ColorType::Grayscale);
    encoder.set_depth(png::BitDepth::Sixteen);
    let to_io = |e: png::EncodingError| match e {
        png::EncodingError::IoError(e) => io_err(path, e),
        other => parse_err(path, "image", other.to_string()),
    };
    let mut writer = encoder.write_header().map_err(to_io)?;
    writer.write_image_data(&data).map_err(to_io)?;
    writer.finish().map_err(to_io)
}

/// The element types of a depth `.npy`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum NpyType {
    F4,
    F8,
    U2,
}

/// Reads a NumPy `.npy` depth image (module docs); `scale` applies to `uint16` only.
pub fn read_depth_npy(path: impl AsRef<Path>, scale: f64) -> Result<DepthImage> {
    let path = path.as_ref();
    check_scale(scale)?;
    let mut bytes = Vec::new();
    std::fs::File::open(path).and_then(|mut f| f.read_to_end(&mut bytes)).map_err(|e| io_err(path, e))?;
    let header_err = |m: String| parse_err(path, "header", m);
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(header_err("not a .npy file (no \\x93NUMPY magic)".into()));
    }
    let (len, start) = match bytes[6] {
        1 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
        2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
        v => return Err(header_err(format!("format version {v} is not supported (1-3)"))),
    };
    let header = bytes
        .get(start..start + len)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| header_err("truncated or not text".into()))?;
    let field = |key: &str| -> Option<&str> {
        let at = header.find(&format!("'{key}'"))? + key.len() + 2;
        Some(header[at..].trim_start().strip_prefix(':')?.trim_start())
    };
    let descr = field("descr")
        .and_then(|s| s.strip_prefix('\''))
        .and_then(|s| s.split('\'').next())
        .ok_or_else(|| header_err("no 'descr'".into()))?;
    let (little, kind) = match descr.as_bytes() {
        [o @ (b'<' | b'>' | b'|' | b'='), rest @ ..] => (*o != b'>', rest),
        _ => return Err(header_err(format!("descr `{descr}` has no byte order"))),
    };
    let kind = match kind {
        b"f4" => NpyType::F4,
        b"f8" => NpyType::F8,
        b"u2" => NpyType::U2,
        _ => return Err(header_err(format!("dtype `{descr}`: a depth .npy is float32, float64 or uint16"))),
    };
    if field("fortran_order").is_none_or(|s| !s.starts_with("False")) {
        return Err(header_err("only C-order (fortran_order: False) arrays are read".into()));
    }
    let shape: Vec<usize> = field("shape")
        .and_then(|s| s.strip_prefix('('))
        .and_then(|s| s.split(')').next())
        .map(|s| {
            s.split(',').map(str::trim).filter(|t| !t.is_empty()).map(str::parse).collect::<std::result::Result<_, _>>()
        })
        .and_then(|r| r.ok())
        .ok_or_else(|| header_err("no readable 'shape'".into()))?;
    let [h, w] = shape[..] else {
        return Err(header_err(format!("a depth image is a 2-D array (height, width), got shape {shape:?}")));
    };
    let size = match kind {
        NpyType::F4 => 4,
        NpyType::F8 => 8,
        NpyType::U2 => 2,
    };
    let data = &bytes[start + len..];
    if w.checked_mul(h).and_then(|c| c.checked_mul(size)) != Some(data.len()) {
        return Err(parse_err(path, "data", format!("{} bytes for {h} x {w} values of {size} bytes", data.len())));
    }
    let depth = data
        .chunks_exact(size)
        .map(|b| {
            let mut a = [0u8; 8];
            a[..size].copy_from_slice(b);
            if little != cfg!(target_endian = "little") {
                a[..size].reverse();
            }
            match kind {
                NpyType::F4 => f32::from_ne_bytes([a[0], a[1], a[2], a[3]]),
                NpyType::F8 => f64::from_ne_bytes(a) as f32,
                NpyType::U2 => f32::from(u16::from_ne_bytes([a[0], a[1]])) * scale as f32,
            }
        })
        .collect();
    let (w, h) = (u32::try_from(w), u32::try_from(h));
    let (Ok(w), Ok(h)) = (w, h) else { return Err(header_err("the image is too large".into())) };
    DepthImage::new(w, h, depth).map_err(|e| parse_err(path, "data", e.to_string()))
}

/// Writes `image` as a `float32` `.npy` (version 1, little-endian), metres, `NaN` for no measurement.
pub fn write_depth_npy(path: impl AsRef<Path>, image: &DepthImage) -> Result<()> {
    let path = path.as_ref();
    let mut header =
        format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({}, {}), }}", image.height, image.width);
    // magic (6) + version (2) + length (2) + header, padded with spaces to a multiple of 64 and ended by '\n'
    let total = (10 + header.len() + 1).div_ceil(64) * 64;
    header.extend(std::iter::repeat_n(' ', total - 10 - header.len() - 1));
    header.push('\n');
    let file = std::fs::File::create(path).map_err(|e| io_err(path, e))?;
    let mut out = BufWriter::new(file);
    let write = |out: &mut BufWriter<std::fs::File>| -> std::io::Result<()> {
        out.write_all(b"\x93NUMPY\x01\x00")?;
        out.write_all(&(header.len() as u16).to_le_bytes())?;
        out.write_all(header.as_bytes())?;
        for d in &image.depth {
            out.write_all(&d.to_le_bytes())?;
        }
        out.flush()
    };
    write(&mut out).map_err(|e| io_err(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::PinholeIntrinsics;
    use tristar_geom::Pose;

    fn image() -> DepthImage {
        let depth = (0..12).map(|i| if i == 5 { 0.0 } else { 0.5 + 0.01 * i as f32 }).collect();
        DepthImage::new(4, 3, depth).unwrap()
    }

    fn dir(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("tristar-depth-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn png_and_npy_round_trips() {
        let d = dir("round");
        let original = image();
        write_depth_npy(d.join("a.npy"), &original).unwrap();
        let back = read_depth_npy(d.join("a.npy"), MILLIMETRES).unwrap();
        assert_eq!(back.depths().len(), 12);
        for (a, b) in original.depths().iter().zip(back.depths()) {
            assert!(a == b || (a.is_nan() && b.is_nan()));
        }
        write_depth_png(d.join("a.png"), &original, MILLIMETRES).unwrap();
        let back = read_depth(d.join("a.png"), MILLIMETRES).unwrap();
        for (a, b) in original.depths().iter().zip(back.depths()) {
            assert!((a - b).abs() <= 0.0005 + 1e-6 || (a.is_nan() && b.is_nan()), "{a} {b}");
        }
        assert_eq!(back.get(1, 1), None, "pixel 5 measured nothing");
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn an_npy_written_by_numpy_reads() {
        // np.save of np.array([[1, 2], [3, 0]], dtype='>u2'): version 1, big-endian
        let d = dir("numpy");
        let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
        let mut header = "{'descr': '>u2', 'fortran_order': False, 'shape': (2, 2), }".to_string();
        while !(10 + header.len() + 1).is_multiple_of(64) {
            header.push(' ');
        }
        header.push('\n');
        bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
        bytes.extend_from_slice(header.as_bytes());
        for v in [1000u16, 2000, 3000, 0] {
            bytes.extend_from_slice(&v.to_be_bytes());
        }
        std::fs::write(d.join("b.npy"), &bytes).unwrap();
        let img = read_depth_npy(d.join("b.npy"), MILLIMETRES).unwrap();
        assert_eq!((img.width(), img.height()), (2, 2));
        assert_eq!(img.get(1, 0), Some(2.0));
        assert_eq!(img.get(1, 1), None);
        std::fs::write(d.join("c.npy"), &bytes[..bytes.len() - 1]).unwrap();
        let err = read_depth_npy(d.join("c.npy"), MILLIMETRES).unwrap_err().to_string();
        assert!(err.contains("c.npy") && err.contains("bytes"), "{err}");
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn back_projection_keeps_the_grid_and_drops_what_is_out_of_range() {
        let k = PinholeIntrinsics { width: 4, height: 3, fx: 2.0, fy: 2.0, cx: 1.5, cy: 1.0, distortion: None };
        let camera = Camera::new(k, Pose::translation(0.0, 0.0, 1.0));
        let cloud = image().back_project(&camera, 0.0, 0.605).unwrap();
        assert_eq!((cloud.width(), cloud.height()), (4, 3));
        // pixels 0-10 are 0.50-0.60 m; 5 measured nothing, 11 is 0.61 m, beyond the range
        assert_eq!(cloud.valid_count(), 10);
        assert_eq!(cloud.get(1, 1), None);
        let p = cloud.get(1, 2).unwrap(); // pixel 9: depth 0.59, ray ((1 - 1.5) / 2, (2 - 1) / 2, 1)
        assert!((p - Point3::new(-0.25 * 0.59, 0.5 * 0.59, 1.59)).norm() < 1e-6, "{p}");
        let wrong = Camera::new(PinholeIntrinsics { width: 5, ..k }, Pose::identity());
        assert!(image().back_project(&wrong, 0.0, 1.0).is_err());
    }
}
