//! `rectmesh::io::load_polygon_mesh`: polygon meshes read back as written, with no repair.

mod common;

use glam::DVec3;
use rectmesh::PolyMesh;
use rectmesh::io::{MeshError, load_polygon_mesh, read_raw, write_polygon_mesh};
use rectmesh::rng::Rng;

/// Quads, pentagons, a hexagon and a triangle, with coordinates that print awkwardly (long
/// fractions, tiny and huge exponents, negative zero), one unused vertex and one vertex shared
/// out of order.
fn awkward_mesh() -> PolyMesh {
    let mut rng = Rng::new(99);
    let mut positions: Vec<DVec3> = (0..14)
        .map(|_| {
            DVec3::new(
                rng.range_f64(-1.0, 1.0),
                rng.range_f64(-1e6, 1e6),
                rng.range_f64(-1.0, 1.0) * 1e-300,
            )
        })
        .collect();
    positions[3] = DVec3::new(-0.0, 0.1 + 0.2, f64::MIN_POSITIVE / 8.0);
    positions[7] = DVec3::new(f64::MAX, -f64::MAX, 1.0 / 3.0);
    PolyMesh {
        positions,
        polygons: vec![
            vec![0, 1, 2, 3],
            vec![3, 2, 4, 5, 6],
            vec![7, 8, 9, 10, 11, 12],
            vec![12, 11, 0],
            vec![5, 4, 9, 8],
            vec![1, 0, 11, 10, 2],
        ],
    }
}

fn assert_bit_identical(got: &PolyMesh, want: &PolyMesh, what: &str) {
    assert_eq!(got.polygons, want.polygons, "{what}");
    assert_eq!(got.positions.len(), want.positions.len(), "{what}");
    for (i, (a, b)) in got.positions.iter().zip(&want.positions).enumerate() {
        let bits = |p: &DVec3| p.to_array().map(f64::to_bits);
        assert_eq!(bits(a), bits(b), "{what}: vertex {i}: {a} vs {b}");
    }
}

#[test]
fn obj_off_and_ply_read_back_bit_identically() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = awkward_mesh();
    for ext in ["obj", "off", "ply", "OBJ"] {
        let path = dir.path().join(format!("mesh.{ext}"));
        write_polygon_mesh(&path, &mesh.positions, &mesh.polygons).unwrap();
        let back = load_polygon_mesh(&path).unwrap();
        assert_bit_identical(&back, &mesh, ext);
    }
}

#[test]
fn ply_with_long_polygons_reads_back() {
    // More than 255 vertices in one face switches the PLY list count to `uint`.
    let n = 300;
    let positions: Vec<DVec3> = (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            DVec3::new(t.cos(), t.sin(), 0.0)
        })
        .collect();
    let mesh = PolyMesh {
        positions,
        polygons: vec![(0..n as u32).collect(), vec![0, 1, 2, 3]],
    };
    let dir = tempfile::tempdir().unwrap();
    for ext in ["ply", "off", "obj"] {
        let path = dir.path().join(format!("ring.{ext}"));
        write_polygon_mesh(&path, &mesh.positions, &mesh.polygons).unwrap();
        assert_bit_identical(&load_polygon_mesh(&path).unwrap(), &mesh, ext);
    }
}

#[test]
fn nothing_is_repaired() {
    // Duplicate positions, a repeated vertex in a loop, clockwise and counter-clockwise faces side
    // by side, an unused vertex: all kept as written.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("raw.obj");
    std::fs::write(
        &path,
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 1 0 0\nv 9 9 9\n\
         f 1 2 3 4\nf 5 3 2\nf 1 2 2 3\nf -3 -4 -5\n",
    )
    .unwrap();
    let mesh = load_polygon_mesh(&path).unwrap();
    assert_eq!(mesh.positions.len(), 6);
    assert_eq!(mesh.positions[4], DVec3::X);
    assert_eq!(
        mesh.polygons,
        vec![
            vec![0, 1, 2, 3],
            vec![4, 2, 1],
            vec![0, 1, 1, 2],
            vec![3, 2, 1]
        ]
    );
}

#[test]
fn stl_reads_as_a_triangle_soup() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("quad.stl");
    let mesh = awkward_mesh();
    write_polygon_mesh(&path, &mesh.positions, &mesh.polygons[..2]).unwrap();
    let back = load_polygon_mesh(&path).unwrap();
    // A quad and a pentagon: 2 + 3 triangles, three fresh vertices each.
    assert_eq!(back.polygons.len(), 5);
    assert_eq!(back.positions.len(), 15);
    for (i, polygon) in back.polygons.iter().enumerate() {
        let i = i as u32;
        assert_eq!(polygon, &vec![3 * i, 3 * i + 1, 3 * i + 2]);
    }
}

#[test]
fn refuses_empty_non_finite_and_out_of_range() {
    let dir = tempfile::tempdir().unwrap();
    type Expected = fn(&MeshError) -> bool;
    let cases: [(&str, &str, Expected); 8] = [
        ("empty.obj", "", |e| matches!(e, MeshError::Empty { .. })),
        ("nofaces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", |e| {
            matches!(e, MeshError::Empty { .. })
        }),
        ("nofaces.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", |e| {
            matches!(e, MeshError::Empty { .. })
        }),
        ("novertices.off", "OFF\n0 0 0\n", |e| {
            matches!(e, MeshError::Empty { .. })
        }),
        ("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", |e| {
            matches!(
                e,
                MeshError::NonFinite {
                    vertex: 1,
                    line: Some(2),
                    ..
                }
            )
        }),
        (
            "inf.off",
            "OFF\n3 1 0\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n",
            |e| matches!(e, MeshError::NonFinite { vertex: 1, .. }),
        ),
        ("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 4\n", |e| {
            matches!(
                e,
                MeshError::IndexOutOfRange {
                    facet: 0,
                    index: 4,
                    ..
                }
            )
        }),
        (
            "range.off",
            "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n4 0 1 2 7\n",
            |e| {
                matches!(
                    e,
                    MeshError::IndexOutOfRange {
                        facet: 1,
                        index: 7,
                        ..
                    }
                )
            },
        ),
    ];
    for (name, text, expected) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let error = load_polygon_mesh(&path).unwrap_err();
        assert!(expected(&error), "{name}: {error:?}");
    }
    let error = load_polygon_mesh(&dir.path().join("missing.off")).unwrap_err();
    assert!(matches!(error, MeshError::NotFound { .. }), "{error:?}");
    let error = load_polygon_mesh(&dir.path().join("mesh.xyz")).unwrap_err();
    assert!(
        matches!(error, MeshError::UnknownFormat { .. }),
        "{error:?}"
    );
}

/// The fan triangulation of each polygon from its first vertex.
fn fan(mesh: &PolyMesh) -> Vec<[u32; 3]> {
    mesh.polygons
        .iter()
        .flat_map(|p| p[1..].windows(2).map(|w| [p[0], w[0], w[1]]))
        .collect()
}

#[test]
fn real_meshes_fan_back_into_what_read_raw_parses() {
    let paths = common::all_mesh_paths();
    if paths.is_empty() {
        eprintln!("skipping: no real meshes (set RECTMESH_MESHES or provide ../shared/meshes)");
        return;
    }
    for path in paths {
        let raw = read_raw(&path).unwrap();
        let mesh = load_polygon_mesh(&path).unwrap();
        assert_eq!(mesh.positions, raw.positions, "{}", path.display());
        assert_eq!(fan(&mesh), raw.triangles, "{}", path.display());
        assert_eq!(mesh.polygons.len(), raw.face_offsets.len());
        let polygons = mesh.polygons.iter().filter(|p| p.len() > 3).count();
        assert_eq!(polygons, raw.polygons_triangulated, "{}", path.display());
    }
}
