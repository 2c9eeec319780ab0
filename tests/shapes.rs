//! Properties of the built-in shapes: topology, exact geometry, jitter, counts, determinism.

use std::collections::{HashMap, HashSet};
use std::f64::consts::TAU;

use glam::DVec3;
use rectmesh::mesh::TriMesh;
use rectmesh::shapes::{CAD_BLOCKS, CAD_OFFSET, Shape, ShapeParams, generate};

fn params(resolution: u32, jitter: f64, seed: u64) -> ShapeParams {
    ShapeParams {
        resolution,
        jitter,
        seed,
    }
}

/// Directed edge → number of facets traversing it.
fn directed_edges(m: &TriMesh) -> HashMap<(u32, u32), usize> {
    let mut e = HashMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            *e.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
        }
    }
    e
}

fn undirected_edge_count(m: &TriMesh) -> usize {
    directed_edges(m)
        .keys()
        .map(|&(a, b)| (a.min(b), a.max(b)))
        .collect::<HashSet<_>>()
        .len()
}

fn euler(m: &TriMesh) -> i64 {
    m.vertex_count() as i64 - undirected_edge_count(m) as i64 + m.facet_count() as i64
}

/// Boundary edges (directed, as traversed by their single facet).
fn boundary_edges(m: &TriMesh) -> Vec<(u32, u32)> {
    let e = directed_edges(m);
    e.keys()
        .filter(|&&(a, b)| !e.contains_key(&(b, a)))
        .copied()
        .collect()
}

/// Checks the combinatorial and basic geometric invariants shared by all shapes.
fn check_mesh(shape: Shape, m: &TriMesh) {
    let name = shape.name();
    assert!(m.facet_count() > 0, "{name}: empty");
    // Indices in range, no repeated vertex in a facet, no isolated vertex.
    let mut used = vec![false; m.vertex_count()];
    for t in &m.triangles {
        assert!(t.iter().all(|&v| (v as usize) < m.vertex_count()), "{name}");
        assert!(
            t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
            "{name}: repeated vertex"
        );
        for &v in t {
            used[v as usize] = true;
        }
    }
    assert!(used.iter().all(|&u| u), "{name}: isolated vertex");
    // No duplicate facets (in any rotation or orientation).
    let mut seen = HashSet::new();
    for t in &m.triangles {
        let mut s = *t;
        s.sort_unstable();
        assert!(seen.insert(s), "{name}: duplicate facet {t:?}");
    }
    // No duplicate vertex positions.
    let mut pos = HashSet::new();
    for p in &m.positions {
        assert!(p.is_finite(), "{name}");
        assert!(
            pos.insert(p.to_array().map(f64::to_bits)),
            "{name}: duplicate position {p}"
        );
    }
    // No degenerate facets: area well above rounding relative to the local edge length.
    for f in 0..m.facet_count() {
        let [a, b, c] = m.facet_points(f);
        let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
        let area = m.facet_vector_area(f).length();
        assert!(area > 1e-3 * longest * longest, "{name}: sliver facet {f}");
    }
    // Each directed edge once: consistent orientation and at most two facets per edge.
    let e = directed_edges(m);
    assert!(
        e.values().all(|&c| c == 1),
        "{name}: inconsistent orientation"
    );
    if shape.is_closed() {
        assert!(
            e.keys().all(|&(a, b)| e.contains_key(&(b, a))),
            "{name}: not watertight"
        );
        assert!(m.signed_volume() > 0.0, "{name}: inward orientation");
    } else {
        assert!(
            !boundary_edges(m).is_empty(),
            "{name}: open shape without boundary"
        );
        // Open sheets face +z.
        let nz: f64 = (0..m.facet_count()).map(|f| m.facet_vector_area(f).z).sum();
        if shape != Shape::Cylinder {
            assert!(nz > 0.0, "{name}: normals not towards +z");
        }
    }
    // Manifold at vertices: the facets around each vertex form a single fan (one cycle for closed
    // shapes, one cycle or one open fan for open ones).
    let mut around: HashMap<u32, Vec<(u32, u32)>> = HashMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            around
                .entry(t[k])
                .or_default()
                .push((t[(k + 1) % 3], t[(k + 2) % 3]));
        }
    }
    for (v, fan) in &around {
        let next: HashMap<u32, u32> = fan.iter().copied().collect();
        let has_pred: HashSet<u32> = fan.iter().map(|&(_, b)| b).collect();
        let start = fan
            .iter()
            .map(|&(a, _)| a)
            .find(|a| !has_pred.contains(a))
            .unwrap_or(fan[0].0);
        if shape.is_closed() {
            assert!(
                fan.iter().all(|(a, _)| has_pred.contains(a)),
                "{name}: open fan at {v}"
            );
        }
        let mut steps = 0;
        let mut cur = start;
        while let Some(&n) = next.get(&cur) {
            steps += 1;
            cur = n;
            if cur == start {
                break;
            }
        }
        assert_eq!(steps, fan.len(), "{name}: non-manifold vertex {v}");
    }
}

fn in_cad(p: DVec3, tol: f64) -> bool {
    CAD_BLOCKS.iter().any(|(lo, hi)| {
        (0..3).all(|a| {
            let x = p[a] - CAD_OFFSET[a];
            lo[a] - tol <= x && x <= hi[a] + tol
        })
    })
}

/// Distance-like residual of `p` from the exact surface (0 on it).
fn residual(shape: Shape, p: DVec3) -> f64 {
    let rho = p.truncate().length();
    let out = |x: f64| x.max(0.0);
    match shape {
        Shape::Box => [p.x.abs() - 1.0, p.y.abs() - 0.75, p.z.abs() - 0.5]
            .into_iter()
            .fold(f64::NEG_INFINITY, f64::max)
            .abs(),
        Shape::Cylinder => (rho - 1.0).abs() + out(p.z.abs() - 2.6),
        Shape::CappedCylinder => {
            ((rho - 1.0).abs() + out(p.z.abs() - 2.6)).min((p.z.abs() - 2.6).abs() + out(rho - 1.0))
        }
        Shape::Torus => (((rho - 2.0).powi(2) + p.z * p.z).sqrt() - 0.7).abs(),
        Shape::Capsule => {
            let axis = DVec3::new(0.0, 0.0, p.z.clamp(-1.0, 1.0));
            (p.distance(axis) - 0.5).abs()
        }
        Shape::Ellipsoid => ((p / DVec3::new(1.6, 1.0, 0.6)).length_squared() - 1.0).abs(),
        Shape::Sphere => (p.length() - 1.0).abs(),
        Shape::Cone => ((rho - (1.0 - p.z) / 2.0).abs() + out(p.z.abs() - 1.0))
            .min((p.z + 1.0).abs() + out(rho - 1.0)),
        Shape::Saddle => {
            (p.z - (p.x * p.x - p.y * p.y) / 2.0).abs()
                + out(p.x.abs() - 1.0)
                + out(p.y.abs() - 1.0)
        }
        Shape::CadPart => {
            // On the boundary: in the closed solid, with points just outside in one of the 26
            // lattice directions (diagonals are needed at concave edges and corners).
            let steps = [-1.0, 0.0, 1.0];
            let on = in_cad(p, 1e-12)
                && steps.iter().any(|&dx| {
                    steps.iter().any(|&dy| {
                        steps
                            .iter()
                            .any(|&dz| !in_cad(p + 1e-7 * DVec3::new(dx, dy, dz), 0.0))
                    })
                });
            if on { 0.0 } else { 1.0 }
        }
        Shape::PlaneWithHole => {
            p.z.abs() + out(p.x.abs() - 1.0) + out(p.y.abs() - 1.0) + out(0.3 - rho)
        }
        Shape::Strip => {
            let a = 18.4f64.to_radians();
            let (u, v) = (
                DVec3::new(a.cos(), a.sin(), 0.0),
                DVec3::new(-a.sin(), a.cos(), 0.0),
            );
            p.z.abs() + out(p.dot(u).abs() - 5.0) + out(p.dot(v).abs() - 0.05)
        }
    }
}

#[test]
fn names_round_trip_and_are_unique() {
    let names: HashSet<&str> = Shape::ALL.iter().map(|s| s.name()).collect();
    assert_eq!(names.len(), Shape::ALL.len());
    for s in Shape::ALL {
        assert_eq!(Shape::from_name(s.name()), Some(s));
        assert!(!s.description().is_empty());
        assert!(s.name().chars().all(|c| c.is_ascii_lowercase() || c == '-'));
    }
    assert_eq!(Shape::from_name("Box"), None);
    assert_eq!(Shape::from_name("teapot"), None);
    assert_eq!(Shape::CappedCylinder.name(), "capped-cylinder");
    assert_eq!(ShapeParams::default().resolution, 32);
    assert_eq!(ShapeParams::default().jitter, 0.0);
}

#[test]
fn all_shapes_are_valid_meshes_on_their_surface() {
    for shape in Shape::ALL {
        for (res, jitter, seed) in [
            (1, 0.0, 0),
            (12, 0.0, 0),
            (32, 0.0, 0),
            (12, 0.45, 1),
            (32, 0.3, 7),
        ] {
            let m = generate(shape, &params(res, jitter, seed));
            check_mesh(shape, &m);
            let (lo, hi) = m.bounds().unwrap();
            let scale = (hi - lo).max_element();
            for p in &m.positions {
                let r = residual(shape, *p);
                assert!(
                    r <= 1e-12 * scale,
                    "{}: {p} off the surface by {r}",
                    shape.name()
                );
            }
            let chi = euler(&m);
            let expected = match shape {
                Shape::Torus | Shape::Cylinder | Shape::PlaneWithHole => 0,
                s if s.is_closed() => 2,
                _ => 1,
            };
            assert_eq!(chi, expected, "{}: Euler characteristic", shape.name());
        }
    }
}

#[test]
fn planar_facets_lie_on_the_polyhedral_surfaces() {
    // Facet centroids of the box and the CAD part lie on the surface too, so no facet cuts a
    // corner off across a crease, also with jitter.
    for shape in [Shape::Box, Shape::CadPart] {
        for jitter in [0.0, 0.45] {
            let m = generate(shape, &params(16, jitter, 3));
            for f in 0..m.facet_count() {
                assert!(
                    residual(shape, m.facet_centroid(f)) < 1e-12,
                    "{}",
                    shape.name()
                );
            }
        }
    }
}

#[test]
fn canonical_dimensions() {
    let dims = |s: Shape| {
        let (lo, hi) = generate(s, &ShapeParams::default()).bounds().unwrap();
        (lo, hi)
    };
    let close = |a: DVec3, b: DVec3| (a - b).abs().max_element() < 1e-12;
    let (lo, hi) = dims(Shape::Box);
    assert!(close(lo, DVec3::new(-1.0, -0.75, -0.5)) && close(hi, DVec3::new(1.0, 0.75, 0.5)));
    let (lo, hi) = dims(Shape::CadPart);
    assert!(close(lo, DVec3::new(-2.0, -1.5, -1.0)) && close(hi, DVec3::new(2.0, 1.5, 1.0)));
    let (lo, hi) = dims(Shape::Cylinder);
    assert!((lo.z + 2.6).abs() < 1e-12 && (hi.z - 2.6).abs() < 1e-12 && (hi.x - 1.0).abs() < 1e-12);
    let (lo, hi) = dims(Shape::Capsule);
    assert!((lo.z + 1.5).abs() < 1e-12 && (hi.z - 1.5).abs() < 1e-12);
    let (lo, hi) = dims(Shape::Cone);
    assert!((lo.z + 1.0).abs() < 1e-12 && (hi.z - 1.0).abs() < 1e-12 && (hi.x - 1.0).abs() < 1e-12);
    let (_, hi) = dims(Shape::Torus);
    assert!((hi.x - 2.7).abs() < 1e-12 && (hi.z - 0.7).abs() < 0.01);
    // Volumes approach the analytic ones (inscribed polyhedra: slightly below).
    let vol = |s: Shape, res: u32| generate(s, &params(res, 0.0, 0)).signed_volume();
    assert!((vol(Shape::Box, 8) - 3.0).abs() < 1e-12);
    assert!((vol(Shape::CadPart, 8) - 17.25).abs() < 1e-12);
    let sphere = 4.0 / 3.0 * std::f64::consts::PI;
    assert!(vol(Shape::Sphere, 16) < sphere && vol(Shape::Sphere, 16) > 0.99 * sphere);
    let ell = sphere * 1.6 * 0.6;
    assert!((vol(Shape::Ellipsoid, 16) - ell).abs() < 0.01 * ell);
    let torus = TAU * 2.0 * std::f64::consts::PI * 0.49;
    assert!((vol(Shape::Torus, 64) - torus).abs() < 0.02 * torus);
    let capsule = std::f64::consts::PI * 0.25 * 2.0 + sphere * 0.125;
    assert!((vol(Shape::Capsule, 64) - capsule).abs() < 0.01 * capsule);
    let cone = std::f64::consts::PI * 2.0 / 3.0;
    assert!((vol(Shape::Cone, 64) - cone).abs() < 0.01 * cone);
    let cyl = std::f64::consts::PI * 5.2;
    assert!((vol(Shape::CappedCylinder, 64) - cyl).abs() < 0.01 * cyl);
}

fn r(x: f64) -> usize {
    x.round() as usize
}

#[test]
fn documented_facet_counts() {
    for n in [1u32, 2, 3, 5, 8, 16, 31, 32, 50] {
        let count = |s: Shape| generate(s, &params(n, 0.0, 0)).facet_count();
        let nf = f64::from(n);
        let (nx, ny, nz) = (n as usize, r(0.75 * nf).max(1), r(0.5 * nf).max(1));
        assert_eq!(
            count(Shape::Box),
            4 * (nx * ny + ny * nz + nz * nx),
            "box {n}"
        );
        assert_eq!(count(Shape::Sphere), 20 * (n * n) as usize);
        assert_eq!(count(Shape::Ellipsoid), 20 * (n * n) as usize);
        assert_eq!(
            generate(Shape::Sphere, &params(n, 0.0, 0)).vertex_count(),
            10 * (n * n) as usize + 2
        );
        assert_eq!(count(Shape::Saddle), 2 * (n * n) as usize);
        let k = r(nf / 8.0).max(1);
        assert_eq!(count(Shape::CadPart), 384 * k * k, "cad {n}");
        let (l, w) = (4 * n as usize, r(4.0 * nf / 100.0).max(1));
        assert_eq!(count(Shape::Strip), 2 * l * w);
        if n >= 3 {
            let m = r(5.2 * nf / TAU).max(1);
            assert_eq!(count(Shape::Cylinder), 2 * n as usize * m, "cylinder {n}");
            let kk = r(nf / TAU).max(1);
            let c = |i: usize| {
                if i == 0 {
                    1
                } else {
                    r(nf * i as f64 / kk as f64).max(3)
                }
            };
            let disc: usize = (0..kk).map(|i| c(i) + c(i + 1)).sum::<usize>() - 1;
            assert_eq!(
                count(Shape::CappedCylinder),
                2 * n as usize * m + 2 * disc,
                "capped {n}"
            );
            let mt = r(0.35 * nf).max(3);
            assert_eq!(count(Shape::Torus), 2 * n as usize * mt, "torus {n}");
        }
        let outer = 8 * r(nf / 8.0).max(1);
        let inner = r(0.6 * std::f64::consts::PI * outer as f64 / 8.0).max(6);
        let bands = r(0.7 * outer as f64 / 8.0).max(1);
        let c = |k: usize| {
            if k == bands {
                outer
            } else {
                r(inner as f64 + (outer - inner) as f64 * k as f64 / bands as f64)
            }
        };
        let hole: usize = (0..bands).map(|k| c(k) + c(k + 1)).sum();
        assert_eq!(count(Shape::PlaneWithHole), hole, "plane-with-hole {n}");
    }
    assert!(generate(Shape::Sphere, &params(64, 0.0, 0)).facet_count() >= 50_000);
}

#[test]
fn facet_counts_grow_with_resolution() {
    for shape in Shape::ALL {
        let count = |n: u32| generate(shape, &params(n, 0.0, 0)).facet_count();
        let doubling: Vec<usize> = [8, 16, 32, 64].into_iter().map(count).collect();
        assert!(
            doubling.windows(2).all(|w| w[0] < w[1]),
            "{}: {doubling:?}",
            shape.name()
        );
        let fine: Vec<usize> = (3..=40).map(count).collect();
        assert!(
            fine.windows(2).all(|w| w[0] <= w[1]),
            "{}: {fine:?}",
            shape.name()
        );
    }
}

/// Unit normal of facet f.
fn normal(m: &TriMesh, f: usize) -> DVec3 {
    m.facet_vector_area(f).normalize()
}

#[test]
fn box_faces_are_quad_grids_and_stay_planar_under_jitter() {
    for n in [1u32, 3, 10, 16] {
        for jitter in [0.0, 0.45] {
            let m = generate(Shape::Box, &params(n, jitter, 11));
            let nf = f64::from(n);
            let cells = [n as usize, r(0.75 * nf).max(1), r(0.5 * nf).max(1)];
            // Each facet normal is exactly a signed axis; count facets per face.
            let mut per_face: HashMap<(usize, bool), Vec<usize>> = HashMap::new();
            for f in 0..m.facet_count() {
                let nrm = normal(&m, f);
                let axis = (0..3)
                    .max_by(|&a, &b| nrm[a].abs().total_cmp(&nrm[b].abs()))
                    .unwrap();
                assert!((nrm[axis].abs() - 1.0).abs() < 1e-12, "tilted facet {nrm}");
                per_face.entry((axis, nrm[axis] > 0.0)).or_default().push(f);
            }
            assert_eq!(per_face.len(), 6);
            for ((axis, _), facets) in &per_face {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                assert_eq!(facets.len(), 2 * cells[u] * cells[v], "face {axis}");
            }
            // Creases: adjacent facets from different faces meet at exactly 90°.
            let mut edge_facets: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
            for (f, t) in m.triangles.iter().enumerate() {
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    edge_facets.entry((a.min(b), a.max(b))).or_default().push(f);
                }
            }
            for fs in edge_facets.values() {
                let d = normal(&m, fs[0]).dot(normal(&m, fs[1]));
                assert!(
                    d.abs() < 1e-12 || (d - 1.0).abs() < 1e-12,
                    "crease not sharp: {d}"
                );
            }
        }
    }
    // Regular box: the quads of a face form an axis-aligned grid with the same cell size rule.
    let m = generate(Shape::Box, &params(8, 0.0, 0));
    let xs: HashSet<u64> = m.positions.iter().map(|p| p.x.to_bits()).collect();
    let ys: HashSet<u64> = m.positions.iter().map(|p| p.y.to_bits()).collect();
    let zs: HashSet<u64> = m.positions.iter().map(|p| p.z.to_bits()).collect();
    assert_eq!((xs.len(), ys.len(), zs.len()), (9, 7, 5));
}

#[test]
fn jitter_moves_only_free_vertices_and_is_bounded() {
    // Corners of the box and the cone apex never move; everything else moves by a bounded amount.
    let regular = generate(Shape::Box, &params(8, 0.0, 0));
    let jittered = generate(Shape::Box, &params(8, 0.45, 5));
    assert_eq!(regular.triangles, jittered.triangles);
    let h = 2.0 / 8.0;
    let mut moved = 0;
    for (p, q) in regular.positions.iter().zip(&jittered.positions) {
        let corner = (p.x.abs() - 1.0).abs() < 1e-12
            && (p.y.abs() - 0.75).abs() < 1e-12
            && (p.z.abs() - 0.5).abs() < 1e-12;
        if corner {
            assert_eq!(p, q);
        }
        let d = p.distance(*q);
        assert!(d <= 0.45 * h + 1e-12, "moved {d}");
        // Crease vertices (two coordinates at the extremes) move along their crease only.
        let extreme = [p.x.abs() == 1.0, p.y.abs() == 0.75, p.z.abs() == 0.5];
        for a in 0..3 {
            if extreme[a] {
                assert_eq!(p[a], q[a]);
            }
        }
        moved += usize::from(d > 0.0);
    }
    assert!(moved > regular.vertex_count() * 9 / 10);
    let cone = generate(Shape::Cone, &params(16, 0.45, 5));
    assert!(
        cone.positions.contains(&DVec3::new(0.0, 0.0, 1.0)),
        "apex moved"
    );
    // Open cylinder rims stay on their planes; plane-with-hole boundaries on square and circle.
    let cyl = generate(Shape::Cylinder, &params(16, 0.45, 5));
    for (a, b) in boundary_edges(&cyl) {
        for v in [a, b] {
            assert_eq!(cyl.positions[v as usize].z.abs(), 2.6);
        }
    }
    let hole = generate(Shape::PlaneWithHole, &params(32, 0.45, 5));
    for (a, _) in boundary_edges(&hole) {
        let p = hole.positions[a as usize];
        let on_square = p.x.abs() == 1.0 || p.y.abs() == 1.0;
        let on_circle = (p.truncate().length() - 0.3).abs() < 1e-15;
        assert!(on_square ^ on_circle, "{p}");
    }
}

#[test]
fn jitter_never_flips_facets_against_the_analytic_normal() {
    let gradient = |s: Shape, p: DVec3| -> DVec3 {
        match s {
            Shape::Sphere => p,
            Shape::Ellipsoid => p / DVec3::new(1.6 * 1.6, 1.0, 0.36),
            Shape::Torus => {
                let c = p.truncate().normalize().extend(0.0) * 2.0;
                p - c
            }
            Shape::Cylinder => p.truncate().extend(0.0),
            Shape::Saddle | Shape::PlaneWithHole | Shape::Strip => DVec3::new(-p.x, p.y, 1.0),
            _ => unreachable!(),
        }
    };
    let shapes = [
        Shape::Sphere,
        Shape::Ellipsoid,
        Shape::Torus,
        Shape::Cylinder,
        Shape::Saddle,
        Shape::PlaneWithHole,
        Shape::Strip,
    ];
    for s in shapes {
        for seed in 0..3 {
            let m = generate(s, &params(24, 0.45, seed));
            for f in 0..m.facet_count() {
                let g = if matches!(s, Shape::PlaneWithHole | Shape::Strip) {
                    DVec3::Z
                } else {
                    gradient(s, m.facet_centroid(f))
                };
                assert!(
                    normal(&m, f).dot(g.normalize()) > 0.5,
                    "{}: facet {f} folded",
                    s.name()
                );
            }
        }
    }
}

#[test]
fn generation_is_deterministic_and_seeded() {
    for shape in Shape::ALL {
        let a = generate(shape, &params(16, 0.3, 42));
        let b = generate(shape, &params(16, 0.3, 42));
        let c = generate(shape, &params(16, 0.3, 43));
        let bits = |m: &TriMesh| -> Vec<[u64; 3]> {
            m.positions
                .iter()
                .map(|p| p.to_array().map(f64::to_bits))
                .collect()
        };
        assert_eq!(bits(&a), bits(&b), "{}", shape.name());
        assert_eq!(a.triangles, b.triangles);
        assert_eq!(a.triangles, c.triangles);
        assert_ne!(bits(&a), bits(&c), "{}: seed ignored", shape.name());
        // Jitter 0 ignores the seed entirely.
        assert_eq!(
            generate(shape, &params(16, 0.0, 1)),
            generate(shape, &params(16, 0.0, 2))
        );
    }
}

#[test]
fn cylinder_has_n_segments_and_square_quads() {
    for n in [3u32, 8, 32, 100] {
        let m = generate(Shape::Cylinder, &params(n, 0.0, 0));
        let top = m.positions.iter().filter(|p| p.z == 2.6).count();
        assert_eq!(top, n as usize);
        let rings = m
            .positions
            .iter()
            .map(|p| p.z.to_bits())
            .collect::<HashSet<_>>()
            .len()
            - 1;
        let chord = 2.0 * (std::f64::consts::PI / f64::from(n)).sin();
        let aspect = (5.2 / rings as f64) / chord;
        if n >= 8 {
            assert!((0.9..1.12).contains(&aspect), "n = {n}: aspect {aspect}");
        }
        assert_eq!(boundary_edges(&m).len(), 2 * n as usize);
    }
}

#[test]
fn strip_is_long_thin_rotated_and_jagged() {
    let m = generate(Shape::Strip, &ShapeParams::default());
    let a = 18.4f64.to_radians();
    let (u, v) = (
        DVec3::new(a.cos(), a.sin(), 0.0),
        DVec3::new(-a.sin(), a.cos(), 0.0),
    );
    let along: Vec<f64> = m.positions.iter().map(|p| p.dot(u)).collect();
    let across: Vec<f64> = m.positions.iter().map(|p| p.dot(v)).collect();
    let span = |xs: &[f64]| {
        xs.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - xs.iter().copied().fold(f64::INFINITY, f64::min)
    };
    assert!((span(&along) - 10.0).abs() < 1e-12);
    assert!((span(&across) - 0.1).abs() < 1e-12);
    // Not axis aligned: the x extent is far from the length.
    let (lo, hi) = m.bounds().unwrap();
    assert!((hi.x - lo.x - 10.0 * a.cos()).abs() < 0.1);
    // Long edges alternate between the nominal edge and 0.002 inside it.
    let mut depths: Vec<f64> = across
        .iter()
        .filter(|y| y.abs() > 0.04)
        .map(|y| 0.05 - y.abs())
        .collect();
    depths.sort_by(f64::total_cmp);
    let deep = depths
        .iter()
        .filter(|d| (**d - 0.002).abs() < 1e-12)
        .count();
    let flush = depths.iter().filter(|d| d.abs() < 1e-12).count();
    assert_eq!(deep + flush, depths.len());
    assert!(deep.abs_diff(flush) <= 2 && deep > 100);
}

#[test]
#[ignore = "timing: run with `cargo test --release -- --ignored`"]
fn sphere_200k_is_fast() {
    let start = std::time::Instant::now();
    let m = generate(Shape::Sphere, &params(100, 0.0, 0));
    let elapsed = start.elapsed();
    assert_eq!(m.facet_count(), 200_000);
    assert!(elapsed.as_secs_f64() < 0.2, "{elapsed:?}");
}
