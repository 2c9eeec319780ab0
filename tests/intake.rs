//! Intake on the real meshes of the shared folder, on hostile input (random bytes, truncations, byte
//! flips, lying headers), and through the file-level error paths.

mod common;

use std::collections::HashMap;
use std::path::Path;
use std::time::Instant;

use rectmesh::io::{self, Format, LoadedMesh, MeshError, parse, read_raw, repair};
use rectmesh::mesh::TriMesh;

/// Facets, vertices and boundary edges of each real mesh after intake, from the meshes' README.
const KNOWN: [(&str, usize, usize, usize); 13] = [
    ("amo.off", 180_220, 90_112, 0),
    ("anchor.off", 1_050, 519, 0),
    ("anchor_dense.off", 7_598, 3_793, 0),
    ("bunny.off", 6_966, 3_485, 0),
    ("capsule.obj", 10_000, 5_002, 0),
    ("couplingdown.off", 3_714, 1_841, 0),
    ("cylinder.off", 2_262, 1_200, 136),
    ("elephant.off", 40_022, 20_007, 0),
    ("fandisk.off", 12_946, 6_475, 0),
    ("mushroom.off", 4_608, 2_337, 64),
    ("rocker-arm.obj", 20_088, 10_044, 0),
    ("sphere.off", 32_136, 16_070, 0),
    ("torus.stl", 8_700, 4_350, 0),
];

/// Asserts the intake invariants: ids in range, no repeated vertex, every undirected edge in at most
/// two facets traversing it in opposite directions, every vertex used. Returns the boundary edges.
fn assert_clean(mesh: &TriMesh, name: &str) -> usize {
    let mut used = vec![false; mesh.vertex_count()];
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for t in &mesh.triangles {
        assert!(
            t.iter().all(|&v| (v as usize) < mesh.vertex_count()),
            "{name}: {t:?}"
        );
        assert!(
            t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
            "{name}: {t:?}"
        );
        for k in 0..3 {
            used[t[k] as usize] = true;
            let count = directed.entry((t[k], t[(k + 1) % 3])).or_default();
            *count += 1;
            assert_eq!(
                *count,
                1,
                "{name}: edge {:?} twice in one direction",
                (t[k], t[(k + 1) % 3])
            );
        }
    }
    assert!(used.iter().all(|&u| u), "{name}: unused vertex");
    assert!(mesh.positions.iter().all(|p| p.is_finite()), "{name}");
    directed
        .keys()
        .filter(|(a, b)| !directed.contains_key(&(*b, *a)))
        .count()
}

fn load_known(name: &str) -> Option<LoadedMesh> {
    let path = common::mesh_path(name)?;
    Some(io::load(&path).unwrap_or_else(|e| panic!("{e}")))
}

#[test]
fn every_real_mesh_loads_clean_with_its_known_counts() {
    let paths = common::all_mesh_paths();
    if paths.is_empty() {
        return;
    }
    assert_eq!(
        paths.len(),
        KNOWN.len(),
        "a mesh was added or removed: update KNOWN"
    );
    for (name, facets, vertices, boundary) in KNOWN {
        let loaded = load_known(name).unwrap();
        let mesh = &loaded.mesh;
        assert_eq!(
            (mesh.facet_count(), mesh.vertex_count()),
            (facets, vertices),
            "{name}"
        );
        assert_eq!(assert_clean(mesh, name), boundary, "{name}");
        let repairs = loaded.report.repairs;
        assert_eq!(repairs.boundary_edges, boundary, "{name}");
        assert_eq!(
            (repairs.components, repairs.non_orientable_components),
            (1, 0),
            "{name}"
        );
        assert_eq!(
            repairs.closed_components,
            usize::from(boundary == 0),
            "{name}"
        );
        if boundary == 0 {
            assert!(
                mesh.signed_volume() > 0.0,
                "{name}: closed with non-positive volume"
            );
        }
        assert_eq!(
            repairs.flipped_facets, 0,
            "{name}: the files are consistently oriented"
        );
        assert_eq!(loaded.facet_origin.len(), facets, "{name}");
        assert!(
            loaded.facet_origin.windows(2).all(|w| w[0] < w[1]),
            "{name}"
        );
        assert!(
            loaded
                .facet_origin
                .last()
                .is_some_and(|&f| (f as usize) < loaded.report.facets_in_file),
            "{name}"
        );
        assert_eq!(
            loaded.report.format,
            name.rsplit('.').next().unwrap(),
            "{name}"
        );
    }
}

#[test]
fn fandisk_needs_no_repair() {
    let Some(loaded) = load_known("fandisk.off") else {
        return;
    };
    assert_eq!(loaded.report.repairs.changes(), 0, "{:?}", loaded.report);
    assert_eq!(
        (loaded.report.facets_in_file, loaded.report.vertices_in_file),
        (12_946, 6_475)
    );
    assert_eq!(loaded.facet_origin, (0..12_946).collect::<Vec<u32>>());
}

#[test]
fn torus_soup_is_welded() {
    let Some(loaded) = load_known("torus.stl") else {
        return;
    };
    let report = &loaded.report;
    assert_eq!(
        (report.facets_in_file, report.vertices_in_file),
        (8_700, 26_100)
    );
    assert_eq!(report.repairs.merged_vertices, 21_750);
    assert_eq!(report.repairs.changes(), 21_750, "{report:?}");
}

#[test]
fn capsule_loses_its_pole_triangles() {
    let Some(loaded) = load_known("capsule.obj") else {
        return;
    };
    let report = &loaded.report;
    let repairs = report.repairs;
    assert_eq!(
        (report.facets_in_file, report.vertices_in_file),
        (10_200, 5_252)
    );
    assert_eq!(repairs.merged_vertices, 250);
    assert_eq!(repairs.degenerate_facets + repairs.zero_area_facets, 200);
    assert_eq!(
        repairs.duplicate_facets + repairs.non_manifold_edges + repairs.non_manifold_vertices,
        0
    );
    assert_eq!(repairs.isolated_vertices, 0);
    assert_eq!(loaded.facet_origin.len(), 10_000);
    assert_eq!(repairs.boundary_edges, 0, "closed after cleaning");
}

#[test]
fn the_report_is_serialisable() {
    let Some(loaded) = load_known("cylinder.off") else {
        return;
    };
    fn assert_serialize<T: serde::Serialize>(_: &T) {}
    assert_serialize(&loaded.report);
}

#[test]
fn a_real_mesh_survives_every_writer() {
    let Some(loaded) = load_known("bunny.off") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for name in ["b.obj", "b.off", "b.ply", "b.stl"] {
        let path = dir.path().join(name);
        io::write_tri_mesh(&path, &loaded.mesh).unwrap();
        let again = io::load(&path).unwrap();
        assert_eq!(
            again.mesh.facet_count(),
            loaded.mesh.facet_count(),
            "{name}"
        );
        assert_eq!(
            again.mesh.vertex_count(),
            loaded.mesh.vertex_count(),
            "{name}"
        );
        if name != "b.stl" {
            assert_eq!(again.mesh, loaded.mesh, "{name}");
        }
    }
}

#[test]
fn file_level_errors_are_typed() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.off");
    assert!(matches!(
        read_raw(&missing),
        Err(MeshError::NotFound { .. })
    ));
    let error = io::load(&missing).unwrap_err();
    assert!(
        error.to_string().ends_with("missing.off: file not found"),
        "{error}"
    );

    let odd = dir.path().join("mesh.3ds");
    std::fs::write(&odd, "x").unwrap();
    let error = read_raw(&odd).unwrap_err();
    assert!(matches!(&error, MeshError::UnknownFormat { extension, .. } if extension == "3ds"));
    assert!(matches!(
        read_raw(&dir.path().join("noext")),
        Err(MeshError::UnknownFormat { .. })
    ));

    let folder = dir.path().join("folder.obj");
    std::fs::create_dir(&folder).unwrap();
    assert!(matches!(read_raw(&folder), Err(MeshError::Io { .. })));

    let upper = dir.path().join("UPPER.OBJ");
    std::fs::write(&upper, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    assert_eq!(io::load(&upper).unwrap().report.format, "obj");

    let points = dir.path().join("points.obj");
    std::fs::write(&points, "v 0 0 0\n").unwrap();
    assert!(matches!(io::load(&points), Err(MeshError::Empty { .. })));
}

#[test]
fn lying_headers_fail_fast_without_huge_allocations() {
    let path = Path::new("lie");
    let huge = format!("{}", u64::MAX);
    let cases: Vec<(Format, Vec<u8>)> = vec![
        (Format::Off, b"OFF\n4000000000 4000000000 0\n0 0 0\n".to_vec()),
        (Format::Off, format!("OFF\n{huge} 1 0\n").into_bytes()),
        (Format::Off, b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2000000000 0 1 2\n".to_vec()),
        (Format::Off, [&b"OFF BINARY\n"[..], &[0x7f; 12]].concat()),
        (
            Format::Ply,
            format!(
                "ply\nformat binary_little_endian 1.0\nelement vertex {huge}\nproperty float x\n\
                 property float y\nproperty float z\nelement face 1\n\
                 property list uint uint vertex_indices\nend_header\n"
            )
            .into_bytes(),
        ),
        (
            Format::Ply,
            b"ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list uint uint vertex_indices\n\
              end_header\n\xff\xff\xff\xff\0\0\0\0"
                .to_vec(),
        ),
        (Format::Ply, format!("ply\nformat ascii 1.0\nelement empty {huge}\nend_header\n").into_bytes()),
        (Format::Stl, [&[b' '; 80][..], &[0xff; 4], &[0; 50]].concat()),
    ];
    for (format, bytes) in cases {
        let start = Instant::now();
        let result = parse(&bytes, format, path);
        if let Ok(raw) = result {
            assert!(repair(raw).is_err(), "{format:?} {bytes:?}");
        }
        assert!(start.elapsed().as_secs_f64() < 1.0, "{format:?}: too slow");
    }
}

/// A small deterministic generator (xorshift64*).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const FORMATS: [Format; 4] = [Format::Obj, Format::Off, Format::Ply, Format::Stl];

/// Parses and, when that succeeds, repairs: neither may panic.
fn exercise(bytes: &[u8], format: Format) {
    if let Ok(raw) = parse(bytes, format, Path::new("fuzz")) {
        let _ = repair(raw);
    }
}

#[test]
fn random_bytes_and_token_soups_never_panic() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let words: [&[u8]; 40] = [
        b"v",
        b"f",
        b"vt",
        b"vn",
        b"1",
        b"2",
        b"3",
        b"-1",
        b"0",
        b"4",
        b"1/2/3",
        b"1//1",
        b"0.5",
        b"-2e3",
        b"nan",
        b"inf",
        b"OFF",
        b"COFF",
        b"BINARY",
        b"ply",
        b"format",
        b"ascii",
        b"binary_big_endian",
        b"element",
        b"vertex",
        b"face",
        b"property",
        b"list",
        b"uchar",
        b"int",
        b"float",
        b"x",
        b"y",
        b"z",
        b"vertex_indices",
        b"end_header",
        b"solid",
        b"facet",
        b"endfacet",
        b"99999999999",
    ];
    let separators: [&[u8]; 5] = [b" ", b"\n", b"\r\n", b"\t", b"#"];
    for round in 0..3000 {
        let len = rng.below(if round % 10 == 0 { 2000 } else { 120 });
        let noise: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        let mut soup = Vec::new();
        for _ in 0..rng.below(60) {
            soup.extend_from_slice(words[rng.below(words.len())]);
            soup.extend_from_slice(separators[rng.below(separators.len())]);
        }
        for format in FORMATS {
            exercise(&noise, format);
            exercise(&soup, format);
        }
    }
}

#[test]
fn truncated_and_corrupted_real_meshes_never_panic() {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let specials = [b'\n', b' ', b'-', b'9', b'.', b'e', b'/', b'#', 0, 0xff];
    for path in common::all_mesh_paths() {
        let bytes = std::fs::read(&path).unwrap();
        let format = Format::from_path(&path).unwrap();
        let budget = if bytes.len() > 2_000_000 { 6 } else { 60 };
        let header = 200.min(bytes.len());
        let cuts = (0..budget)
            .map(|i| i * bytes.len() / budget)
            .chain((0..24).map(|_| rng.below(header)))
            .chain([bytes.len().saturating_sub(1)]);
        for cut in cuts {
            // Small files also go to the other parsers: wrong-format input must fail cleanly too.
            if bytes.len() < 500_000 {
                FORMATS.iter().for_each(|&f| exercise(&bytes[..cut], f));
            } else {
                exercise(&bytes[..cut], format);
            }
        }
        for _ in 0..budget {
            let mut corrupt = bytes.clone();
            for _ in 0..1 + rng.below(8) {
                // Bias towards the header, where a flipped byte changes the most.
                let at = if rng.below(2) == 0 {
                    rng.below(header)
                } else {
                    rng.below(corrupt.len())
                };
                corrupt[at] = if rng.below(2) == 0 {
                    specials[rng.below(specials.len())]
                } else {
                    rng.next() as u8
                };
            }
            exercise(&corrupt, format);
        }
    }
}

/// `cargo test --release --test intake -- --ignored --nocapture` prints the load times of the two timing
/// meshes, and checks the 0.3 s target for `amo.off` in an optimised build.
#[test]
#[ignore = "timing; run in release"]
fn load_timing() {
    for name in ["amo.off", "rocker-arm.obj"] {
        let Some(path) = common::mesh_path(name) else {
            return;
        };
        let best = (0..5)
            .map(|_| {
                let start = Instant::now();
                io::load(&path).unwrap();
                start.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min);
        println!("{name}: load in {:.1} ms (best of 5)", best * 1e3);
        if name == "amo.off" && !cfg!(debug_assertions) {
            assert!(best < 0.3, "amo.off took {best:.3} s");
        }
    }
}
