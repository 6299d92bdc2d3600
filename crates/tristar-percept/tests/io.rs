//! I/O round trips and bad files: every bad input is a typed error naming the file, never a panic.

use std::path::PathBuf;

use nalgebra::{Point3, Vector3};
use tristar_percept::io::{self, PlyEncoding};
use tristar_percept::{PerceptError, PointCloud, shapes};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tristar-percept-io-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn cloud() -> PointCloud {
    let pts = (0..50).map(|i| Point3::new(i as f64 * 0.001, (i as f64).sin() * 0.01, 1.0 / 3.0 + i as f64)).collect();
    let ns = (0..50).map(|i| Vector3::new(0.0, (i as f64).cos(), (i as f64).sin())).collect();
    PointCloud::with_normals(pts, ns).unwrap()
}

#[test]
fn ply_cloud_round_trips_exactly_in_both_encodings() {
    let d = dir("plycloud");
    let c = cloud();
    for enc in [PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian] {
        let p = d.join(format!("c_{enc:?}.ply"));
        io::write_ply_cloud(&p, &c, enc).unwrap();
        let back = io::read_cloud(&p).unwrap();
        assert_eq!(back.len(), c.len());
        for (a, b) in back.points().iter().zip(c.points()) {
            assert!((a - b).norm() < 1e-15, "{enc:?}: {a} vs {b}");
        }
        for (a, b) in back.normals().unwrap().iter().zip(c.normals().unwrap()) {
            assert!((a - b).norm() < 1e-15);
        }
    }
}

#[test]
fn mesh_round_trips_in_every_format() {
    let d = dir("mesh");
    let m = shapes::hammer_mesh().unwrap();
    for (name, tol) in [("h.obj", 1e-12), ("h.ply", 0.0), ("h.stl", 1e-7)] {
        let p = d.join(name);
        io::write_mesh(&p, &m).unwrap();
        let back = io::read_mesh(&p).unwrap();
        assert!((back.area() - m.area()).abs() <= 1e-6 * m.area(), "{name}");
        assert!((back.volume() - m.volume()).abs() <= 1e-6 * m.volume(), "{name}");
        // same triangles (OBJ readers may renumber vertices by first use; STL stores float32 corners)
        let tris = |mesh: &tristar_percept::TriangleMesh| {
            let mut v: Vec<[i64; 9]> = (0..mesh.faces().len())
                .map(|i| {
                    let t = mesh.triangle(i);
                    std::array::from_fn(|k| (t[k / 3][k % 3] * 1e6).round() as i64)
                })
                .collect();
            v.sort();
            v
        };
        assert_eq!(tris(&back), tris(&m), "{name}");
        if name == "h.ply" {
            assert_eq!(back.faces(), m.faces());
            for (a, b) in back.vertices().iter().zip(m.vertices()) {
                assert!((a - b).norm() <= tol, "{name}");
            }
        }
    }
    io::write_ply_mesh(d.join("a.ply"), &m, PlyEncoding::Ascii).unwrap();
    assert_eq!(io::read_mesh(d.join("a.ply")).unwrap(), m);
}

#[test]
fn reads_binary_float32_ply_like_the_peers() {
    let d = dir("f32");
    let p = d.join("peer.ply");
    let mut bytes = b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n".to_vec();
    for v in [[0.5f32, -0.25, 0.125, 0.0, 0.0, 1.0], [1.0, 2.0, 3.0, 1.0, 0.0, 0.0]] {
        for x in v {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
    }
    std::fs::write(&p, &bytes).unwrap();
    let c = io::read_cloud(&p).unwrap();
    assert_eq!(c.points()[0], Point3::new(0.5, -0.25, 0.125));
    assert_eq!(c.normals().unwrap()[1], Vector3::x());
    // truncated: drop the last 5 bytes
    std::fs::write(&p, &bytes[..bytes.len() - 5]).unwrap();
    match io::read_cloud(&p) {
        Err(PerceptError::Parse { path, location, message }) => {
            assert_eq!(path, p);
            assert_eq!(location, "vertex 1");
            assert!(message.contains("truncated"), "{message}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

fn parse_error(r: Result<impl std::fmt::Debug, PerceptError>) -> (PathBuf, String, String) {
    match r {
        Err(PerceptError::Parse { path, location, message }) => (path, location, message),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn truncated_ascii_ply_names_the_line() {
    let d = dir("trunc");
    let p = d.join("t.ply");
    std::fs::write(&p, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n").unwrap();
    let (path, loc, msg) = parse_error(io::read_cloud(&p));
    assert_eq!(path, p);
    assert!(loc.contains("line 10") && loc.contains("vertex 2"), "{loc}");
    assert!(msg.contains("ends early"), "{msg}");
}

#[test]
fn faces_indexing_missing_vertices() {
    let d = dir("faces");
    let p = d.join("bad.ply");
    std::fs::write(
        &p,
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
    )
    .unwrap();
    let (_, loc, msg) = parse_error(io::read_mesh(&p));
    assert_eq!(loc, "face 0");
    assert!(msg.contains('7'), "{msg}");
    let o = d.join("bad.obj");
    std::fs::write(&o, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n").unwrap();
    let (path, loc, _) = parse_error(io::read_mesh(&o));
    assert_eq!(path, o);
    assert_eq!(loc, "line 5");
}

#[test]
fn nan_coordinates_are_rejected() {
    let d = dir("nan");
    let p = d.join("nan.ply");
    std::fs::write(&p, "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 nan 0\n").unwrap();
    let (_, loc, _) = parse_error(io::read_cloud(&p));
    assert!(loc.contains("vertex 1"), "{loc}");
    let o = d.join("nan.obj");
    std::fs::write(&o, "v 0 0 0\nv 1 0 0\nv 0 NaN 0\nf 1 2 3\n").unwrap();
    let (_, loc, _) = parse_error(io::read_mesh(&o));
    assert_eq!(loc, "line 3");
}

#[test]
fn empty_clouds_and_zero_area_meshes() {
    let d = dir("empty");
    let p = d.join("empty.ply");
    std::fs::write(
        &p,
        "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
    )
    .unwrap();
    let (_, _, msg) = parse_error(io::read_cloud(&p));
    assert!(msg.contains("empty"), "{msg}");
    let z = d.join("flat.obj");
    std::fs::write(&z, "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap();
    let (_, _, msg) = parse_error(io::read_mesh(&z));
    assert!(msg.contains("zero total area"), "{msg}");
    let cloud_as_mesh = d.join("cloud.ply");
    io::write_ply_cloud(&cloud_as_mesh, &cloud(), PlyEncoding::Ascii).unwrap();
    let (_, _, msg) = parse_error(io::read_mesh(&cloud_as_mesh));
    assert!(msg.contains("no face"), "{msg}");
}

#[test]
fn garbage_missing_and_unknown_files() {
    let d = dir("garbage");
    let g = d.join("g.ply");
    std::fs::write(&g, b"\x00\x01not a ply at all").unwrap();
    let (_, loc, _) = parse_error(io::read_cloud(&g));
    assert!(loc.starts_with("header"), "{loc}");
    let s = d.join("g.stl");
    std::fs::write(&s, b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n").unwrap();
    assert!(matches!(io::read_mesh(&s), Err(PerceptError::Parse { .. })));
    assert!(matches!(io::read_mesh(d.join("missing.obj")), Err(PerceptError::Io { .. })));
    assert!(matches!(io::read_mesh(d.join("x.xyz")), Err(PerceptError::UnsupportedFormat { .. })));
    let msg = io::read_mesh(d.join("missing.obj")).unwrap_err().to_string();
    assert!(msg.contains("missing.obj"), "{msg}");
}

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

/// Hand-made from the PCD 0.7 documentation: an organised 3 x 2 cloud with `x y z rgb` and one missing pixel, in
/// each of PCL's three encodings (the compressed one with LZF literal runs and a back-reference).
#[test]
fn pcd_files_in_every_encoding_read_the_same_grid() {
    let expected = [
        Some(Point3::new(0.1, 0.2, 0.5)),
        Some(Point3::new(0.11, 0.2, 0.5)),
        Some(Point3::new(0.12, 0.2, 0.51)),
        Some(Point3::new(0.1, 0.21, 0.5)),
        None,
        Some(Point3::new(0.12, 0.21, 0.52)),
    ];
    for name in ["organised_ascii.pcd", "organised_binary.pcd", "organised_compressed.pcd"] {
        let pcd = tristar_percept::pcd::read_pcd(data(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((pcd.grid.width(), pcd.grid.height()), (3, 2), "{name}");
        assert!(pcd.normals.is_none());
        for (got, want) in pcd.grid.grid().iter().zip(&expected) {
            match (got, want) {
                (Some(g), Some(w)) => assert!((g - w).norm() < 1e-6, "{name}: {g} vs {w}"),
                (None, None) => {}
                _ => panic!("{name}: {got:?} vs {want:?}"),
            }
        }
        assert_eq!(pcd.grid.get(1, 1), None, "{name}: the missing pixel keeps its cell");
        assert_eq!(io::read_cloud(data(name)).unwrap().len(), 5, "{name}");
    }
}

#[test]
fn pcd_normals_wide_fields_and_padding_read() {
    // pcl::PointNormal-like: float64 positions, float32 normals, a padding field `_` of COUNT 4 and a field of COUNT 3
    let pcd = tristar_percept::pcd::read_pcd(data("normals_binary.pcd")).unwrap();
    assert_eq!(pcd.grid.get(1, 0), Some(Point3::new(-1.0, 0.5, 0.25)));
    assert_eq!(pcd.normals.as_ref().unwrap()[1], Vector3::new(1.0, 0.0, 0.0));
    assert_eq!(pcd.viewpoint.translation.vector, Vector3::new(0.1, 0.0, 0.0));
    let cloud = io::read_cloud(data("normals_binary.pcd")).unwrap();
    assert_eq!(cloud.normals().unwrap()[0], Vector3::new(0.0, 0.0, 1.0));
}

#[test]
fn pcd_round_trips_keep_the_grid() {
    use tristar_percept::depth::OrganizedCloud;
    use tristar_percept::pcd::{PcdEncoding, read_pcd, write_pcd};
    let d = dir("pcd");
    let cells: Vec<Option<Point3<f64>>> =
        (0..12).map(|i| (i % 5 != 3).then(|| Point3::new(0.25 * i as f64, -0.5, 1.0 + 0.125 * i as f64))).collect();
    let grid = OrganizedCloud::new(4, 3, cells).unwrap();
    for enc in [PcdEncoding::Ascii, PcdEncoding::Binary] {
        let p = d.join(format!("g_{enc:?}.pcd"));
        write_pcd(&p, &grid, enc).unwrap();
        assert_eq!(read_pcd(&p).unwrap().grid, grid, "{enc:?}: these values are exact in float32");
    }
}

#[test]
fn bad_pcd_files_are_named_errors() {
    let d = dir("badpcd");
    let head = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\n";
    let huge = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 4000000000000\nHEIGHT 1\n";
    let cases: [(&str, &[u8], &str); 7] = [
        ("short.pcd", b"DATA ascii\n1 2 3\n", "point 1"),
        ("word.pcd", b"DATA ascii\n1 2 3\n1 two 3\n", "not a number"),
        ("bin.pcd", b"DATA binary\n\0\0\0\0", "bytes"),
        ("lzf.pcd", b"DATA binary_compressed\n\x04\0\0\0\x18\0\0\0\x1f\x01\x02\x03", "LZF"),
        ("enc.pcd", b"DATA zip\n", "zip"),
        ("fields.pcd", b"", "no DATA"),
        ("huge.pcd", b"DATA binary\n", "cannot hold"),
    ];
    for (name, tail, expected) in cases {
        let p = d.join(name);
        let mut bytes = if name == "huge.pcd" { huge } else { head }.as_bytes().to_vec();
        bytes.extend_from_slice(tail);
        std::fs::write(&p, bytes).unwrap();
        let err = tristar_percept::pcd::read_pcd(&p).unwrap_err().to_string();
        assert!(err.contains(name) && err.contains(expected), "{name}: {err}");
    }
    let p = d.join("noxyz.pcd");
    std::fs::write(&p, "FIELDS a b\nSIZE 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n1 2\n").unwrap();
    assert!(matches!(tristar_percept::pcd::read_pcd(&p), Err(PerceptError::Parse { .. })));
}
