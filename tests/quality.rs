//! The quality measures of `rectmesh::meshing::quality` on known answers.

use std::collections::BTreeMap;

use glam::DVec3;
use rectmesh::components::FacetGeometry;
use rectmesh::meshing::quality::{
    OutputQuality, QualityParams, interior_angles_deg, nearest_polygons, nearest_polygons_near,
    output_quality,
};
use rectmesh::rng::Rng;
use rectmesh::topology::Topology;
use rectmesh::{PolyMesh, TriMesh};

fn poly(points: &[[f64; 3]], polygons: &[&[u32]]) -> PolyMesh {
    PolyMesh {
        positions: points.iter().copied().map(DVec3::from_array).collect(),
        polygons: polygons.iter().map(|p| p.to_vec()).collect(),
    }
}

/// The plane z = `z` over [0, w] × [0, h] as an n×m grid of quads (`quads`) and as the same grid
/// with each quad split in two triangles.
fn grid(w: f64, h: f64, n: usize, m: usize, z: f64) -> (PolyMesh, TriMesh) {
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let positions: Vec<DVec3> = (0..=m)
        .flat_map(|j| {
            (0..=n).map(move |i| DVec3::new(w * i as f64 / n as f64, h * j as f64 / m as f64, z))
        })
        .collect();
    let mut polygons = Vec::new();
    let mut triangles = Vec::new();
    for j in 0..m {
        for i in 0..n {
            let q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            polygons.push(q.to_vec());
            triangles.push([q[0], q[1], q[2]]);
            triangles.push([q[0], q[2], q[3]]);
        }
    }
    (
        PolyMesh {
            positions: positions.clone(),
            polygons,
        },
        TriMesh {
            positions,
            triangles,
        },
    )
}

fn measure(reference: &TriMesh, mesh: &PolyMesh, map: Option<&[u32]>) -> OutputQuality {
    let geometry = FacetGeometry::of_mesh(reference, &Topology::new(reference));
    output_quality(reference, &geometry, mesh, map, &QualityParams::default())
}

fn histogram(pairs: &[(&str, usize)]) -> BTreeMap<String, usize> {
    pairs.iter().map(|&(k, v)| (k.to_string(), v)).collect()
}

fn close(a: f64, b: f64, tolerance: f64) -> bool {
    (a - b).abs() <= tolerance
}

#[test]
fn unit_square_is_one_rectangle_of_aspect_one() {
    let (square, reference) = grid(1.0, 1.0, 1, 1, 0.0);
    let q = measure(&reference, &square, None);
    assert_eq!(q.polygons, 1);
    assert_eq!(q.vertices, 4);
    assert_eq!(q.degree_histogram, histogram(&[("4", 1)]));
    assert_eq!(q.near_rectangles, 1.0);
    assert_eq!(q.t_junctions, 0);
    assert!(close(q.aspect_ratio.median, 1.0, 1e-12), "{q:?}");
    assert!(close(q.aspect_ratio.max, 1.0, 1e-12), "{q:?}");
    for a in interior_angles_deg(&square, 0) {
        assert!(close(a, 90.0, 1e-12), "{a}");
    }
}

#[test]
fn two_by_one_rectangle_has_aspect_two() {
    let (rectangle, reference) = grid(2.0, 1.0, 1, 1, 0.0);
    let q = measure(&reference, &rectangle, None);
    assert!(close(q.aspect_ratio.median, 2.0, 1e-12), "{q:?}");
    assert!(close(q.aspect_ratio.p90, 2.0, 1e-12), "{q:?}");
    assert!(close(q.aspect_ratio.max, 2.0, 1e-12), "{q:?}");
    assert_eq!(q.near_rectangles, 1.0);
}

#[test]
fn rotated_tilted_rectangle_keeps_its_aspect() {
    // A 3×1 rectangle turned 30° in its plane, which is tilted: the bounding rectangle must follow
    // the polygon, not the coordinate axes.
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let (u, v) = (
        DVec3::new(c, s, 0.0),
        DVec3::new(-s * 0.6, c * 0.6, 0.8).normalize(),
    );
    let v = (v - u * u.dot(v)).normalize();
    let corners = [(0.0, 0.0), (3.0, 0.0), (3.0, 1.0), (0.0, 1.0)]
        .map(|(a, b)| (u * a + v * b + DVec3::new(5.0, -2.0, 1.0)).to_array());
    let mesh = poly(&corners, &[&[0, 1, 2, 3]]);
    let (_, reference) = grid(1.0, 1.0, 1, 1, 0.0);
    let q = measure(&reference, &mesh, None);
    assert!(close(q.aspect_ratio.max, 3.0, 1e-9), "{q:?}");
    assert_eq!(q.near_rectangles, 1.0);
}

/// Points of the T-junction cases: the bottom rectangle [0,2]×[-1,0] has (1, 0) on its top side.
const T_POINTS: [[f64; 3]; 9] = [
    [0.0, 0.0, 0.0],  // 0
    [1.0, 0.0, 0.0],  // 1: the T-junction
    [2.0, 0.0, 0.0],  // 2
    [2.0, 1.0, 0.0],  // 3
    [1.0, 1.0, 0.0],  // 4
    [0.0, 1.0, 0.0],  // 5
    [0.0, -1.0, 0.0], // 6
    [2.0, -1.0, 0.0], // 7
    [1.0, -1.0, 0.0], // 8
];

#[test]
fn pentagon_with_a_flat_vertex_and_a_quad_make_a_t_junction() {
    // The pentagon [0,2]×[-1,0] walks its top side through vertex 1 (180°); the quad [1,2]×[0,1]
    // stands on that side with a corner at vertex 1.
    let mesh = poly(&T_POINTS, &[&[6, 7, 2, 1, 0], &[1, 2, 3, 4]]);
    let angles = interior_angles_deg(&mesh, 0);
    assert!(close(angles[3], 180.0, 1e-12), "{angles:?}");
    let (_, reference) = grid(2.0, 1.0, 2, 1, 0.0);
    let q = measure(&reference, &mesh, None);
    assert_eq!(q.polygons, 2);
    assert_eq!(q.vertices, 7);
    assert_eq!(q.t_junctions, 1);
    assert_eq!(q.degree_histogram, histogram(&[("4", 2)]));
    assert_eq!(q.near_rectangles, 1.0);
    assert!(close(q.aspect_ratio.max, 2.0, 1e-12), "{q:?}");
    assert!(close(q.aspect_ratio.median, 1.0, 1e-12), "{q:?}");
}

#[test]
fn t_junction_inside_a_tiled_rectangle() {
    // [0,2]×[-1,1]: two unit quads on top of the bottom pentagon.
    let mesh = poly(&T_POINTS, &[&[0, 1, 4, 5], &[1, 2, 3, 4], &[6, 7, 2, 1, 0]]);
    let (_, reference) = grid(2.0, 1.0, 2, 1, 0.0);
    let q = measure(&reference, &mesh, None);
    assert_eq!(q.t_junctions, 1);
    assert_eq!(q.degree_histogram, histogram(&[("4", 3)]));
    assert_eq!(q.near_rectangles, 1.0);

    // Splitting the bottom too makes vertex 1 a corner everywhere: no T-junction.
    let conforming = poly(
        &T_POINTS,
        &[&[0, 1, 4, 5], &[1, 2, 3, 4], &[6, 8, 1, 0], &[8, 7, 2, 1]],
    );
    let q = measure(&reference, &conforming, None);
    assert_eq!(q.t_junctions, 0);
    assert_eq!(q.degree_histogram, histogram(&[("4", 4)]));
}

#[test]
fn flat_vertices_alone_are_no_t_junction() {
    // The rectangle [0,2]×[-1,0] split at x = 1 into two pentagons that both walk through vertex
    // 9 = (1, -0.5) of their shared side: it is flat in both.
    let mut points = T_POINTS.to_vec();
    points.push([1.0, -0.5, 0.0]); // 9
    let both_flat = poly(&points, &[&[6, 8, 9, 1, 0], &[8, 7, 2, 1, 9]]);
    let (_, reference) = grid(2.0, 1.0, 2, 1, 0.0);
    let q = measure(&reference, &both_flat, None);
    assert_eq!(q.t_junctions, 0);
    assert_eq!(q.degree_histogram, histogram(&[("4", 2)]));
    // A hanging vertex flat in its only polygon is no T-junction either.
    let hanging = poly(&points, &[&[6, 8, 9, 1, 0], &[8, 7, 2, 1]]);
    let q = measure(&reference, &hanging, None);
    assert_eq!(q.t_junctions, 0);
}

#[test]
fn l_shaped_hexagon_has_a_reflex_corner() {
    let points = [
        [0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [2.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [1.0, 2.0, 0.0],
        [0.0, 2.0, 0.0],
    ];
    let mesh = poly(&points, &[&[0, 1, 2, 3, 4, 5]]);
    let angles = interior_angles_deg(&mesh, 0);
    let expected = [90.0, 90.0, 90.0, 270.0, 90.0, 90.0];
    for (a, e) in angles.iter().zip(expected) {
        assert!(close(*a, e, 1e-12), "{angles:?}");
    }
    assert!(close(angles.iter().sum::<f64>(), 4.0 * 180.0, 1e-9));
    let (_, reference) = grid(2.0, 2.0, 2, 2, 0.0);
    let q = measure(&reference, &mesh, None);
    assert_eq!(q.degree_histogram, histogram(&[("6", 1)]));
    assert_eq!(q.near_rectangles, 0.0);
    // The L's bounding rectangle is the 2×2 square.
    assert!(close(q.aspect_ratio.max, 1.0, 1e-12), "{q:?}");

    // The same loop clockwise about +z: its Newell normal flips, so the angles are the same.
    let reversed = poly(&points, &[&[5, 4, 3, 2, 1, 0]]);
    let angles = interior_angles_deg(&reversed, 0);
    assert!(close(angles[2], 270.0, 1e-12), "{angles:?}");
}

#[test]
fn flat_tolerance_decides_corners() {
    // A regular 12-gon has interior angles of 150°: corners at 20° tolerance, flat at 30.5°.
    let points: Vec<[f64; 3]> = (0..12)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 12.0;
            [t.cos(), t.sin(), 0.0]
        })
        .collect();
    let ids: Vec<u32> = (0..12).collect();
    let mesh = poly(&points, &[&ids]);
    let (_, reference) = grid(1.0, 1.0, 1, 1, 0.0);
    let geometry = FacetGeometry::of_mesh(&reference, &Topology::new(&reference));
    let mut params = QualityParams::default();
    let q = output_quality(&reference, &geometry, &mesh, None, &params);
    assert_eq!(q.degree_histogram, histogram(&[("12", 1)]));
    params.flat_tolerance_deg = 30.5;
    let q = output_quality(&reference, &geometry, &mesh, None, &params);
    assert_eq!(q.degree_histogram, histogram(&[("0", 1)]));
}

#[test]
fn same_plane_as_quads_has_zero_deviation() {
    let (quads, reference) = grid(3.0, 2.0, 6, 4, 0.5);
    let geometry = FacetGeometry::of_mesh(&reference, &Topology::new(&reference));
    // Facets 2k and 2k+1 come from quad k.
    let map: Vec<u32> = (0..reference.facet_count() as u32).map(|f| f / 2).collect();
    let q = output_quality(
        &reference,
        &geometry,
        &quads,
        Some(&map),
        &QualityParams::default(),
    );
    assert_eq!(q.polygons, 24);
    assert_eq!(q.vertices, 35);
    assert_eq!(q.degree_histogram, histogram(&[("4", 24)]));
    assert_eq!(q.near_rectangles, 1.0);
    assert_eq!(q.t_junctions, 0);
    let d = q.normal_deviation_deg;
    assert_eq!((d.mean, d.p50, d.p95, d.max), (0.0, 0.0, 0.0, 0.0));
    assert_eq!(q.area_fraction_within_epsilon, 1.0);
    assert_eq!(q.region_normal_deviation_deg, Some(d));
    assert_eq!(q.region_area_fraction_within_epsilon, Some(1.0));
    let nearest = nearest_polygons(
        &geometry.iter().map(|g| g.centroid).collect::<Vec<_>>(),
        &quads,
    );
    assert_eq!(nearest, map);
}

#[test]
fn tilted_polygon_deviates_by_its_tilt() {
    for tilt_deg in [5.0f64, 20.0, 37.5, 80.0] {
        let t = tilt_deg.to_radians();
        // The unit square rotated by `tilt` about the x axis, floating above the reference.
        let points = [
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, t.cos(), 1.0 + t.sin()],
            [0.0, t.cos(), 1.0 + t.sin()],
        ];
        let tilted = poly(&points, &[&[0, 1, 2, 3]]);
        let (_, reference) = grid(1.0, 1.0, 4, 4, 0.0);
        let q = measure(&reference, &tilted, None);
        let d = q.normal_deviation_deg;
        for value in [d.mean, d.p50, d.p95, d.max] {
            assert!(close(value, tilt_deg, 1e-9), "tilt {tilt_deg}: {d:?}");
        }
        let within = if tilt_deg <= 15.0 { 1.0 } else { 0.0 };
        assert_eq!(q.area_fraction_within_epsilon, within, "tilt {tilt_deg}");
        assert!(q.region_normal_deviation_deg.is_none());
        // The serialised report leaves the region keys out.
        let json = serde_json::to_value(&q).unwrap();
        assert!(json.get("region_normal_deviation_deg").is_none(), "{json}");
        assert!(json.get("normal_deviation_deg").is_some(), "{json}");
    }
}

#[test]
fn deviation_is_area_weighted_over_facets() {
    // Reference: two facets of areas 1 and 3 far apart; above the small one a flat quad, above the
    // big one a quad tilted by 40°. Mean = (0·1 + 40·3) / 4 = 30; p50 = 40; within 15° = 1/4.
    let reference = TriMesh {
        positions: [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 2.0, 0.0],
            [10.0, 0.0, 0.0],
            [13.0, 0.0, 0.0],
            [10.0, 2.0, 0.0],
        ]
        .map(DVec3::from_array)
        .to_vec(),
        triangles: vec![[0, 1, 2], [3, 4, 5]],
    };
    let t = 40f64.to_radians();
    let mesh = poly(
        &[
            [-1.0, -1.0, 0.1],
            [2.0, -1.0, 0.1],
            [2.0, 2.0, 0.1],
            [-1.0, 2.0, 0.1],
            [9.0, -1.0, 0.1],
            [14.0, -1.0, 0.1],
            [14.0, -1.0 + 3.0 * t.cos(), 0.1 + 3.0 * t.sin()],
            [9.0, -1.0 + 3.0 * t.cos(), 0.1 + 3.0 * t.sin()],
        ],
        &[&[0, 1, 2, 3], &[4, 5, 6, 7]],
    );
    // Region map crossed on purpose: each facet measured against the other's polygon.
    let q = measure(&reference, &mesh, Some(&[1, 0]));
    let d = q.normal_deviation_deg;
    assert!(close(d.mean, 30.0, 1e-9), "{d:?}");
    assert!(close(d.p50, 40.0, 1e-9), "{d:?}");
    assert!(close(d.max, 40.0, 1e-9), "{d:?}");
    assert!(close(q.area_fraction_within_epsilon, 0.25, 1e-12), "{q:?}");
    let r = q.region_normal_deviation_deg.unwrap();
    assert!(close(r.mean, 10.0, 1e-9), "{r:?}");
    assert!(close(r.p50, 0.0, 1e-9), "{r:?}");
    assert!(close(
        q.region_area_fraction_within_epsilon.unwrap(),
        0.75,
        1e-12
    ));
    // An unassigned facet (u32::MAX) is left out of the region measures.
    let q = measure(&reference, &mesh, Some(&[0, u32::MAX]));
    let r = q.region_normal_deviation_deg.unwrap();
    assert_eq!((r.mean, r.max), (0.0, 0.0));
    assert_eq!(q.region_area_fraction_within_epsilon, Some(1.0));
}

#[test]
fn empty_inputs_give_zeros() {
    let empty_poly = PolyMesh::default();
    let empty_ref = TriMesh::default();
    let q = output_quality(
        &empty_ref,
        &[],
        &empty_poly,
        None,
        &QualityParams::default(),
    );
    assert_eq!(q.polygons, 0);
    assert_eq!(q.vertices, 0);
    assert!(q.degree_histogram.is_empty());
    assert_eq!(q.near_rectangles, 0.0);
    assert_eq!(q.aspect_ratio.max, 0.0);
    assert_eq!(q.normal_deviation_deg.mean, 0.0);
    assert_eq!(q.area_fraction_within_epsilon, 0.0);

    // A reference but no polygons: nothing to measure against.
    let (_, reference) = grid(1.0, 1.0, 2, 2, 0.0);
    let q = measure(&reference, &empty_poly, Some(&[u32::MAX; 8]));
    assert_eq!(q.normal_deviation_deg.max, 0.0);
    assert_eq!(q.region_area_fraction_within_epsilon, Some(0.0));
    assert_eq!(
        nearest_polygons(&[DVec3::ZERO, DVec3::ONE], &empty_poly),
        vec![u32::MAX; 2]
    );
    assert!(nearest_polygons(&[], &grid(1.0, 1.0, 1, 1, 0.0).0).is_empty());

    // Degenerate polygons (collinear points) have no bounding rectangle and no NaN.
    let line = poly(
        &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
        &[&[0, 1, 2]],
    );
    let q = measure(&reference, &line, None);
    assert_eq!(q.aspect_ratio.max, 0.0);
    assert!(serde_json::to_string(&q).unwrap().find("null").is_none());
    let d = q.normal_deviation_deg;
    assert!(d.mean.is_finite() && d.max.is_finite(), "{d:?}");
}

/// Squared distance from q to triangle abc, computed independently of the library: the projection
/// onto the plane when it falls inside (same-side tests), else the nearest of the three edges.
fn brute_distance2(q: DVec3, [a, b, c]: [DVec3; 3]) -> f64 {
    let segment = |p: DVec3, r: DVec3| {
        let d = r - p;
        let t = if d.length_squared() == 0.0 {
            0.0
        } else {
            ((q - p).dot(d) / d.length_squared()).clamp(0.0, 1.0)
        };
        q.distance_squared(p + d * t)
    };
    let edges = segment(a, b).min(segment(b, c)).min(segment(c, a));
    let n = (b - a).cross(c - a);
    if n.length_squared() == 0.0 {
        return edges;
    }
    let n = n.normalize();
    let h = (q - a).dot(n);
    let p = q - n * h;
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|&(s, e)| (e - s).cross(p - s).dot(n) >= 0.0);
    if inside { edges.min(h * h) } else { edges }
}

#[test]
fn nearest_polygons_matches_brute_force() {
    let mut rng = Rng::new(2024);
    for case in 0..4 {
        // A bumpy grid of (non-planar) quads plus loose random polygons of 3 to 7 vertices.
        let (mut mesh, _) = grid(4.0, 3.0, 8, 6, 0.0);
        for p in &mut mesh.positions {
            p.z = rng.range_f64(-0.3, 0.3);
        }
        for _ in 0..30 {
            let center = DVec3::new(
                rng.range_f64(-1.0, 5.0),
                rng.range_f64(-1.0, 4.0),
                rng.range_f64(-1.0, 1.0),
            );
            let k = 3 + rng.below(5) as usize;
            let first = mesh.positions.len() as u32;
            for _ in 0..k {
                let offset = DVec3::new(
                    rng.range_f64(-0.4, 0.4),
                    rng.range_f64(-0.4, 0.4),
                    rng.range_f64(-0.4, 0.4),
                );
                mesh.positions.push(center + offset);
            }
            mesh.polygons.push((first..first + k as u32).collect());
        }
        let points: Vec<DVec3> = (0..2000)
            .map(|_| {
                DVec3::new(
                    rng.range_f64(-2.0, 6.0),
                    rng.range_f64(-2.0, 5.0),
                    rng.range_f64(-1.5, 1.5) * if case == 0 { 10.0 } else { 1.0 },
                )
            })
            .collect();
        let got = nearest_polygons(&points, &mesh);
        let distance2 = |q: DVec3, p: usize| {
            let polygon = &mesh.polygons[p];
            let at = |i: usize| mesh.positions[polygon[i] as usize];
            (1..polygon.len() - 1)
                .map(|j| brute_distance2(q, [at(0), at(j), at(j + 1)]))
                .fold(f64::INFINITY, f64::min)
        };
        let mut differing = 0;
        for (i, &q) in points.iter().enumerate() {
            let (best, best_d2) = (0..mesh.polygons.len())
                .map(|p| (p, distance2(q, p)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            let mine = got[i] as usize;
            assert!(mine < mesh.polygons.len(), "case {case}, point {i}");
            let mine_d2 = distance2(q, mine);
            // Equal distances (a shared edge or vertex) may round differently in the two
            // computations; anything else must be the same polygon.
            assert!(
                (mine_d2.sqrt() - best_d2.sqrt()).abs() <= 1e-12,
                "case {case}, point {i} {q}: polygon {mine} at {} but {best} at {}",
                mine_d2.sqrt(),
                best_d2.sqrt()
            );
            differing += usize::from(mine != best);
        }
        assert!(
            differing < 50,
            "case {case}: {differing} ties resolved differently"
        );
        // Guesses only speed the search up: right, wrong, out-of-range or none, same answers.
        let hints: Vec<u32> = (0..points.len())
            .map(|i| match i % 3 {
                0 => got[i],
                1 => rng.below(mesh.polygons.len() as u64) as u32,
                _ => u32::MAX,
            })
            .collect();
        assert_eq!(
            nearest_polygons_near(&points, &mesh, Some(&hints)),
            got,
            "case {case}"
        );
    }
}

#[test]
fn nearest_polygon_ties_go_to_the_smaller_id() {
    // Two unit quads sharing the edge x = 1; points straight above the shared edge are equidistant.
    let points = [
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [2.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    // The right quad first, so the smaller id is the right one.
    let mesh = poly(&points, &[&[0, 1, 2, 3], &[4, 0, 3, 5]]);
    let queries = [
        DVec3::new(1.0, 0.5, 2.0),
        DVec3::new(1.0, 0.25, 0.0),
        DVec3::new(1.0, 0.5, -3.0),
        DVec3::new(0.9, 0.5, 1.0),
        DVec3::new(1.1, 0.5, 1.0),
    ];
    assert_eq!(nearest_polygons(&queries, &mesh), vec![0, 0, 0, 1, 0]);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let (mut quads, _) = grid(4.0, 3.0, 16, 12, 0.0);
    let mut rng = Rng::new(5);
    for p in &mut quads.positions {
        p.z = rng.range_f64(-0.2, 0.2);
    }
    let (_, mut reference) = grid(4.0, 3.0, 40, 30, 0.0);
    for p in &mut reference.positions {
        p.z = rng.range_f64(-0.2, 0.2);
    }
    let geometry = FacetGeometry::of_mesh(&reference, &Topology::new(&reference));
    let map: Vec<u32> = (0..reference.facet_count() as u32)
        .map(|f| f % quads.polygons.len() as u32)
        .collect();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                output_quality(
                    &reference,
                    &geometry,
                    &quads,
                    Some(&map),
                    &QualityParams::default(),
                )
            })
    };
    let one = run(1);
    assert!(one.normal_deviation_deg.max > 0.0, "{one:?}");
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&run(3)).unwrap()
    );
}

#[test]
fn near_rectangle_area_weighs_polygons_by_area() {
    // A 3×1 rectangle and a right triangle with legs 1 and 1 beside it: one near-rectangle of two
    // polygons, holding 3 of the 3.5 units of area.
    let points = [
        [0.0, 0.0, 0.0],
        [3.0, 0.0, 0.0],
        [3.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [4.0, 0.0, 0.0],
    ];
    let mesh = poly(&points, &[&[0, 1, 2, 3], &[1, 4, 2]]);
    let (_, reference) = grid(4.0, 1.0, 4, 1, 0.0);
    let q = measure(&reference, &mesh, None);
    assert_eq!(q.near_rectangles, 0.5);
    assert!(close(q.near_rectangle_area, 3.0 / 3.5, 1e-12), "{q:?}");
    // No polygon with area: 0, not NaN.
    let flat = poly(&[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], &[&[0, 1, 2]]);
    assert_eq!(measure(&reference, &flat, None).near_rectangle_area, 0.0);
}
