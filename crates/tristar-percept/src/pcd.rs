//! PCL's PCD files (format version 0.7, as `pcl::io::savePCDFile*` writes them): `DATA ascii`, `binary` (records
//! packed one point after another) and `binary_compressed` (LZF-compressed, one field after another).
//!
//! The reader takes any fields with any `SIZE`/`TYPE`/`COUNT` (the first element of `x`, `y`, `z` and, when all
//! three are present, `normal_x`, `normal_y`, `normal_z` is read; `rgb`, `intensity`, `_` padding and the rest are
//! skipped) and keeps the grid of an organised cloud (`HEIGHT` > 1): a point with a `NaN` coordinate is an empty
//! cell, as PCL writes a depth camera's missing pixels. `VIEWPOINT` is returned, not applied (PCL's own readers
//! leave the points as stored). The writer writes `x y z` as `float32`, ascii or binary.

use std::io::Write;
use std::path::Path;

use nalgebra::{Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;

use crate::cloud::PointCloud;
use crate::depth::OrganizedCloud;
use crate::error::{PerceptError, Result};

/// A PCD file's content.
#[derive(Debug, Clone, PartialEq)]
pub struct Pcd {
    /// The points on their grid (`height` 1 for an unorganised cloud).
    pub grid: OrganizedCloud,
    /// The normals, one per cell, when the file has `normal_x`, `normal_y` and `normal_z` (`NaN` where it has none).
    pub normals: Option<Vec<Vector3<f64>>>,
    /// The acquisition viewpoint (`VIEWPOINT tx ty tz qw qx qy qz`).
    pub viewpoint: Pose,
}

impl Pcd {
    /// The points with a position, as a cloud, with their normals when every one of them has a finite normal.
    pub fn to_cloud(&self) -> Result<PointCloud> {
        let kept: Vec<usize> = (0..self.grid.grid().len()).filter(|i| self.grid.grid()[*i].is_some()).collect();
        if kept.is_empty() {
            return Err(PerceptError::Empty { what: "the PCD cloud (no point has a position)" });
        }
        let points: Vec<Point3<f64>> = kept.iter().filter_map(|i| self.grid.grid()[*i]).collect();
        match &self.normals {
            Some(n) if kept.iter().all(|i| n[*i].iter().all(|c| c.is_finite())) => {
                PointCloud::with_normals(points, kept.iter().map(|i| n[*i]).collect())
            }
            _ => PointCloud::new(points),
        }
    }
}

/// How [`write_pcd`] encodes the points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PcdEncoding {
    /// `DATA ascii`.
    Ascii,
    /// `DATA binary`, little-endian.
    Binary,
}

fn parse_err(path: &Path, location: impl Into<String>, message: impl Into<String>) -> PerceptError {
    PerceptError::Parse { path: path.to_path_buf(), location: location.into(), message: message.into() }
}

#[derive(Debug, Clone, Copy)]
struct Field {
    size: usize,
    kind: u8,
    count: usize,
    /// Byte offset in a packed record.
    offset: usize,
}

impl Field {
    /// The value at `b` (the field's first element), as f64.
    fn value(&self, b: &[u8]) -> Option<f64> {
        let a = |n: usize| -> Option<[u8; 8]> {
            let mut a = [0u8; 8];
            a[..n].copy_from_slice(b.get(..n)?);
            Some(a)
        };
        let a = a(self.size)?;
        Some(match (self.kind, self.size) {
            (b'F', 4) => f64::from(f32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            (b'F', 8) => f64::from_le_bytes(a),
            (b'U', 1) => f64::from(a[0]),
            (b'U', 2) => f64::from(u16::from_le_bytes([a[0], a[1]])),
            (b'U', 4) => f64::from(u32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            (b'U', 8) => u64::from_le_bytes(a) as f64,
            (b'I', 1) => f64::from(a[0] as i8),
            (b'I', 2) => f64::from(i16::from_le_bytes([a[0], a[1]])),
            (b'I', 4) => f64::from(i32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            (b'I', 8) => i64::from_le_bytes(a) as f64,
            _ => return None,
        })
    }
}

struct Header {
    names: Vec<String>,
    fields: Vec<Field>,
    width: usize,
    height: usize,
    points: usize,
    viewpoint: Pose,
    data: String,
    record: usize,
}

fn header(path: &Path, text: &[u8]) -> Result<(Header, usize)> {
    let mut at = 0;
    let mut keys: std::collections::HashMap<String, Vec<String>> = std::collections::HashMap::new();
    let mut line_no = 0;
    while at < text.len() {
        let end = text[at..].iter().position(|b| *b == b'\n').map_or(text.len(), |p| at + p + 1);
        line_no += 1;
        let line = std::str::from_utf8(&text[at..end])
            .map_err(|_| parse_err(path, format!("line {line_no}"), "the header is not text"))?
            .trim();
        at = end;
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut words = line.split_whitespace().map(str::to_string);
        let key = words.next().unwrap_or_default().to_ascii_uppercase();
        let done = key == "DATA";
        keys.insert(key, words.collect());
        if done {
            break;
        }
    }
    let get = |k: &str| keys.get(k).ok_or_else(|| parse_err(path, "header", format!("no {k} line")));
    let names = get("FIELDS")?.clone();
    let numbers = |k: &str, default: Option<usize>| -> Result<Vec<usize>> {
        match keys.get(k) {
            Some(v) => {
                v.iter().map(|s| s.parse().map_err(|_| parse_err(path, k, format!("`{s}` is not a count")))).collect()
            }
            None => {
                default.map(|d| vec![d; names.len()]).ok_or_else(|| parse_err(path, "header", format!("no {k} line")))
            }
        }
    };
    let sizes = numbers("SIZE", None)?;
    let counts = numbers("COUNT", Some(1))?;
    let types: Vec<u8> = get("TYPE")?.iter().map(|t| t.as_bytes().first().copied().unwrap_or(b'?')).collect();
    if sizes.len() != names.len() || types.len() != names.len() || counts.len() != names.len() {
        return Err(parse_err(path, "header", "FIELDS, SIZE, TYPE and COUNT list different numbers of fields"));
    }
    let mut fields = Vec::with_capacity(names.len());
    let mut offset = 0;
    for i in 0..names.len() {
        let ok = matches!((types[i], sizes[i]), (b'F', 4 | 8) | (b'U' | b'I', 1 | 2 | 4 | 8));
        if !ok || counts[i] == 0 {
            return Err(parse_err(
                path,
                "header",
                format!(
                    "field `{}`: TYPE {} SIZE {} COUNT {} is not a PCD type",
                    names[i], types[i] as char, sizes[i], counts[i]
                ),
            ));
        }
        fields.push(Field { size: sizes[i], kind: types[i], count: counts[i], offset });
        offset += sizes[i] * counts[i];
    }
    let one = |k: &str| -> Result<Option<usize>> {
        keys.get(k)
            .and_then(|v| v.first())
            .map(|s| s.parse().map_err(|_| parse_err(path, k, format!("`{s}` is not a count"))))
            .transpose()
    };
    let width = one("WIDTH")?.ok_or_else(|| parse_err(path, "header", "no WIDTH line"))?;
    let height = one("HEIGHT")?.unwrap_or(1);
    let cells = width.checked_mul(height).ok_or_else(|| parse_err(path, "header", "WIDTH x HEIGHT overflows"))?;
    let points = one("POINTS")?.unwrap_or(cells);
    if points != cells {
        return Err(parse_err(path, "header", format!("POINTS {points} is not WIDTH x HEIGHT = {cells}")));
    }
    let viewpoint = match keys.get("VIEWPOINT") {
        None => Pose::identity(),
        Some(v) => {
            let v: Vec<f64> = v.iter().filter_map(|s| s.parse().ok()).collect();
            let [x, y, z, qw, qx, qy, qz] = v[..] else {
                return Err(parse_err(path, "VIEWPOINT", "expected 7 numbers: tx ty tz qw qx qy qz"));
            };
            let q = Quaternion::new(qw, qx, qy, qz);
            if !(v.iter().all(|c| c.is_finite()) && q.norm() > 1e-9) {
                return Err(parse_err(path, "VIEWPOINT", "not a finite pose"));
            }
            Pose::from_parts(Translation3::new(x, y, z), UnitQuaternion::new_normalize(q))
        }
    };
    let data = get("DATA")?.first().cloned().unwrap_or_default().to_ascii_lowercase();
    Ok((Header { names, fields, width, height, points, viewpoint, data, record: offset }, at))
}

/// Decompresses LZF (`liblzf`, which PCL's `binary_compressed` uses) into exactly `size` bytes.
fn lzf_decompress(input: &[u8], size: usize) -> Option<Vec<u8>> {
    let mut out: Vec<u8> = Vec::with_capacity(size);
    let mut i = 0;
    while i < input.len() {
        let ctrl = usize::from(input[i]);
        i += 1;
        if ctrl < 32 {
            let run = input.get(i..i + ctrl + 1)?;
            out.extend_from_slice(run);
            i += ctrl + 1;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                len += usize::from(*input.get(i)?);
                i += 1;
            }
            let back = ((ctrl & 0x1f) << 8) + usize::from(*input.get(i)?) + 1;
            i += 1;
            let start = out.len().checked_sub(back)?;
            for k in 0..len + 2 {
                let b = out[start + k];
                out.push(b);
            }
        }
        if out.len() > size {
            return None;
        }
    }
    (out.len() == size).then_some(out)
}

/// Reads a PCD file (module docs). Errors name the file and the header line or point at fault.
pub fn read_pcd(path: impl AsRef<Path>) -> Result<Pcd> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| PerceptError::Io { path: path.to_path_buf(), source })?;
    let (h, body_start) = header(path, &bytes)?;
    let body = &bytes[body_start..];
    let n = h.points;
    let index = |name: &str| h.names.iter().position(|f| f == name);
    let (Some(ix), Some(iy), Some(iz)) = (index("x"), index("y"), index("z")) else {
        return Err(parse_err(path, "FIELDS", format!("no x, y and z fields (has {})", h.names.join(" "))));
    };
    let normal = match (index("normal_x"), index("normal_y"), index("normal_z")) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    // values[field][point]: the first element of each wanted field
    let wanted: Vec<usize> = [ix, iy, iz].into_iter().chain(normal.into_iter().flatten()).collect();
    // Every point takes at least two bytes of ascii and a record of binary; LZF packs at most 264 bytes into 3: a
    // header that declares more points than its data can hold is refused before anything is allocated for them.
    let needed = match h.data.as_str() {
        "ascii" => n.checked_mul(2),
        "binary" => n.checked_mul(h.record.max(1)),
        _ => n.checked_mul(h.record.max(1)).map(|b| b / 88),
    };
    if needed.is_none_or(|b| b > body.len()) {
        return Err(parse_err(
            path,
            "data",
            format!("{} bytes cannot hold the {n} points the header declares", body.len()),
        ));
    }
    let mut values = vec![vec![0.0f64; n]; wanted.len()];
    let point_err = |p: usize, m: &str| parse_err(path, format!("point {p}"), m.to_string());
    match h.data.as_str() {
        "ascii" => {
            let text = std::str::from_utf8(body).map_err(|_| parse_err(path, "data", "ascii data is not text"))?;
            let mut lines = text.lines().filter(|l| !l.trim().is_empty());
            // the column of each field's first element
            let mut column = Vec::with_capacity(h.fields.len());
            let mut c = 0;
            for f in &h.fields {
                column.push(c);
                c += f.count;
            }
            #[allow(clippy::needless_range_loop)] // p indexes the per-field columns of `values`, not one slice
            for p in 0..n {
                let line = lines.next().ok_or_else(|| point_err(p, "missing (the file ends early)"))?;
                let words: Vec<&str> = line.split_whitespace().collect();
                if words.len() != c {
                    return Err(point_err(p, &format!("{} values, the header declares {c}", words.len())));
                }
                for (k, f) in wanted.iter().enumerate() {
                    let w = words[column[*f]];
                    values[k][p] = match w.to_ascii_lowercase().as_str() {
                        "nan" | "-nan" => f64::NAN,
                        _ => w.parse().map_err(|_| point_err(p, &format!("`{w}` is not a number")))?,
                    };
                }
            }
        }
        "binary" => {
            if body.len() < n * h.record {
                return Err(parse_err(
                    path,
                    "data",
                    format!("{} bytes for {n} points of {} bytes", body.len(), h.record),
                ));
            }
            for p in 0..n {
                let r = &body[p * h.record..(p + 1) * h.record];
                for (k, f) in wanted.iter().enumerate() {
                    let field = &h.fields[*f];
                    values[k][p] = field.value(&r[field.offset..]).ok_or_else(|| point_err(p, "unreadable value"))?;
                }
            }
        }
        "binary_compressed" => {
            let word = |i: usize| body.get(i..i + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
            let (Some(packed), Some(size)) = (word(0), word(4)) else {
                return Err(parse_err(path, "data", "no compressed and uncompressed sizes"));
            };
            if size != n * h.record {
                return Err(parse_err(path, "data", format!("uncompressed size {size}, expected {}", n * h.record)));
            }
            let raw = body
                .get(8..8 + packed)
                .and_then(|c| lzf_decompress(c, size))
                .ok_or_else(|| parse_err(path, "data", "the LZF data is corrupt or truncated"))?;
            // one field after another: field f's values start at n times the sizes of the fields before it
            for (k, f) in wanted.iter().enumerate() {
                let field = &h.fields[*f];
                let start = n * field.offset;
                let stride = field.size * field.count;
                for (p, v) in values[k].iter_mut().enumerate() {
                    *v = field.value(&raw[start + p * stride..]).ok_or_else(|| point_err(p, "unreadable value"))?;
                }
            }
        }
        other => {
            return Err(parse_err(path, "DATA", format!("`{other}`: expected ascii, binary or binary_compressed")));
        }
    }
    let points: Vec<Option<Point3<f64>>> = (0..n)
        .map(|p| {
            let q = Point3::new(values[0][p], values[1][p], values[2][p]);
            q.coords.iter().all(|c| c.is_finite()).then_some(q)
        })
        .collect();
    let normals = normal.map(|_| (0..n).map(|p| Vector3::new(values[3][p], values[4][p], values[5][p])).collect());
    let (w, hh) = (u32::try_from(h.width), u32::try_from(h.height));
    let (Ok(w), Ok(hh)) = (w, hh) else { return Err(parse_err(path, "header", "the grid is too large")) };
    Ok(Pcd { grid: OrganizedCloud::new(w, hh, points)?, normals, viewpoint: h.viewpoint })
}

/// Writes `grid`'s points as `x y z` float32 (empty cells as `NaN`, so the grid survives), identity viewpoint.
pub fn write_pcd(path: impl AsRef<Path>, grid: &OrganizedCloud, encoding: PcdEncoding) -> Result<()> {
    let path = path.as_ref();
    let (w, h) = (grid.width(), grid.height());
    let data = match encoding {
        PcdEncoding::Ascii => "ascii",
        PcdEncoding::Binary => "binary",
    };
    let mut out = format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n\
         WIDTH {w}\nHEIGHT {h}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {}\nDATA {data}\n",
        grid.grid().len()
    )
    .into_bytes();
    let nan = Point3::new(f64::NAN, f64::NAN, f64::NAN);
    for p in grid.grid() {
        let p = p.unwrap_or(nan);
        match encoding {
            PcdEncoding::Ascii => {
                let c = |v: f64| if v.is_nan() { "nan".to_string() } else { format!("{}", v as f32) };
                out.extend_from_slice(format!("{} {} {}\n", c(p.x), c(p.y), c(p.z)).as_bytes());
            }
            PcdEncoding::Binary => p.coords.iter().for_each(|v| out.extend_from_slice(&(*v as f32).to_le_bytes())),
        }
    }
    std::fs::File::create(path)
        .and_then(|mut f| f.write_all(&out))
        .map_err(|source| PerceptError::Io { path: path.to_path_buf(), source })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lzf_literals_and_back_references() {
        // "abcabcabc": a literal run of 3, then a back-reference of 6 bytes at distance 3
        let packed = [2, b'a', b'b', b'c', (4 << 5), 2];
        assert_eq!(lzf_decompress(&packed, 9).unwrap(), b"abcabcabc");
        assert_eq!(lzf_decompress(&packed, 8), None, "the wrong size is refused");
        assert_eq!(lzf_decompress(&[(4 << 5), 9], 6), None, "a reference before the start is refused");
    }
}
