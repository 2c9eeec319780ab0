//! Feature-preserving normal smoothing on noisy and clean shapes.

use std::collections::HashMap;

use glam::DVec3;
use rectmesh::mesh::TriMesh;
use rectmesh::rng::{Rng, mix};
use rectmesh::shapes::{Shape, ShapeParams, generate};
use rectmesh::smoothing::{SmoothingParams, smooth_facet_normals};

fn raw_normals(m: &TriMesh) -> Vec<DVec3> {
    (0..m.facet_count())
        .map(|f| m.facet_vector_area(f).normalize_or_zero())
        .collect()
}

fn angle_deg(a: DVec3, b: DVec3) -> f64 {
    a.angle_between(b).to_degrees()
}

/// A box at resolution 16 whose vertices are displaced along their (area-weighted) vertex normal
/// by a uniform amount in ±1 % of the edge length; returns it with the clean box.
fn noisy_box(seed: u64) -> (TriMesh, TriMesh) {
    let clean = generate(
        Shape::Box,
        &ShapeParams {
            resolution: 16,
            ..ShapeParams::default()
        },
    );
    let h = 2.0 / 16.0;
    let mut vn = vec![DVec3::ZERO; clean.vertex_count()];
    for (f, t) in clean.triangles.iter().enumerate() {
        for &v in t {
            vn[v as usize] += clean.facet_vector_area(f);
        }
    }
    let mut noisy = clean.clone();
    for (v, p) in noisy.positions.iter_mut().enumerate() {
        let mut rng = Rng::new(mix(seed, v as u64));
        *p += vn[v].normalize() * rng.range_f64(-0.01 * h, 0.01 * h);
    }
    (clean, noisy)
}

/// Undirected edge → its two facets.
fn edge_pairs(m: &TriMesh) -> Vec<[usize; 2]> {
    let mut e: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (f, t) in m.triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            e.entry((a.min(b), a.max(b))).or_default().push(f);
        }
    }
    e.into_values().map(|fs| [fs[0], fs[1]]).collect()
}

#[test]
fn noisy_box_is_denoised_and_creases_stay_sharp() {
    for seed in [1u64, 2, 3] {
        let (clean, noisy) = noisy_box(seed);
        let truth = raw_normals(&clean);
        let raw = raw_normals(&noisy);
        let smooth = smooth_facet_normals(&noisy, &raw, &SmoothingParams::default());
        assert_eq!(smooth.len(), noisy.facet_count());
        assert!(smooth.iter().all(|n| (n.length() - 1.0).abs() < 1e-12));

        let err: Vec<f64> = (0..truth.len())
            .map(|f| angle_deg(smooth[f], truth[f]))
            .collect();
        let raw_err: Vec<f64> = (0..truth.len())
            .map(|f| angle_deg(raw[f], truth[f]))
            .collect();
        let within = |fs: &[usize], tol: f64| {
            fs.iter().filter(|&&f| err[f] <= tol).count() as f64 / fs.len() as f64
        };
        let all: Vec<usize> = (0..truth.len()).collect();
        assert!(
            within(&all, 2.0) >= 0.95,
            "seed {seed}: {}",
            within(&all, 2.0)
        );
        // Tighter than the raw noise (whose 95th percentile is ≈ 1.1°).
        assert!(
            within(&all, 0.5) >= 0.95,
            "seed {seed}: {}",
            within(&all, 0.5)
        );

        // Facets touching a crease vertex (one incident to facets of two or three box faces).
        let mut faces_at = vec![Vec::<DVec3>::new(); clean.vertex_count()];
        for (f, t) in clean.triangles.iter().enumerate() {
            for &v in t {
                if !faces_at[v as usize].contains(&truth[f]) {
                    faces_at[v as usize].push(truth[f]);
                }
            }
        }
        let near_crease: Vec<usize> = (0..truth.len())
            .filter(|&f| {
                clean.triangles[f]
                    .iter()
                    .any(|&v| faces_at[v as usize].len() > 1)
            })
            .collect();
        assert!(near_crease.len() > 500);
        assert!(within(&near_crease, 5.0) >= 0.90, "seed {seed}");

        // Sharp creases: across every crease edge the smoothed normals still differ by ≈ 90°.
        let mut crease_edges = 0;
        for [f, g] in edge_pairs(&clean) {
            if truth[f].dot(truth[g]).abs() < 0.5 {
                crease_edges += 1;
                let a = angle_deg(smooth[f], smooth[g]);
                assert!((a - 90.0).abs() < 5.0, "crease softened to {a}°");
            }
        }
        assert_eq!(crease_edges, 4 * (16 + 12 + 8));

        // The filter genuinely removes noise, not just preserves it.
        let mean = |e: &[f64]| e.iter().sum::<f64>() / e.len() as f64;
        assert!(
            mean(&err) < 0.5 * mean(&raw_err),
            "{} vs {}",
            mean(&err),
            mean(&raw_err)
        );
    }
}

#[test]
fn clean_sphere_is_nearly_unchanged() {
    let m = generate(
        Shape::Sphere,
        &ShapeParams {
            resolution: 12,
            ..ShapeParams::default()
        },
    );
    let raw = raw_normals(&m);
    let smooth = smooth_facet_normals(&m, &raw, &SmoothingParams::default());
    let worst = raw
        .iter()
        .zip(&smooth)
        .map(|(a, b)| angle_deg(*a, *b))
        .fold(0.0, f64::max);
    assert!(worst < 1.0, "sphere normals moved by {worst}°");
}

#[test]
fn zero_iterations_or_strength_returns_input() {
    let (_, noisy) = noisy_box(9);
    let raw = raw_normals(&noisy);
    for p in [
        SmoothingParams {
            iterations: 0,
            ..SmoothingParams::default()
        },
        SmoothingParams {
            strength: 0.0,
            ..SmoothingParams::default()
        },
    ] {
        assert_eq!(smooth_facet_normals(&noisy, &raw, &p), raw);
    }
    // A positive strength does change the noisy normals.
    assert_ne!(
        smooth_facet_normals(&noisy, &raw, &SmoothingParams::default()),
        raw
    );
}

#[test]
fn more_strength_smooths_more() {
    let (clean, noisy) = noisy_box(4);
    let truth = raw_normals(&clean);
    let raw = raw_normals(&noisy);
    let mean_err = |strength: f64| {
        let p = SmoothingParams {
            strength,
            ..SmoothingParams::default()
        };
        let s = smooth_facet_normals(&noisy, &raw, &p);
        (0..s.len()).map(|f| angle_deg(s[f], truth[f])).sum::<f64>() / s.len() as f64
    };
    assert!(mean_err(1.0) < mean_err(0.3));
}

#[test]
fn result_is_independent_of_thread_count() {
    let (_, noisy) = noisy_box(5);
    let raw = raw_normals(&noisy);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| smooth_facet_normals(&noisy, &raw, &SmoothingParams::default()))
    };
    let bits = |v: Vec<DVec3>| -> Vec<[u64; 3]> {
        v.iter().map(|n| n.to_array().map(f64::to_bits)).collect()
    };
    assert_eq!(bits(run(1)), bits(run(3)));
}

#[test]
fn zero_area_facet_gets_its_neighbours_normal() {
    let mut m = generate(Shape::PlaneWithHole, &ShapeParams::default());
    // Three collinear vertices on the outer edge x = 1 make a zero-area facet.
    let mut on_edge: Vec<u32> = (0..m.vertex_count() as u32)
        .filter(|&v| m.positions[v as usize].x == 1.0)
        .collect();
    on_edge.sort_by(|&a, &b| {
        m.positions[a as usize]
            .y
            .total_cmp(&m.positions[b as usize].y)
    });
    m.triangles.push([on_edge[0], on_edge[1], on_edge[2]]);
    let mut raw = raw_normals(&m);
    assert_eq!(*raw.last().unwrap(), DVec3::ZERO);
    // A wildly wrong normal on one real facet must not leak into the zero-area one either.
    raw[0] = DVec3::X;
    let smooth = smooth_facet_normals(&m, &raw, &SmoothingParams::default());
    let degenerate = *smooth.last().unwrap();
    assert!((degenerate.length() - 1.0).abs() < 1e-12);
    assert!(angle_deg(degenerate, DVec3::Z) < 1e-9, "{degenerate}");
    // The flat sheet stays exactly flat elsewhere, except the outlier facet, which is a feature.
    assert!(
        smooth[1..smooth.len() - 1]
            .iter()
            .all(|n| angle_deg(*n, DVec3::Z) < 1e-3)
    );
}
