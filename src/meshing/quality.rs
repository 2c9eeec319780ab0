//! Quality of a polygon mesh measured against a reference triangle surface (`notes/algorithm.md` §5).
//!
//! [`output_quality`] measures any [`PolyMesh`] — the meshing stage's output or a file read by
//! `rectmesh inspect` — and returns an [`OutputQuality`], the `output` object of the JSON report
//! (`docs/report.md`). Its keys are contracts.
//!
//! # Definitions
//! - **Plane of a polygon.** Polygon P = (p₀, …, p_{k−1}) has the Newell normal
//!   n(P) = Σᵢ pᵢ × pᵢ₊₁ / ‖Σᵢ pᵢ × pᵢ₊₁‖ (zero when the sum vanishes). Every planar measure below
//!   is taken in the plane ⟂ n(P), after projecting the vertices onto it.
//! - **Interior angle** at vertex pᵢ ([`interior_angles_deg`]): with the projected edge vectors
//!   a = Π(pᵢ₋₁ − pᵢ) and b = Π(pᵢ₊₁ − pᵢ), θᵢ = atan2(n·(b × a), b·a), the angle swept
//!   counter-clockwise about n from b to a, taken in (0°, 360°]: θ ≤ 0 becomes θ + 360°. For a
//!   polygon counter-clockwise about its own Newell normal, convex vertices have θ < 180° and
//!   reflex ones θ > 180°; the angles of a simple polygon sum to (k − 2)·180°.
//! - **Flat vertex / corner.** pᵢ is *flat* in P when |θᵢ − 180°| ≤ `flat_tolerance_deg`, a *corner*
//!   otherwise (reflex vertices are corners).
//! - **Fan triangulation** of P: the triangles (p₀, pⱼ, pⱼ₊₁), j = 1 … k − 2. The distance from a point
//!   to P is the smallest Euclidean distance to these triangles.
//! - **Percentiles** of values xᵢ with weights wᵢ (W = Σ wᵢ): sort by x; the p-quantile is the first
//!   x in that order at which the running sum of weights reaches p·W. Unweighted statistics use
//!   wᵢ = 1, so the median of n values is the ⌈n/2⌉-th smallest and p90 the ⌈0.9·n⌉-th. When every
//!   weight is zero, all weights count as 1.
//!
//! Every statistic of an empty set is 0.0, so no result is NaN. Results do not depend on the number
//! of threads: parallel loops compute per-item values and every reduction runs in item order.

use std::collections::BTreeMap;

use glam::{DVec2, DVec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::builder::build_bvh2;
use rayon::prelude::*;
use serde::Serialize;

use crate::components::FacetGeometry;
use crate::mesh::TriMesh;
use crate::polymesh::{PolyMesh, newell_normal, newell_vector};

/// Thresholds of the quality measures, in degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QualityParams {
    /// ε: a reference facet is *within ε* when the angle between its normal and its polygon's Newell
    /// normal is at most this.
    pub epsilon_deg: f64,
    /// A vertex is flat in a polygon when its interior angle is within this of 180°.
    pub flat_tolerance_deg: f64,
    /// A quad is a near-rectangle when each corner's interior angle is within this of 90°.
    pub right_angle_tolerance_deg: f64,
}

impl Default for QualityParams {
    /// ε = 15°, flat and right-angle tolerances 20°.
    fn default() -> Self {
        QualityParams {
            epsilon_deg: 15.0,
            flat_tolerance_deg: 20.0,
            right_angle_tolerance_deg: 20.0,
        }
    }
}

/// Unweighted spread of a per-polygon quantity (percentiles as in the module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    /// The 0.5-quantile.
    pub median: f64,
    /// The 0.9-quantile.
    pub p90: f64,
    /// The largest value.
    pub max: f64,
}

/// Area-weighted distribution of an angle over reference facets, in degrees.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Deviation {
    /// Σ a_f·θ_f / Σ a_f.
    pub mean: f64,
    /// The area-weighted 0.5-quantile.
    pub p50: f64,
    /// The area-weighted 0.95-quantile.
    pub p95: f64,
    /// The largest angle of any measured facet.
    pub max: f64,
}

/// The `output` object of the report: a polygon mesh measured against its reference surface.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OutputQuality {
    /// Number of polygons |P|.
    pub polygons: usize,
    /// Vertices used by at least one polygon.
    pub vertices: usize,
    /// Number of corners (`"3"`, `"4"`, …) ↦ number of polygons with that many corners. Flat
    /// vertices are not counted, so a quad with a T-junction on one side counts as `"4"`.
    pub degree_histogram: BTreeMap<String, usize>,
    /// Fraction of polygons with exactly 4 corners whose corners all have an interior angle within
    /// `right_angle_tolerance_deg` of 90° (flat vertices are ignored). 0 without polygons.
    pub near_rectangles: f64,
    /// The share of the polygons' area (each polygon's area being half the length of its Newell
    /// vector) in those near-rectangles. 0 when the polygons have no area.
    pub near_rectangle_area: f64,
    /// Vertices that are a corner of one incident polygon and a flat vertex of another.
    pub t_junctions: usize,
    /// Long/short side ratio (≥ 1) of each polygon's minimum-area bounding rectangle in its plane.
    pub aspect_ratio: Spread,
    /// Angle between each reference facet's normal and the Newell normal of the polygon nearest to
    /// the facet's centroid, weighted by facet area.
    pub normal_deviation_deg: Deviation,
    /// Area fraction of the reference facets whose `normal_deviation_deg` angle is ≤ ε.
    pub area_fraction_within_epsilon: f64,
    /// As `normal_deviation_deg`, each facet measured against its own region's polygon (only when
    /// the facet-to-polygon map is given).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub region_normal_deviation_deg: Option<Deviation>,
    /// As `area_fraction_within_epsilon`, for the region angles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub region_area_fraction_within_epsilon: Option<f64>,
}

/// Measures `poly` against the reference surface `reference`, whose per-facet normals, centroids and
/// areas are `geometry` (one entry per facet of `reference`, e.g. [`FacetGeometry::of_mesh`]).
///
/// - Combinatorics: `polygons`, `vertices`, `degree_histogram`, `near_rectangles` and `t_junctions`
///   from the interior angles ([`interior_angles_deg`]) and the flat tolerance.
/// - `aspect_ratio`: for each polygon, its vertices are projected onto the plane ⟂ n(P) (relative
///   to p₀, on an orthonormal basis of that plane); the minimum-area rectangle enclosing them has a
///   side collinear with an edge of their convex hull (Freeman & Shapira 1975), so rotating calipers
///   over the hull edges find it in O(h) after an O(k log k) hull. The ratio is
///   max(w, h) / min(w, h). Polygons whose projection spans no area (zero Newell normal, or a hull of
///   fewer than 3 points) have no rectangle and are left out of the spread.
/// - `normal_deviation_deg`: for each facet f, P_f is the polygon nearest to c(f)
///   ([`nearest_polygons`]) and θ_f = ∠(n_f, n(P_f)) = atan2(‖n_f × n(P)‖, n_f·n(P)) in degrees
///   (90° for a polygon with a zero Newell normal); the distribution is weighted by |f|.
///   `area_fraction_within_epsilon` = Σ_{θ_f ≤ ε} |f| / Σ |f|.
/// - With `polygon_of_facet` (facet f ↦ the polygon of its region), the `region_*` measures use
///   P_f = `polygon_of_facet[f]`; facets whose entry is not a polygon id (e.g. `u32::MAX` for an
///   unassigned facet) are left out of them.
///
/// # Panics
/// If `geometry` or `polygon_of_facet` does not have one entry per facet of `reference`, or a
/// polygon names a vertex past `poly.positions`.
pub fn output_quality(
    reference: &TriMesh,
    geometry: &[FacetGeometry],
    poly: &PolyMesh,
    polygon_of_facet: Option<&[u32]>,
    params: &QualityParams,
) -> OutputQuality {
    assert_eq!(
        geometry.len(),
        reference.facet_count(),
        "output_quality: one FacetGeometry per reference facet"
    );
    if let Some(map) = polygon_of_facet {
        assert_eq!(
            map.len(),
            reference.facet_count(),
            "output_quality: one polygon id per reference facet"
        );
    }
    let n = poly.polygons.len();

    // Per polygon: corner flags, corner angles, aspect ratio; in parallel, collected in order.
    let per_polygon: Vec<(Vec<bool>, bool, Option<f64>)> = (0..n)
        .into_par_iter()
        .map(|p| {
            let angles = interior_angles_deg(poly, p);
            let corner: Vec<bool> = angles
                .iter()
                .map(|&a| (a - 180.0).abs() > params.flat_tolerance_deg)
                .collect();
            let corners = corner.iter().filter(|&&c| c).count();
            let rectangle = corners == 4
                && angles
                    .iter()
                    .zip(&corner)
                    .filter(|&(_, &c)| c)
                    .all(|(&a, _)| (a - 90.0).abs() <= params.right_angle_tolerance_deg);
            (corner, rectangle, aspect_ratio(poly, p))
        })
        .collect();

    // Σ pᵢ × pᵢ₊₁ of each polygon: twice its vector area, and its Newell normal once normalised.
    let newell: Vec<DVec3> = (0..n)
        .map(|p| newell_vector(poly.polygon_points(p)))
        .collect();
    let mut degree_histogram = BTreeMap::new();
    let mut rectangles = 0usize;
    let (mut rectangle_area, mut total_area) = (0.0, 0.0);
    let mut aspects = Vec::with_capacity(n);
    // Per vertex: the smallest and largest polygon id where it is a corner, and where it is flat.
    const NONE: (u32, u32) = (u32::MAX, 0);
    let mut corner_in = vec![NONE; poly.positions.len()];
    let mut flat_in = vec![NONE; poly.positions.len()];
    let mut used = vec![false; poly.positions.len()];
    for (p, (corner, rectangle, aspect)) in per_polygon.iter().enumerate() {
        let corners = corner.iter().filter(|&&c| c).count();
        *degree_histogram.entry(corners.to_string()).or_insert(0) += 1;
        rectangles += usize::from(*rectangle);
        let area = 0.5 * newell[p].length();
        total_area += area;
        if *rectangle {
            rectangle_area += area;
        }
        aspects.extend(*aspect);
        for (&v, &c) in poly.polygons[p].iter().zip(corner) {
            used[v as usize] = true;
            let slot = if c {
                &mut corner_in[v as usize]
            } else {
                &mut flat_in[v as usize]
            };
            slot.0 = slot.0.min(p as u32);
            slot.1 = slot.1.max(p as u32);
        }
    }
    // Some corner polygon differs from some flat polygon unless both sets are one same polygon.
    let t_junctions = corner_in
        .iter()
        .zip(&flat_in)
        .filter(|&(&c, &f)| c != NONE && f != NONE && !(c.0 == c.1 && f.0 == f.1 && c.0 == f.0))
        .count();

    let normals: Vec<DVec3> = newell.iter().map(|v| v.normalize_or_zero()).collect();
    let centroids: Vec<DVec3> = geometry.iter().map(|g| g.centroid).collect();
    let nearest = nearest_polygons_near(&centroids, poly, polygon_of_facet);
    let angle_to = |f: usize, p: u32| -> Option<(f64, f64)> {
        let normal = normals.get(p as usize)?;
        Some((angle_deg(geometry[f].normal, *normal), geometry[f].area))
    };
    let nearest_angles: Vec<(f64, f64)> = nearest
        .iter()
        .enumerate()
        .filter_map(|(f, &p)| angle_to(f, p))
        .collect();
    let (normal_deviation_deg, area_fraction_within_epsilon) =
        deviation(nearest_angles, params.epsilon_deg);
    let region = polygon_of_facet.map(|map| {
        let angles = map
            .iter()
            .enumerate()
            .filter_map(|(f, &p)| angle_to(f, p))
            .collect();
        deviation(angles, params.epsilon_deg)
    });

    OutputQuality {
        polygons: n,
        vertices: used.iter().filter(|&&u| u).count(),
        degree_histogram,
        near_rectangles: if n == 0 {
            0.0
        } else {
            rectangles as f64 / n as f64
        },
        near_rectangle_area: if total_area > 0.0 {
            rectangle_area / total_area
        } else {
            0.0
        },
        t_junctions,
        aspect_ratio: spread(aspects),
        normal_deviation_deg,
        area_fraction_within_epsilon,
        region_normal_deviation_deg: region.map(|r| r.0),
        region_area_fraction_within_epsilon: region.map(|r| r.1),
    }
}

/// ∠(a, b) = atan2(‖a × b‖, a·b) in degrees, in [0°, 180°]; accurate near 0° where acos is not.
fn angle_deg(a: DVec3, b: DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

/// The weighted p-quantile of `sorted` (value, weight) pairs, sorted by value, with total weight
/// `total > 0` summed in that order: the first value where the running weight reaches p·total.
fn quantile(sorted: &[(f64, f64)], total: f64, p: f64) -> f64 {
    let target = p * total;
    let mut running = 0.0;
    for &(x, w) in sorted {
        running += w;
        if running >= target {
            return x;
        }
    }
    sorted.last().map_or(0.0, |&(x, _)| x)
}

/// The area-weighted deviation of (angle, area) pairs and the area fraction with angle ≤ ε.
fn deviation(mut values: Vec<(f64, f64)>, epsilon_deg: f64) -> (Deviation, f64) {
    if values.is_empty() {
        return (Deviation::default(), 0.0);
    }
    values.sort_by(|a, b| a.0.total_cmp(&b.0));
    if values.iter().map(|v| v.1).sum::<f64>() <= 0.0 {
        for v in &mut values {
            v.1 = 1.0;
        }
    }
    let total: f64 = values.iter().map(|v| v.1).sum();
    let mean = values.iter().map(|&(x, w)| x * w).sum::<f64>() / total;
    let within = values
        .iter()
        .filter(|v| v.0 <= epsilon_deg)
        .map(|v| v.1)
        .sum::<f64>()
        / total;
    let max = values.last().map_or(0.0, |v| v.0);
    (
        Deviation {
            mean,
            p50: quantile(&values, total, 0.5),
            p95: quantile(&values, total, 0.95),
            max,
        },
        within,
    )
}

/// The unweighted spread of `values` (zeros when empty).
fn spread(mut values: Vec<f64>) -> Spread {
    if values.is_empty() {
        return Spread::default();
    }
    values.sort_by(f64::total_cmp);
    let pairs: Vec<(f64, f64)> = values.iter().map(|&x| (x, 1.0)).collect();
    let total = pairs.len() as f64;
    Spread {
        median: quantile(&pairs, total, 0.5),
        p90: quantile(&pairs, total, 0.9),
        max: values[values.len() - 1],
    }
}

/// The interior angle, in degrees, at each vertex of polygon `p`, in loop order.
///
/// Measured in the plane ⟂ n(P), the polygon's Newell normal: with a = Π(pᵢ₋₁ − pᵢ) and
/// b = Π(pᵢ₊₁ − pᵢ) (Π the projection onto the plane), θᵢ = atan2(n·(b × a), b·a), mapped into
/// (0°, 360°] by adding 360° when θᵢ ≤ 0. Convex vertices of a polygon counter-clockwise about n get
/// θ < 180°, reflex ones θ > 180°. Degenerate cases: a vertex with a zero-length projected edge gets
/// 180° (it does not turn the boundary); a spike whose two edges overlap gets 360°; on a polygon with
/// a zero Newell normal every angle is 180° or 360°.
pub fn interior_angles_deg(poly: &PolyMesh, p: usize) -> Vec<f64> {
    let polygon = &poly.polygons[p];
    let k = polygon.len();
    let n = newell_normal(&poly.positions, polygon);
    let at = |i: usize| poly.positions[polygon[i] as usize];
    let project = |e: DVec3| e - n * n.dot(e);
    (0..k)
        .map(|i| {
            let here = at(i);
            let a = project(at((i + k - 1) % k) - here);
            let b = project(at((i + 1) % k) - here);
            if a == DVec3::ZERO || b == DVec3::ZERO {
                return 180.0;
            }
            let theta = n.dot(b.cross(a)).atan2(b.dot(a)).to_degrees();
            if theta <= 0.0 { theta + 360.0 } else { theta }
        })
        .collect()
}

/// The side ratio of polygon `p`'s minimum-area bounding rectangle in its plane, or `None` when its
/// projection spans no area.
fn aspect_ratio(poly: &PolyMesh, p: usize) -> Option<f64> {
    let polygon = &poly.polygons[p];
    let n = newell_normal(&poly.positions, polygon);
    if n == DVec3::ZERO || polygon.is_empty() {
        return None;
    }
    let (u, v) = n.any_orthonormal_pair();
    let origin = poly.positions[polygon[0] as usize];
    let points: Vec<DVec2> = poly
        .polygon_points(p)
        .map(|q| {
            let d = q - origin;
            DVec2::new(d.dot(u), d.dot(v))
        })
        .collect();
    let hull = convex_hull(points);
    let (w, h) = min_area_rectangle(&hull)?;
    let (long, short) = (w.max(h), w.min(h));
    (short > 0.0).then(|| long / short)
}

/// The convex hull of `points`, counter-clockwise, without collinear or repeated points (Andrew's
/// monotone chain).
fn convex_hull(mut points: Vec<DVec2>) -> Vec<DVec2> {
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let turn = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * points.len());
    // The lower chain left to right, then the upper chain right to left; each chain's last point
    // is the next one's first, so it is dropped.
    let reversed: Vec<DVec2> = points.iter().rev().copied().collect();
    for chain in [&points, &reversed] {
        let start = hull.len();
        for &q in chain {
            while hull.len() >= start + 2
                && turn(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// Sides (w along the hull edge, h across it) of the minimum-area rectangle enclosing the convex,
/// counter-clockwise polygon `hull`, by rotating calipers: for each edge direction d (and its
/// inward normal d⊥), the extent is [min (q·d), max (q·d)] × [0, max ((q − a)·d⊥)], and the three
/// extreme vertices only move forward around the hull as the edge does. Ties go to the first edge.
/// `None` for fewer than 3 hull points.
fn min_area_rectangle(hull: &[DVec2]) -> Option<(f64, f64)> {
    let m = hull.len();
    if m < 3 {
        return None;
    }
    let next = |i: usize| (i + 1) % m;
    let (mut right, mut top, mut left) = (0usize, 0usize, 0usize);
    let mut best: Option<(f64, f64, f64)> = None;
    for i in 0..m {
        let a = hull[i];
        let d = (hull[next(i)] - a).normalize_or_zero();
        if d == DVec2::ZERO {
            continue;
        }
        let normal = d.perp();
        let along = |k: usize| (hull[k] - a).dot(d);
        let across = |k: usize| (hull[k] - a).dot(normal);
        if best.is_none() {
            // First edge: full scans.
            let arg = |f: &dyn Fn(usize) -> f64, sign: f64| {
                (0..m)
                    .max_by(|&x, &y| (sign * f(x)).total_cmp(&(sign * f(y))).then(y.cmp(&x)))
                    .unwrap_or(0)
            };
            right = arg(&along, 1.0);
            top = arg(&across, 1.0);
            left = arg(&along, -1.0);
        } else {
            for _ in 0..m {
                if along(next(right)) < along(right) {
                    break;
                }
                right = next(right);
            }
            for _ in 0..m {
                if across(next(top)) < across(top) {
                    break;
                }
                top = next(top);
            }
            for _ in 0..m {
                if along(next(left)) > along(left) {
                    break;
                }
                left = next(left);
            }
        }
        let (w, h) = (along(right) - along(left), across(top));
        let area = w * h;
        if best.is_none_or(|b| area < b.0) {
            best = Some((area, w, h));
        }
    }
    best.map(|(_, w, h)| (w, h))
}

/// For each point, the id of the nearest polygon of `poly`: the one at the smallest Euclidean
/// distance, a polygon being the union of its fan triangles (p₀, pⱼ, pⱼ₊₁); ties go to the smaller
/// polygon id. `u32::MAX` for every point when `poly` has no triangle.
///
/// Exact: the fan triangles' bounding boxes (rounded outward to `f32`) are put in a BVH. For a point
/// q, a cube of half-width r around q grows (r ← 4r from r₀ = the BVH's largest extent / √T for T
/// triangles) until it meets a box; the distance d to a triangle found there bounds the nearest
/// distance, so every triangle within d of q has a box meeting the cube of half-width
/// d(1 + 10⁻⁹) + 64·ε_mach·(‖q‖∞ + the mesh's largest coordinate) around q (the slack covering the
/// rounding of the computed distances), and the smallest (squared distance, polygon id) over that second query is the global
/// one. Points are processed in parallel on the current rayon pool; each result depends only on the
/// point, so the output is the same for any thread count.
///
/// # Panics
/// If a polygon names a vertex past `poly.positions`.
pub fn nearest_polygons(points: &[DVec3], poly: &PolyMesh) -> Vec<u32> {
    nearest_polygons_near(points, poly, None)
}

/// [`nearest_polygons`] with a guess per point (`hints[i]`, a polygon id; ids past the mesh are
/// ignored): the distance to the guessed polygon replaces the growing cube of the first query as
/// the bound, which saves most of the work when the guess is close (each facet's own region in
/// the pipeline). The result does not depend on the guesses: every triangle within the bound is
/// still examined.
///
/// # Panics
/// If a polygon names a vertex past `poly.positions`, or `hints` is not one per point.
pub fn nearest_polygons_near(points: &[DVec3], poly: &PolyMesh, hints: Option<&[u32]>) -> Vec<u32> {
    if let Some(h) = hints {
        assert_eq!(
            h.len(),
            points.len(),
            "nearest_polygons_near: one hint per point"
        );
    }
    let fans = FanTriangles::new(poly);
    if fans.owner.is_empty() {
        return vec![u32::MAX; points.len()];
    }
    (0..points.len())
        .into_par_iter()
        .map_init(Vec::new, |hits, i| {
            fans.nearest(points[i], hints.map(|h| h[i]), hits)
        })
        .collect()
}

/// The fan triangles of a polygon mesh in a BVH.
struct FanTriangles {
    corners: Vec<[DVec3; 3]>,
    owner: Vec<u32>,
    /// The fan triangles of polygon p are `first[p]..first[p + 1]`.
    first: Vec<u32>,
    bvh: Bvh2,
    /// Initial query half-width r₀ > 0.
    start_radius: f64,
    /// The largest coordinate magnitude of the triangles' bounds, for rounding slack.
    scale: f64,
}

impl FanTriangles {
    fn new(poly: &PolyMesh) -> Self {
        let mut corners = Vec::new();
        let mut owner = Vec::new();
        let mut first_triangle = vec![0];
        for (p, polygon) in poly.polygons.iter().enumerate() {
            if let Some((&first, rest)) = polygon.split_first() {
                for w in rest.windows(2) {
                    corners.push([first, w[0], w[1]].map(|v| poly.positions[v as usize]));
                    owner.push(p as u32);
                }
            }
            first_triangle.push(corners.len() as u32);
        }
        let boxes: Vec<Aabb> = corners
            .iter()
            .map(|[a, b, c]| outward_aabb(a.min(*b).min(*c), a.max(*b).max(*c)))
            .collect();
        let bvh = if boxes.is_empty() {
            Bvh2::default()
        } else {
            build_bvh2(
                &boxes,
                BvhBuildParams::fast_build(),
                &mut Default::default(),
            )
        };
        let extent = bvh.nodes.first().map_or(0.0, |root| {
            let size = root.aabb().max - root.aabb().min;
            f64::from(size.max_element())
        });
        let scale = bvh.nodes.first().map_or(0.0, |root| {
            f64::from(
                root.aabb()
                    .min
                    .abs()
                    .max(root.aabb().max.abs())
                    .max_element(),
            )
        });
        let start_radius = (extent / (corners.len().max(1) as f64).sqrt()).max(1e-12 * scale);
        let start_radius = if start_radius > 0.0 {
            start_radius
        } else {
            1e-12
        };
        FanTriangles {
            corners,
            owner,
            first: first_triangle,
            bvh,
            start_radius,
            scale,
        }
    }

    /// Appends the triangles whose boxes meet the cube of half-width `r` around `q`; with `first`,
    /// stops after the first leaf that has one.
    fn query(&self, q: DVec3, r: f64, first: bool, out: &mut Vec<u32>) {
        let query = outward_aabb(q - DVec3::splat(r), q + DVec3::splat(r));
        self.bvh.aabb_traverse(query, |bvh, node| {
            let node = &bvh.nodes[node as usize];
            let before = out.len();
            for slot in node.first_index..node.first_index + node.prim_count {
                out.push(bvh.primitive_indices[slot as usize]);
            }
            !(first && out.len() > before)
        });
    }

    /// The nearest polygon to q; the fan triangles of polygon `hint` (if it has any) give the
    /// first bound.
    fn nearest(&self, q: DVec3, hint: Option<u32>, hits: &mut Vec<u32>) -> u32 {
        hits.clear();
        if let Some(p) = hint.filter(|&p| (p as usize) + 1 < self.first.len()) {
            hits.extend(self.first[p as usize]..self.first[p as usize + 1]);
        }
        let mut r = self.start_radius;
        while hits.is_empty() {
            if !r.is_finite() {
                // Unreachable for finite inputs (the cube ends up holding every box); stay exact.
                hits.extend(0..self.owner.len() as u32);
                break;
            }
            self.query(q, r, true, hits);
            r *= 4.0;
        }
        let bound = hits
            .iter()
            .map(|&t| self.squared_distance(q, t))
            .fold(f64::INFINITY, f64::min);
        let slack = 64.0 * f64::EPSILON * (self.scale + q.abs().max_element());
        let d = bound.sqrt() * (1.0 + 1e-9) + slack;
        hits.clear();
        if d.is_finite() {
            self.query(q, d, false, hits);
        }
        if hits.is_empty() {
            hits.extend(0..self.owner.len() as u32);
        }
        hits.iter()
            .map(|&t| (self.squared_distance(q, t), self.owner[t as usize]))
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
            .map_or(u32::MAX, |(_, p)| p)
    }

    fn squared_distance(&self, q: DVec3, t: u32) -> f64 {
        let [a, b, c] = self.corners[t as usize];
        q.distance_squared(closest_point_on_triangle(q, a, b, c))
    }
}

/// The point of triangle abc closest to q (Ericson, *Real-Time Collision Detection*, §5.1.5, by
/// Voronoi regions of the vertices, edges and face); a degenerate (zero-area) triangle is handled as
/// its three edges.
fn closest_point_on_triangle(q: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let (ab, ac, aq) = (b - a, c - a, q - a);
    if ab.cross(ac) == DVec3::ZERO {
        return [
            closest_point_on_segment(q, a, b),
            closest_point_on_segment(q, b, c),
            closest_point_on_segment(q, c, a),
        ]
        .into_iter()
        .min_by(|x, y| q.distance_squared(*x).total_cmp(&q.distance_squared(*y)))
        .unwrap_or(a);
    }
    let (d1, d2) = (ab.dot(aq), ac.dot(aq));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bq = q - b;
    let (d3, d4) = (ab.dot(bq), ac.dot(bq));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cq = q - c;
    let (d5, d6) = (ab.dot(cq), ac.dot(cq));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = va + vb + vc;
    if denom <= 0.0 || !denom.is_finite() {
        // Rounding on a sliver: fall back to the edges, which bound the distance from above.
        return [
            closest_point_on_segment(q, a, b),
            closest_point_on_segment(q, b, c),
            closest_point_on_segment(q, c, a),
        ]
        .into_iter()
        .min_by(|x, y| q.distance_squared(*x).total_cmp(&q.distance_squared(*y)))
        .unwrap_or(a);
    }
    a + ab * (vb / denom) + ac * (vc / denom)
}

/// The point of segment ab closest to q.
fn closest_point_on_segment(q: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = b - a;
    let len2 = ab.length_squared();
    if len2 == 0.0 {
        return a;
    }
    a + ab * ((q - a).dot(ab) / len2).clamp(0.0, 1.0)
}

/// Rounds an f64 box outward to the nearest enclosing f32 box, so f32 overlap tests never miss.
fn outward_aabb(lo: DVec3, hi: DVec3) -> Aabb {
    let down = |x: f64| {
        let y = x as f32;
        if (y as f64) > x { y.next_down() } else { y }
    };
    let up = |x: f64| {
        let y = x as f32;
        if (y as f64) < x { y.next_up() } else { y }
    };
    Aabb::new(
        Vec3A::new(down(lo.x), down(lo.y), down(lo.z)),
        Vec3A::new(up(hi.x), up(hi.y), up(hi.z)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Brute force over every hull edge, for comparison with the calipers.
    fn brute_rectangle(hull: &[DVec2]) -> (f64, f64) {
        let m = hull.len();
        let mut best = (f64::INFINITY, 0.0, 0.0);
        for i in 0..m {
            let a = hull[i];
            let d = (hull[(i + 1) % m] - a).normalize();
            let normal = d.perp();
            let along: Vec<f64> = hull.iter().map(|&q| (q - a).dot(d)).collect();
            let across: Vec<f64> = hull.iter().map(|&q| (q - a).dot(normal)).collect();
            let w = along.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - along.iter().copied().fold(f64::INFINITY, f64::min);
            let h = across.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if w * h < best.0 {
                best = (w * h, w, h);
            }
        }
        (best.1, best.2)
    }

    #[test]
    fn calipers_match_brute_force_on_random_hulls() {
        let mut rng = Rng::new(7);
        for case in 0..300 {
            let k = 3 + rng.below(40) as usize;
            let stretch = rng.range_f64(0.1, 10.0);
            let points: Vec<DVec2> = (0..k)
                .map(|_| DVec2::new(rng.range_f64(-1.0, 1.0) * stretch, rng.range_f64(-1.0, 1.0)))
                .collect();
            let hull = convex_hull(points.clone());
            // Every point is inside or on the hull, which turns left everywhere.
            for i in 0..hull.len() {
                let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
                assert!(
                    (b - a).perp_dot(hull[(i + 2) % hull.len()] - b) > 0.0,
                    "case {case}"
                );
                for &q in &points {
                    assert!(
                        (b - a).perp_dot(q - a) >= -1e-12,
                        "case {case}: point outside hull"
                    );
                }
            }
            let (w, h) = min_area_rectangle(&hull).unwrap();
            let (bw, bh) = brute_rectangle(&hull);
            assert!(
                (w * h - bw * bh).abs() <= 1e-9 * bw * bh,
                "case {case}: calipers {w}×{h}, brute force {bw}×{bh}"
            );
        }
    }

    #[test]
    fn hull_of_a_square_with_collinear_points_has_four_corners() {
        let points = [
            (0.0, 0.0),
            (0.5, 0.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (0.0, 1.0),
            (0.5, 0.5),
            (0.0, 0.0),
        ]
        .map(|(x, y)| DVec2::new(x, y))
        .to_vec();
        let hull = convex_hull(points);
        assert_eq!(hull.len(), 4, "{hull:?}");
        assert_eq!(min_area_rectangle(&hull), Some((1.0, 1.0)));
    }

    #[test]
    fn closest_point_on_a_degenerate_triangle_is_on_its_edges() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::X * 2.0);
        let q = DVec3::new(1.5, 1.0, 0.0);
        assert_eq!(
            closest_point_on_triangle(q, a, b, c),
            DVec3::new(1.5, 0.0, 0.0)
        );
        let q = DVec3::new(0.25, 0.25, 3.0);
        let p = closest_point_on_triangle(q, DVec3::ZERO, DVec3::X, DVec3::Y);
        assert!((p - DVec3::new(0.25, 0.25, 0.0)).length() < 1e-15);
    }

    #[test]
    fn weighted_quantiles_follow_the_running_weight() {
        let (d, within) = deviation(vec![(10.0, 1.0), (0.0, 3.0), (20.0, 1.0)], 5.0);
        assert_eq!(d.p50, 0.0);
        assert_eq!(d.p95, 20.0);
        assert_eq!(d.max, 20.0);
        assert!((d.mean - 6.0).abs() < 1e-12);
        assert!((within - 0.6).abs() < 1e-12);
        assert_eq!(deviation(Vec::new(), 5.0), (Deviation::default(), 0.0));
        let s = spread(vec![4.0, 1.0, 3.0, 2.0]);
        assert_eq!((s.median, s.p90, s.max), (2.0, 4.0, 4.0));
        assert_eq!(spread(Vec::new()), Spread::default());
    }
}
