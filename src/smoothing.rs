//! Feature-preserving smoothing of facet normals (paper §3: "on defect-laden input meshes we first
//! perform feature-preserving smoothing of the normals").
//!
//! We use bilateral normal filtering (Zheng, Fu, Au, Tai, *Bilateral normal filtering for mesh
//! denoising*, 2011), the normal-domain counterpart of the robust, non-iterative filter of Jones,
//! Durand & Desbrun 2003 that the paper cites. One Jacobi iteration maps the normals nᵗ to
//!
//! ```text
//! nᵢᵗ⁺¹ = normalize( Σ_{j ∈ N(i)} A_j · W_s(‖c_i − c_j‖) · W_r(‖nᵢᵗ − n_jᵗ‖) · n_jᵗ )
//! W_s(d) = exp(−d² / 2σ_s²),   W_r(d) = exp(−d² / 2σ_r²)
//! ```
//!
//! where N(i) is facet i and every facet sharing a vertex with it, A_j the area and c_j the centroid
//! of facet j. The radii:
//! - σ_s = `strength` × l̄, with l̄ the mean distance between the centroids of edge-adjacent
//!   facets (a length in model units, so the filter is scale invariant);
//! - σ_r = ‖n − n′‖/2 for two unit normals at the feature angle θ_f, i.e. σ_r = sin(θ_f/2):
//!   a neighbour deviating by θ_f gets range weight e⁻² ≈ 0.14, one across a 90° crease
//!   (θ_f = 30°) ≈ 3·10⁻⁷, so creases stay sharp while noise well below θ_f is averaged out.
//!
//! Each iteration reads only the previous buffer, and each output is a fixed-order sum, so results
//! are bit-identical for any thread count.

use glam::DVec3;
use rayon::prelude::*;

use crate::mesh::TriMesh;

/// Parameters of [`smooth_facet_normals`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothingParams {
    /// Number of Jacobi iterations; 0 returns the input unchanged. Default 5.
    pub iterations: u32,
    /// Spatial radius scale in (0, 1]: σ_s = strength × mean adjacent-centroid distance. Smaller
    /// values concentrate the weight on the facet itself (weaker smoothing per iteration).
    /// Values ≤ 0 or non-finite disable smoothing (the input is returned). Default 1.
    pub strength: f64,
    /// Feature angle θ_f in degrees: normal differences beyond it are treated as features and
    /// barely mix (see the module docs for σ_r). Values ≤ 0 treat every difference as a feature,
    /// which disables smoothing in effect. Default 30°.
    pub feature_angle_deg: f64,
}

impl Default for SmoothingParams {
    fn default() -> Self {
        Self {
            iterations: 5,
            strength: 1.0,
            feature_angle_deg: 30.0,
        }
    }
}

/// A normal counts as a direction when it is (close to) unit length; raw normals of zero-area
/// facets are zero and carry no direction.
fn has_direction(n: DVec3) -> bool {
    n.length_squared() > 0.25
}

/// Smoothed unit facet normals; `normals` are the raw unit facet normals (one per facet).
///
/// A zero-area facet contributes nothing to its neighbours (its weight A_j is 0), and a facet
/// without a usable normal takes the area- and distance-weighted mean of its neighbours (range
/// weight 1). A facet whose whole neighbourhood has no area and no direction keeps its input
/// normal (possibly zero).
///
/// # Panics
/// If `normals.len()` differs from the facet count.
pub fn smooth_facet_normals(
    mesh: &TriMesh,
    normals: &[DVec3],
    params: &SmoothingParams,
) -> Vec<DVec3> {
    let nf = mesh.facet_count();
    assert_eq!(normals.len(), nf, "one normal per facet");
    let enabled = params.iterations > 0 && params.strength.is_finite() && params.strength > 0.0;
    if !enabled || nf == 0 {
        return normals.to_vec();
    }

    // Vertex → facets, in CSR form (facets in increasing order per vertex).
    let nv = mesh.vertex_count();
    let mut start = vec![0usize; nv + 1];
    for t in &mesh.triangles {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for v in 0..nv {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut incident = vec![0u32; start[nv]];
    for (f, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            incident[fill[v as usize]] = f as u32;
            fill[v as usize] += 1;
        }
    }
    let ring = |f: usize| -> Vec<u32> {
        let mut r: Vec<u32> = mesh.triangles[f]
            .iter()
            .flat_map(|&v| &incident[start[v as usize]..start[v as usize + 1]])
            .copied()
            .collect();
        r.sort_unstable();
        r.dedup();
        r
    };

    let centroids: Vec<DVec3> = (0..nf).map(|f| mesh.facet_centroid(f)).collect();
    let areas: Vec<f64> = (0..nf)
        .map(|f| mesh.facet_vector_area(f).length())
        .collect();
    let rings: Vec<Vec<u32>> = (0..nf).into_par_iter().map(ring).collect();

    // l̄: mean centroid distance over edge-adjacent pairs, i.e. ring members sharing two vertices.
    let (sum, count) = (0..nf)
        .map(|f| {
            let tf = mesh.triangles[f];
            rings[f]
                .iter()
                .filter(|&&g| g as usize > f)
                .filter(|&&g| {
                    let tg = mesh.triangles[g as usize];
                    tf.iter().filter(|v| tg.contains(v)).count() >= 2
                })
                .fold((0.0, 0usize), |(s, c), &g| {
                    (s + centroids[f].distance(centroids[g as usize]), c + 1)
                })
        })
        .fold((0.0, 0usize), |(s, c), (s2, c2)| (s + s2, c + c2));
    if count == 0 || sum <= 0.0 {
        // No adjacency (isolated facets): nothing to smooth with.
        return normals.to_vec();
    }
    let sigma_s = params.strength * sum / count as f64;
    let sigma_r = (0.5 * params.feature_angle_deg.to_radians())
        .sin()
        .max(f64::MIN_POSITIVE);

    // Fixed part of the weights: A_j · W_s(‖c_i − c_j‖).
    let spatial: Vec<Vec<f64>> = (0..nf)
        .into_par_iter()
        .map(|f| {
            rings[f]
                .iter()
                .map(|&g| {
                    let d2 = centroids[f].distance_squared(centroids[g as usize]);
                    areas[g as usize] * (-d2 / (2.0 * sigma_s * sigma_s)).exp()
                })
                .collect()
        })
        .collect();

    let mut current = normals.to_vec();
    for _ in 0..params.iterations {
        current = (0..nf)
            .into_par_iter()
            .map(|f| {
                let ni = current[f];
                let directed = has_direction(ni);
                let sum = rings[f]
                    .iter()
                    .zip(&spatial[f])
                    .fold(DVec3::ZERO, |acc, (&g, &w)| {
                        let nj = current[g as usize];
                        if !has_direction(nj) {
                            return acc;
                        }
                        let range = if directed {
                            (-ni.distance_squared(nj) / (2.0 * sigma_r * sigma_r)).exp()
                        } else {
                            1.0
                        };
                        acc + (w * range) * nj
                    });
                sum.try_normalize().unwrap_or(ni)
            })
            .collect();
    }
    current
}
