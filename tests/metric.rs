//! The anisotropic rectangular metric against geometry with known answers and the real meshes.

mod common;

use glam::{DVec2, DVec3};
use rectmesh::TriMesh;
use rectmesh::metric::{FacetMetric, MetricInput, MetricParams, compute_facet_metric};
use rectmesh::shapes::{Shape, ShapeParams, generate};
use rectmesh::topology::NO_FACET;
use std::collections::HashSet;

type Computed = common::Prepared;

fn compute_on(mesh: TriMesh, epsilon_deg: f64, threads: usize) -> Computed {
    common::Prepared::new(mesh, epsilon_deg, threads)
}

fn shape(shape: Shape, resolution: u32, jitter: f64) -> TriMesh {
    generate(
        shape,
        &ShapeParams {
            resolution,
            jitter,
            seed: 7,
        },
    )
}

/// The box is 2 × 1.5 × 1, centred: the face a facet lies on, as (centre, area, corner points).
fn box_face(normal: DVec3) -> (DVec3, f64, [DVec3; 4]) {
    let half = DVec3::new(1.0, 0.75, 0.5);
    let axis = normal.abs().max_position();
    let sign = normal[axis].signum();
    let mut centre = DVec3::ZERO;
    centre[axis] = sign * half[axis];
    let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
    let area = 4.0 * half[i] * half[j];
    let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(a, b)| {
        let mut p = centre;
        p[i] = a * half[i];
        p[j] = b * half[j];
        p
    });
    (centre, area, corners)
}

#[test]
fn box_rectangles_are_whole_faces() {
    for (resolution, jitter) in [(2, 0.0), (7, 0.0), (16, 0.0), (5, 0.3), (12, 0.4)] {
        let c = compute_on(shape(Shape::Box, resolution, jitter), 15.0, 1);
        assert_eq!(
            c.stats.floods, 6,
            "one flood per planar face (resolution {resolution})"
        );
        for (f, m) in c.metrics.iter().enumerate() {
            let (centre, area, corners) = box_face(c.geometry[f].normal);
            assert!(
                (m.area() - area).abs() <= 0.01 * area,
                "facet {f}: rectangle area {} vs face area {area}",
                m.area()
            );
            assert!(
                m.center.distance(centre) < 1e-9,
                "facet {f}: Γ {} vs {centre}",
                m.center
            );
            let got: HashSet<[u64; 3]> = m
                .corners
                .iter()
                .map(|&v| {
                    c.mesh.positions[v as usize]
                        .to_array()
                        .map(|x| (x + 0.0).to_bits())
                })
                .collect();
            let want: HashSet<[u64; 3]> = corners
                .iter()
                .map(|p| p.to_array().map(|x| (x + 0.0).to_bits()))
                .collect();
            assert_eq!(
                got, want,
                "facet {f}: corner vertices are the face's corners"
            );
            assert!(m.u.length() >= m.v.length());
            assert!(m.u.cross(m.v).dot(m.normal) > 0.0, "u × v along n̄");
        }
    }
}

/// On a regular capped cylinder of radius r and height H whose quads have angular pitch p, the
/// tolerance region of a side facet is the band of quads whose centre normals lie within ε: its edges
/// are rulings at angle θ = K·p + p/2 with K = ⌊ε/p⌋, and the rectangle is the whole band,
/// H × 2r·sin θ, aligned with the axis.
#[test]
fn capped_cylinder_rectangles_span_the_height() {
    let (r, h) = (1.0, 5.2);
    // Resolutions with frac(ε/p) ≥ ½, so that θ ∈ [ε − p/2, ε], the interval the bounds assume.
    for (epsilon, n) in [(15.0f64, 40u32), (30.0, 130)] {
        let c = compute_on(shape(Shape::CappedCylinder, n, 0.0), epsilon, 2);
        let p = 360.0 / n as f64;
        let theta = ((epsilon / p).floor() * p + p / 2.0).to_radians();
        let eps = epsilon.to_radians();
        let (lo, hi) = (
            h / (2.0 * r * eps.sin()),
            h / (2.0 * r * (eps - p.to_radians() / 2.0).sin()),
        );
        let mut side = 0;
        for (f, m) in c.metrics.iter().enumerate() {
            if c.geometry[f].normal.z.abs() > 1e-6 {
                continue;
            }
            side += 1;
            assert!(
                m.u.normalize().z.abs() > 1.0 - 1e-9,
                "facet {f}: u is along the axis: {}",
                m.u
            );
            assert!(
                (2.0 * m.u.length() - h).abs() < 1e-6 * h,
                "facet {f}: spans the height"
            );
            let aspect = m.aspect_ratio();
            let predicted = h / (2.0 * r * theta.sin());
            assert!(
                (aspect - predicted).abs() < 1e-3 * predicted,
                "facet {f}: aspect {aspect} vs {predicted}"
            );
            assert!(
                aspect >= lo * (1.0 - 1e-6) && aspect <= hi * (1.0 + 1e-6),
                "facet {f}: {aspect} not in [{lo}, {hi}]"
            );
            if p <= epsilon / 10.0 {
                assert!(
                    (aspect - lo).abs() <= 0.1 * lo,
                    "facet {f}: within 10% of H/(2r sin ε)"
                );
            }
        }
        assert!(side > 0);
    }
}

#[test]
fn sphere_rectangles_are_nearly_square() {
    let c = compute_on(shape(Shape::Sphere, 24, 0.0), 15.0, 2);
    let mut aspects: Vec<f64> = c.metrics.iter().map(FacetMetric::aspect_ratio).collect();
    aspects.sort_by(f64::total_cmp);
    let median = aspects[aspects.len() / 2];
    assert!(median < 1.3, "median aspect on a sphere {median}");
}

/// Points of the rectangle of `m` (corners, edge midpoints, centre, pulled in by a hair).
fn rectangle_samples(m: &FacetMetric) -> Vec<DVec3> {
    let mut out = Vec::new();
    for a in [-1.0, 0.0, 1.0] {
        for b in [-1.0, 0.0, 1.0] {
            out.push(m.center + m.u * (a * (1.0 - 1e-7)) + m.v * (b * (1.0 - 1e-7)));
        }
    }
    out
}

#[test]
fn plane_with_hole_rectangles_avoid_the_hole() {
    let c = compute_on(shape(Shape::PlaneWithHole, 32, 0.0), 15.0, 2);
    for (f, m) in c.metrics.iter().enumerate() {
        assert!(
            m.linf(c.geometry[f].centroid) <= 1.0 + 1e-9,
            "facet {f} contains c(f)"
        );
        // The hole is the disc of radius 0.3 (its polygonal boundary is inscribed in it, so test a
        // slightly smaller disc); sample the rectangle densely.
        for i in 0..=20 {
            for j in 0..=20 {
                let (a, b) = (i as f64 / 10.0 - 1.0, j as f64 / 10.0 - 1.0);
                let p = m.center + m.u * a * (1.0 - 1e-7) + m.v * b * (1.0 - 1e-7);
                assert!(
                    DVec2::new(p.x, p.y).length() > 0.29,
                    "facet {f}: rectangle enters the hole at {p}"
                );
                assert!(
                    p.x.abs() <= 1.0 + 1e-9 && p.y.abs() <= 1.0 + 1e-9,
                    "facet {f}: inside the plane"
                );
            }
        }
    }
}

#[test]
fn ruled_strip_finds_the_long_thin_rectangle() {
    let c = compute_on(shape(Shape::Strip, 32, 0.0), 15.0, 2);
    // The strip is 10 × 0.1 with zig-zag long edges 2% of the width deep: the best rectangle lies
    // between the teeth.
    let best = 10.0 * 0.1 * (1.0 - 2.0 * 0.02);
    let mut worst = f64::INFINITY;
    for m in &c.metrics {
        worst = worst.min(m.area() / best);
        assert!(m.aspect_ratio() > 50.0, "aspect {}", m.aspect_ratio());
    }
    assert!(worst >= 0.9, "worst rectangle reaches {worst} of the best");
}

#[test]
fn shared_and_from_scratch_metrics_are_bit_identical() {
    for mesh in [
        shape(Shape::Box, 9, 0.2),
        shape(Shape::CappedCylinder, 24, 0.0),
        shape(Shape::CadPart, 16, 0.0),
        shape(Shape::Torus, 24, 0.3),
    ] {
        let one = compute_on(mesh.clone(), 15.0, 1);
        let two = compute_on(mesh, 15.0, 2);
        assert_eq!(
            one.metrics, two.metrics,
            "1 and 2 threads agree bit for bit"
        );
        assert!(one.stats.shared_facets > 0 || one.stats.floods == one.metrics.len());
        let input = MetricInput::new(
            &one.mesh.positions,
            &one.mesh.triangles,
            &one.geometry,
            &one.topology,
        );
        let params = MetricParams::default();
        for f in (0..one.metrics.len()).step_by(7) {
            let alone = compute_facet_metric(&input, &params, f as u32);
            assert_eq!(
                alone, one.metrics[f],
                "facet {f}: the shared result equals the per-facet one"
            );
        }
    }
}

/// B(f) by an independent breadth-first search.
fn tolerance_region(c: &Computed, f: usize, cos_eps: f64) -> Vec<usize> {
    let nf = c.geometry[f].normal;
    let mut seen = HashSet::from([f]);
    let mut queue = vec![f];
    let mut i = 0;
    while i < queue.len() {
        let h = queue[i];
        i += 1;
        for &k in &c.topology.neighbors[h] {
            if k != NO_FACET
                && !seen.contains(&(k as usize))
                && c.geometry[k as usize].normal.dot(nf) >= cos_eps
            {
                seen.insert(k as usize);
                queue.push(k as usize);
            }
        }
    }
    queue
}

/// The metric corner vertices of facet `f` by their definition: C(f) is the component of f in
/// {h ∈ B(f) : d∞(c(h), Γ) ≤ 1} (`region` is B(f)), and for each corner point Γ ± u ± v the
/// corner vertex is the vertex of C(f)'s facets smallest in (d∞ to the corner, squared distance,
/// id), over every such vertex.
fn brute_force_corners(c: &Computed, f: usize, region: &[usize]) -> [u32; 4] {
    let m = &c.metrics[f];
    let in_region: HashSet<usize> = region.iter().copied().collect();
    let mut covering = vec![f];
    let mut seen = HashSet::from([f]);
    let mut i = 0;
    while i < covering.len() {
        let h = covering[i];
        i += 1;
        for &k in &c.topology.neighbors[h] {
            let k = k as usize;
            if k != NO_FACET as usize
                && in_region.contains(&k)
                && !seen.contains(&k)
                && m.linf(c.geometry[k].centroid) <= 1.0
            {
                seen.insert(k);
                covering.push(k);
            }
        }
    }
    let vertices: HashSet<u32> = covering.iter().flat_map(|&h| c.mesh.triangles[h]).collect();
    m.corner_points().map(|t| {
        vertices
            .iter()
            .map(|&w| {
                let p = c.mesh.positions[w as usize];
                (m.linf_between(t, p), t.distance_squared(p), w)
            })
            .min_by(|a, b| a.partial_cmp(b).expect("finite"))
            .expect("C(f) holds f")
            .2
    })
}

/// Whether `p` projects (along n̄) into one of the region's projected triangles.
fn projects_into(c: &Computed, region: &[usize], m: &FacetMetric, p: DVec3) -> bool {
    let (e1, e2) = (m.u.normalize(), m.v.normalize());
    let to2 = |x: DVec3| DVec2::new((x - m.center).dot(e1), (x - m.center).dot(e2));
    let q = to2(p);
    region.iter().any(|&h| {
        let [a, b, cc] = c.mesh.facet_points(h).map(to2);
        let d1 = (b - a).perp_dot(q - a);
        let d2 = (cc - b).perp_dot(q - b);
        let d3 = (a - cc).perp_dot(q - cc);
        let tol = 1e-9 * (b - a).length().max((cc - a).length()).powi(2);
        (d1 >= -tol && d2 >= -tol && d3 >= -tol) || (d1 <= tol && d2 <= tol && d3 <= tol)
    })
}

/// Every facet's rectangle contains its centroid and lies in the projection of its tolerance
/// region. On the 180K-facet mesh (amo) the metric of a deterministic sample of 1,500 facets is
/// computed (each from its own flood, which `shared_and_from_scratch_metrics_are_bit_identical`
/// shows equals the whole-mesh computation), so the test stays within seconds in a debug build;
/// `rectmesh-bench` computes amo whole.
#[test]
fn every_shared_mesh_has_valid_rectangles() {
    let paths = common::all_mesh_paths();
    for path in paths {
        let loaded = rectmesh::io::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let n = loaded.mesh.facet_count();
        let stride = if n > 50_000 { n / 1500 } else { 1 };
        let c = if stride > 1 {
            common::Prepared::sampled(loaded.mesh, 15.0, 2, stride)
        } else {
            compute_on(loaded.mesh, 15.0, 2)
        };
        let cos_eps = 15f64.to_radians().cos();
        for (f, m) in c.metrics.iter().enumerate().step_by(stride) {
            assert!(
                m.linf(c.geometry[f].centroid) <= 1.0 + 1e-9,
                "{}: facet {f} contains c(f)",
                path.display()
            );
            assert!(m.area() > 0.0 && m.u.is_finite() && m.v.is_finite());
            let region = tolerance_region(&c, f, cos_eps);
            assert_eq!(
                m.corners,
                brute_force_corners(&c, f, &region),
                "{}: facet {f}: corner vertices",
                path.display()
            );
            for p in rectangle_samples(m) {
                assert!(
                    projects_into(&c, &region, m, p),
                    "{}: facet {f}: rectangle point {p} lies outside the projected tolerance region",
                    path.display()
                );
            }
        }
        assert_eq!(c.stats.fallbacks, 0, "{}: no fallbacks", path.display());
    }
}

/// Noise along the normals spoils the tolerance regions of a box; feature-preserving normal
/// smoothing before the metric recovers the faces.
#[test]
fn noisy_box_recovers_its_faces_with_smoothed_normals() {
    use rectmesh::rng::Rng;
    use rectmesh::smoothing::SmoothingParams;
    use rectmesh_systems::{Params, Session, Stage};
    const NOISE: f64 = 0.05;
    const EPSILON: f64 = 5.0;
    let mut mesh = shape(Shape::Box, 16, 0.0);
    // Up to 5% of the edge length along the face normal, on vertices off the creases, against ε = 5°.
    let edge = 2.0 / 16.0;
    let mut rng = Rng::new(11);
    for p in mesh.positions.iter_mut() {
        let on_face: Vec<usize> = (0..3)
            .filter(|&i| (p[i].abs() - [1.0, 0.75, 0.5][i]).abs() < 1e-12)
            .collect();
        if let [axis] = on_face[..] {
            p[axis] += rng.range_f64(-NOISE, NOISE) * edge;
        }
    }
    let recovered = |smoothing: Option<SmoothingParams>| {
        let metric = MetricParams {
            epsilon_deg: EPSILON,
            ..MetricParams::default()
        };
        let params = Params {
            smoothing,
            metric,
            until: Stage::Metric,
            ..Params::default()
        };
        let mut session = Session::new(mesh.clone(), params).unwrap();
        session.run();
        let metrics = session.metrics();
        let whole = metrics
            .iter()
            .enumerate()
            .filter(|&(f, m)| {
                let (_, area, _) = box_face(mesh.facet_vector_area(f).normalize());
                m.area() >= 0.95 * area
            })
            .count();
        whole as f64 / metrics.len() as f64
    };
    let raw = recovered(None);
    let smoothed = recovered(Some(SmoothingParams::default()));
    assert!(
        smoothed >= 0.95,
        "with smoothing {smoothed} of the facets get their whole face"
    );
    assert!(raw < smoothed, "without smoothing {raw}, with {smoothed}");
}

mod linf {
    use glam::DVec3;
    use proptest::prelude::*;
    use rectmesh::metric::FacetMetric;

    fn metric(c: [f64; 3], u: [f64; 3], k: f64) -> FacetMetric {
        let u = DVec3::from(u);
        let n = u.normalize().any_orthonormal_vector();
        let v = n.cross(u).normalize() * (u.length() * k);
        FacetMetric {
            center: DVec3::from(c),
            u,
            v,
            normal: n,
            corners: [0; 4],
        }
    }

    proptest! {
        /// d∞ is max(|s|, |t|) of the metric coordinates: 0 at Γ, 1 at every corner, symmetric,
        /// invariant along n̄, and it obeys the triangle inequality.
        #[test]
        fn linf_is_the_rectangle_norm(
            c in prop::array::uniform3(-10.0f64..10.0),
            u in prop::array::uniform3(0.1f64..5.0),
            k in 0.01f64..1.0,
            p in prop::array::uniform3(-20.0f64..20.0),
            q in prop::array::uniform3(-20.0f64..20.0),
            r in prop::array::uniform3(-20.0f64..20.0),
            lift in -5.0f64..5.0,
        ) {
            let m = metric(c, u, k);
            let (p, q, r) = (DVec3::from(p), DVec3::from(q), DVec3::from(r));
            prop_assert!(m.linf(m.center) == 0.0);
            for corner in m.corner_points() {
                prop_assert!((m.linf(corner) - 1.0).abs() < 1e-9);
            }
            let s = m.local(p);
            prop_assert!((m.linf(p) - s.x.abs().max(s.y.abs())).abs() < 1e-12);
            prop_assert!((m.linf_between(p, q) - m.linf_between(q, p)).abs() < 1e-12);
            prop_assert!((m.linf(p + m.normal * lift) - m.linf(p)).abs() < 1e-9 * (1.0 + m.linf(p)));
            prop_assert!(m.linf_between(p, r) <= m.linf_between(p, q) + m.linf_between(q, r) + 1e-9);
        }
    }
}

/// Where tolerance regions are large (a fine sphere at ε = 30°: about 2,000 facets each), floods are
/// shared through the normal-cell sandwich; every facet's metric still equals the per-facet reference
/// bit for bit, with 1 and 2 threads.
#[test]
fn sandwich_shared_metrics_equal_the_reference() {
    let one = compute_on(shape(Shape::Sphere, 20, 0.2), 30.0, 1);
    let two = compute_on(shape(Shape::Sphere, 20, 0.2), 30.0, 2);
    assert!(
        one.stats.sandwich_facets > 0,
        "the sandwich ran: {:?}",
        one.stats
    );
    assert_eq!(one.metrics, two.metrics);
    let input = one.metric_input();
    let params = MetricParams {
        epsilon_deg: 30.0,
        ..MetricParams::default()
    };
    for f in (0..one.metrics.len()).step_by(53) {
        assert_eq!(
            compute_facet_metric(&input, &params, f as u32),
            one.metrics[f],
            "facet {f}"
        );
    }
}
