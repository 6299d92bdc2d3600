//! Reading and writing meshes and clouds: OBJ (tobj), PLY ascii and binary (ply-rs-bw), STL (stl_io).
//!
//! Every error names the file; parse errors also name the line (text formats) or the element (binary PLY) at
//! fault. Nothing here panics on a bad file.

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{
    Addable, DefaultElement, ElementDef, Encoding, Ply, Property, PropertyDef, PropertyType, ScalarType,
};

use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result};
use crate::mesh::TriangleMesh;

/// PLY encodings this crate writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyEncoding {
    /// Human-readable text.
    Ascii,
    /// Binary, little-endian (the common one).
    BinaryLittleEndian,
}

fn io_err(path: &Path, source: std::io::Error) -> PerceptError {
    PerceptError::Io { path: path.to_path_buf(), source }
}

fn parse_err(path: &Path, location: impl Into<String>, message: impl Into<String>) -> PerceptError {
    PerceptError::Parse { path: path.to_path_buf(), location: location.into(), message: message.into() }
}

fn ext(path: &Path) -> String {
    path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase()
}

/// Reads a triangle mesh from `.obj`, `.ply` or `.stl` (chosen by extension).
pub fn read_mesh(path: impl AsRef<Path>) -> Result<TriangleMesh> {
    let path = path.as_ref();
    let (vertices, faces) = match ext(path).as_str() {
        "obj" => read_obj_raw(path)?,
        "ply" => {
            let d = read_ply_raw(path)?;
            if !d.face_element {
                return Err(parse_err(path, "header", "no face element: this PLY holds a point cloud, not a mesh"));
            }
            (d.vertices, d.faces)
        }
        "stl" => read_stl_raw(path)?,
        _ => return Err(PerceptError::UnsupportedFormat { path: path.to_path_buf() }),
    };
    mesh_from_raw(path, vertices, faces)
}

fn mesh_from_raw(path: &Path, vertices: Vec<Point3<f64>>, faces: Vec<[u32; 3]>) -> Result<TriangleMesh> {
    TriangleMesh::new(vertices, faces).map_err(|e| match e {
        PerceptError::NonFinite { what, index } => parse_err(path, format!("{what} {index}"), "non-finite coordinate"),
        PerceptError::FaceIndex { face, index, vertex_count } => parse_err(
            path,
            format!("face {face}"),
            format!("vertex index {index} out of range ({vertex_count} vertices)"),
        ),
        PerceptError::ZeroArea { faces } => {
            parse_err(path, "faces", format!("the mesh has zero total area ({faces} faces)"))
        }
        PerceptError::Empty { what } => parse_err(path, "file", format!("{what} is empty")),
        other => other,
    })
}

/// Reads a point cloud: a PLY's vertices (with `nx ny nz` normals when present), a PCD's points with a position
/// (with its normals when every one has one, [`crate::pcd`]), or an OBJ's / STL's vertices.
/// An empty cloud is an error.
pub fn read_cloud(path: impl AsRef<Path>) -> Result<PointCloud> {
    let path = path.as_ref();
    let (points, normals) = match ext(path).as_str() {
        "ply" => {
            let d = read_ply_raw(path)?;
            (d.vertices, d.normals)
        }
        "obj" => (read_obj_raw(path)?.0, None),
        "stl" => (read_stl_raw(path)?.0, None),
        "pcd" => return crate::pcd::read_pcd(path)?.to_cloud(),
        _ => return Err(PerceptError::UnsupportedFormat { path: path.to_path_buf() }),
    };
    if points.is_empty() {
        return Err(parse_err(path, "file", "no vertices: empty point cloud"));
    }
    let r = match normals {
        Some(n) => PointCloud::with_normals(points, n),
        None => PointCloud::new(points),
    };
    r.map_err(|e| match e {
        PerceptError::NonFinite { what, index } => {
            parse_err(path, format!("vertex {index}"), format!("non-finite {what} coordinate"))
        }
        other => other,
    })
}

// ---------------------------------------------------------------------------------------------------------------
// OBJ

type RawMesh = (Vec<Point3<f64>>, Vec<[u32; 3]>);

fn read_obj_raw(path: &Path) -> Result<RawMesh> {
    let file = File::open(path).map_err(|e| io_err(path, e))?;
    let mut reader = BufReader::new(file);
    let opts = tobj::LoadOptions { triangulate: true, single_index: false, ..Default::default() };
    let loaded = tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed));
    let (models, _materials) = match loaded {
        Ok(m) => m,
        Err(e) => {
            let location = locate_obj_error(path, e).unwrap_or_else(|| "file".to_string());
            return Err(parse_err(path, location, e.to_string()));
        }
    };
    let mut vertices = Vec::new();
    let mut faces = Vec::new();
    for m in models {
        let base = vertices.len() as u32;
        let p = &m.mesh.positions;
        for c in p.chunks_exact(3) {
            vertices.push(Point3::new(c[0], c[1], c[2]));
        }
        for f in m.mesh.indices.chunks_exact(3) {
            faces.push([base + f[0], base + f[1], base + f[2]]);
        }
    }
    if vertices.is_empty() {
        // tobj makes no model of vertices that no face uses: read them here, so that a points-only OBJ is a cloud
        // (and, for read_mesh, a mesh without faces rather than one without vertices)
        vertices = obj_vertex_lines(path)?;
    }
    if let Some(index) = vertices.iter().position(|v| !(v.x.is_finite() && v.y.is_finite() && v.z.is_finite())) {
        let line = nth_obj_line(path, "v", index).map(|l| format!("line {l}")).unwrap_or(format!("vertex {index}"));
        return Err(parse_err(path, line, format!("vertex {index} has a non-finite coordinate")));
    }
    Ok((vertices, faces))
}

/// The `v x y z` lines of an OBJ.
fn obj_vertex_lines(path: &Path) -> Result<Vec<Point3<f64>>> {
    let text = std::fs::read_to_string(path).map_err(|e| io_err(path, e))?;
    let mut out = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        if it.next() != Some("v") {
            continue;
        }
        let c: Vec<f64> = it.take(3).map_while(|s| s.parse().ok()).collect();
        if c.len() != 3 {
            return Err(parse_err(path, format!("line {}", ln + 1), "a vertex needs three numbers"));
        }
        out.push(Point3::new(c[0], c[1], c[2]));
    }
    Ok(out)
}

/// tobj reports no line numbers; find the line that caused `e` by a light re-scan.
fn locate_obj_error(path: &Path, e: tobj::LoadError) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut nv: i64 = 0;
    for (ln, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let vals: Vec<&str> = it.collect();
                let ok = vals.len() >= 3 && vals.iter().take(3).all(|s| s.parse::<f64>().is_ok());
                if !ok && matches!(e, tobj::LoadError::PositionParseError) {
                    return Some(format!("line {}", ln + 1));
                }
                nv += 1;
            }
            Some("f") => {
                let refs: Vec<&str> = it.collect();
                let bad = refs.len() < 3
                    || refs.iter().any(|r| match r.split('/').next().and_then(|s| s.parse::<i64>().ok()) {
                        Some(i) if i > 0 => i > nv,
                        Some(i) if i < 0 => -i > nv,
                        _ => true,
                    });
                if bad
                    && matches!(
                        e,
                        tobj::LoadError::FaceVertexOutOfBounds
                            | tobj::LoadError::FaceParseError
                            | tobj::LoadError::InvalidPolygon
                    )
                {
                    return Some(format!("line {}", ln + 1));
                }
            }
            _ => {}
        }
    }
    None
}

fn nth_obj_line(path: &Path, tag: &str, n: usize) -> Option<usize> {
    let text = std::fs::read_to_string(path).ok()?;
    text.lines().enumerate().filter(|(_, l)| l.split_whitespace().next() == Some(tag)).nth(n).map(|(i, _)| i + 1)
}

/// Writes a mesh as OBJ (vertices with 17 significant digits, 1-based faces).
pub fn write_obj(path: impl AsRef<Path>, mesh: &TriangleMesh) -> Result<()> {
    let path = path.as_ref();
    let f = File::create(path).map_err(|e| io_err(path, e))?;
    let mut w = BufWriter::new(f);
    let mut go = || -> std::io::Result<()> {
        writeln!(w, "# tristar-percept")?;
        for v in mesh.vertices() {
            writeln!(w, "v {:e} {:e} {:e}", v.x, v.y, v.z)?;
        }
        for f in mesh.faces() {
            writeln!(w, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1)?;
        }
        w.flush()
    };
    go().map_err(|e| io_err(path, e))
}

// ---------------------------------------------------------------------------------------------------------------
// STL

fn read_stl_raw(path: &Path) -> Result<RawMesh> {
    let mut file = File::open(path).map_err(|e| io_err(path, e))?;
    let mut bytes = Vec::new();
    file.read_to_end(&mut bytes).map_err(|e| io_err(path, e))?;
    let mut cur = std::io::Cursor::new(bytes);
    let m = stl_io::read_stl(&mut cur).map_err(|e| parse_err(path, "file", format!("not a valid STL: {e}")))?;
    let vertices: Vec<Point3<f64>> =
        m.vertices.iter().map(|v| Point3::new(v.0[0] as f64, v.0[1] as f64, v.0[2] as f64)).collect();
    let mut faces = Vec::with_capacity(m.faces.len());
    for (fi, f) in m.faces.iter().enumerate() {
        let mut idx = [0u32; 3];
        for (k, &i) in f.vertices.iter().enumerate() {
            if i >= vertices.len() {
                return Err(parse_err(path, format!("facet {fi}"), format!("vertex index {i} out of range")));
            }
            idx[k] = i as u32;
        }
        faces.push(idx);
    }
    Ok((vertices, faces))
}

/// Writes a mesh as binary STL (float32, as the format requires).
pub fn write_stl(path: impl AsRef<Path>, mesh: &TriangleMesh) -> Result<()> {
    let path = path.as_ref();
    let tris: Vec<stl_io::Triangle> = (0..mesh.faces().len())
        .map(|i| {
            let [a, b, c] = mesh.triangle(i);
            let n = mesh.face_normal(i);
            let v = |p: Point3<f64>| stl_io::Vertex::new([p.x as f32, p.y as f32, p.z as f32]);
            stl_io::Triangle {
                normal: stl_io::Normal::new([n.x as f32, n.y as f32, n.z as f32]),
                vertices: [v(a), v(b), v(c)],
            }
        })
        .collect();
    let f = File::create(path).map_err(|e| io_err(path, e))?;
    let mut w = BufWriter::new(f);
    stl_io::write_stl(&mut w, tris.iter()).and_then(|_| w.flush()).map_err(|e| io_err(path, e))
}

// ---------------------------------------------------------------------------------------------------------------
// PLY

struct PlyRaw {
    /// Whether the header declares a face element (an empty one still makes the file a mesh).
    face_element: bool,
    vertices: Vec<Point3<f64>>,
    normals: Option<Vec<Vector3<f64>>>,
    faces: Vec<[u32; 3]>,
}

fn scalar(p: &Property) -> Option<f64> {
    Some(match *p {
        Property::Char(v) => v as f64,
        Property::UChar(v) => v as f64,
        Property::Short(v) => v as f64,
        Property::UShort(v) => v as f64,
        Property::Int(v) => v as f64,
        Property::UInt(v) => v as f64,
        Property::Float(v) => v as f64,
        Property::Double(v) => v,
        _ => return None,
    })
}

fn index_list(p: &Property) -> Option<Vec<i64>> {
    Some(match p {
        Property::ListChar(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListUChar(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListShort(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListUShort(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListInt(v) => v.iter().map(|&x| x as i64).collect(),
        Property::ListUInt(v) => v.iter().map(|&x| x as i64).collect(),
        _ => return None,
    })
}

fn read_ply_raw(path: &Path) -> Result<PlyRaw> {
    let file = File::open(path).map_err(|e| io_err(path, e))?;
    let mut reader = Reader::new(BufReader::new(file));
    let parser = Parser::<DefaultElement>::new();
    let header = parser.read_header(&mut reader).map_err(|e| {
        let loc = e.line().map(|l| format!("header line {l}")).unwrap_or_else(|| "header".to_string());
        parse_err(path, loc, e.to_string())
    })?;
    let header_lines = reader.line();
    let face_element = header.elements.contains_key("face");
    let mut out = PlyRaw { face_element, vertices: Vec::new(), normals: None, faces: Vec::new() };
    let mut normals: Vec<Vector3<f64>> = Vec::new();
    let mut has_normals = false;
    // `line()` is the 1-based number of the next line to read
    let mut ascii_line = header_lines.saturating_sub(1);
    let mut line = String::new();
    for (name, def) in header.elements.iter() {
        let is_vertex = name == "vertex";
        let is_face = name == "face";
        if is_vertex {
            for c in ["x", "y", "z"] {
                if !def.properties.contains_key(c) {
                    return Err(parse_err(path, "header", format!("element vertex has no property {c}")));
                }
            }
            has_normals = ["nx", "ny", "nz"].iter().all(|c| def.properties.contains_key(*c));
            // the count is the header's claim, not what the file holds: reserve a little and let the vector grow,
            // so that a header declaring ten million vertices over an empty body allocates nothing large
            out.vertices.reserve(def.count.min(1 << 12));
        }
        for i in 0..def.count {
            let el = match header.encoding {
                Encoding::Ascii => {
                    line.clear();
                    let n = reader.get_mut().read_line(&mut line).map_err(|e| io_err(path, e))?;
                    ascii_line += 1;
                    if n == 0 {
                        return Err(parse_err(
                            path,
                            format!("line {ascii_line} ({name} {i})"),
                            format!("file ends early: header declares {} {name} elements", def.count),
                        ));
                    }
                    parser
                        .read_ascii_element(line.trim(), def)
                        .map_err(|e| parse_err(path, format!("line {ascii_line} ({name} {i})"), e.to_string()))?
                }
                Encoding::BinaryLittleEndian | Encoding::BinaryBigEndian => {
                    let r = if header.encoding == Encoding::BinaryLittleEndian {
                        parser.read_little_endian_element(reader.get_mut(), def)
                    } else {
                        parser.read_big_endian_element(reader.get_mut(), def)
                    };
                    r.map_err(|e| {
                        let msg = if e.kind() == std::io::ErrorKind::UnexpectedEof {
                            format!("file ends early (truncated): header declares {} {name} elements", def.count)
                        } else {
                            e.to_string()
                        };
                        parse_err(path, format!("{name} {i}"), msg)
                    })?
                }
            };
            if is_vertex {
                let get = |k: &str| el.get(k).and_then(scalar);
                let (Some(x), Some(y), Some(z)) = (get("x"), get("y"), get("z")) else {
                    return Err(parse_err(path, format!("vertex {i}"), "x, y, z must be scalar numbers"));
                };
                if !(x.is_finite() && y.is_finite() && z.is_finite()) {
                    return Err(parse_err(path, format!("vertex {i}"), "non-finite coordinate"));
                }
                out.vertices.push(Point3::new(x, y, z));
                if has_normals {
                    let n = Vector3::new(get("nx").unwrap_or(0.0), get("ny").unwrap_or(0.0), get("nz").unwrap_or(0.0));
                    if !n.iter().all(|v| v.is_finite()) {
                        return Err(parse_err(path, format!("vertex {i}"), "non-finite normal"));
                    }
                    normals.push(n);
                }
            } else if is_face {
                let list = el.get("vertex_indices").or_else(|| el.get("vertex_index")).and_then(index_list);
                let Some(list) = list else {
                    return Err(parse_err(path, format!("face {i}"), "no integer list vertex_indices"));
                };
                if list.len() < 3 {
                    return Err(parse_err(path, format!("face {i}"), format!("{} indices, need 3", list.len())));
                }
                for &v in &list {
                    if v < 0 || v >= vertex_count(&header) as i64 {
                        return Err(parse_err(
                            path,
                            format!("face {i}"),
                            format!("vertex index {v} out of range ({} vertices)", vertex_count(&header)),
                        ));
                    }
                }
                for k in 1..list.len() - 1 {
                    out.faces.push([list[0] as u32, list[k] as u32, list[k + 1] as u32]);
                }
            }
        }
    }
    if has_normals {
        out.normals = Some(normals);
    }
    Ok(out)
}

fn vertex_count(h: &ply_rs_bw::ply::Header) -> usize {
    h.elements.get("vertex").map(|d| d.count).unwrap_or(0)
}

fn ply_header(encoding: PlyEncoding, n_vertices: usize, normals: bool) -> Ply<DefaultElement> {
    let mut ply = Ply::<DefaultElement>::new();
    ply.header.encoding = match encoding {
        PlyEncoding::Ascii => Encoding::Ascii,
        PlyEncoding::BinaryLittleEndian => Encoding::BinaryLittleEndian,
    };
    ply.header.comments.push("tristar-percept".to_string());
    let mut v = ElementDef::new("vertex".to_string());
    let mut names = vec!["x", "y", "z"];
    if normals {
        names.extend(["nx", "ny", "nz"]);
    }
    for n in names {
        v.properties.add(PropertyDef::new(n.to_string(), PropertyType::Scalar(ScalarType::Double)));
    }
    v.count = n_vertices;
    ply.header.elements.add(v);
    ply
}

fn vertex_elements(points: &[Point3<f64>], normals: Option<&[Vector3<f64>]>) -> Vec<DefaultElement> {
    points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let mut e = DefaultElement::new();
            e.insert("x".into(), Property::Double(p.x));
            e.insert("y".into(), Property::Double(p.y));
            e.insert("z".into(), Property::Double(p.z));
            if let Some(ns) = normals {
                e.insert("nx".into(), Property::Double(ns[i].x));
                e.insert("ny".into(), Property::Double(ns[i].y));
                e.insert("nz".into(), Property::Double(ns[i].z));
            }
            e
        })
        .collect()
}

fn write_ply(path: &Path, mut ply: Ply<DefaultElement>) -> Result<()> {
    let f = File::create(path).map_err(|e| io_err(path, e))?;
    let mut w = BufWriter::new(f);
    ply_rs_bw::writer::Writer::new()
        .write_ply(&mut w, &mut ply)
        .map_err(|e| io_err(path, e))
        .and_then(|_| w.flush().map_err(|e| io_err(path, e)))
}

/// Writes a cloud (with normals when it has them) as PLY, coordinates as `double`.
pub fn write_ply_cloud(path: impl AsRef<Path>, cloud: &PointCloud, encoding: PlyEncoding) -> Result<()> {
    let path = path.as_ref();
    let mut ply = ply_header(encoding, cloud.len(), cloud.normals().is_some());
    ply.payload.insert("vertex".into(), vertex_elements(cloud.points(), cloud.normals()));
    write_ply(path, ply)
}

/// Writes a mesh as PLY (vertices as `double`, faces as `uchar`/`uint` lists).
pub fn write_ply_mesh(path: impl AsRef<Path>, mesh: &TriangleMesh, encoding: PlyEncoding) -> Result<()> {
    let path = path.as_ref();
    let mut ply = ply_header(encoding, mesh.vertices().len(), false);
    let mut f = ElementDef::new("face".to_string());
    f.properties
        .add(PropertyDef::new("vertex_indices".to_string(), PropertyType::List(ScalarType::UChar, ScalarType::UInt)));
    f.count = mesh.faces().len();
    ply.header.elements.add(f);
    ply.payload.insert("vertex".into(), vertex_elements(mesh.vertices(), None));
    let faces = mesh
        .faces()
        .iter()
        .map(|f| {
            let mut e = DefaultElement::new();
            e.insert("vertex_indices".into(), Property::ListUInt(f.to_vec()));
            e
        })
        .collect();
    ply.payload.insert("face".into(), faces);
    write_ply(path, ply)
}

/// Writes a mesh by extension: `.obj`, `.ply` (binary little-endian) or `.stl`.
pub fn write_mesh(path: impl AsRef<Path>, mesh: &TriangleMesh) -> Result<()> {
    let path = path.as_ref();
    match ext(path).as_str() {
        "obj" => write_obj(path, mesh),
        "ply" => write_ply_mesh(path, mesh, PlyEncoding::BinaryLittleEndian),
        "stl" => write_stl(path, mesh),
        _ => Err(PerceptError::UnsupportedFormat { path: PathBuf::from(path) }),
    }
}
