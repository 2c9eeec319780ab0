//! Orthographic z-buffer rasterisation of a triangle surface into a per-pixel facet buffer.
//!
//! Every triangle is projected by a [`Camera`] to (x, y) in pixels and a depth. A pixel `(x, y)` is
//! sampled at its centre `(x + 0.5, y + 0.5)`; it belongs to triangle t when its centre lies inside
//! the projection of t, the nearest such triangle (smallest depth, interpolated linearly over t)
//! winning and exact depth ties going to the smaller triangle index.
//!
//! **Watertightness.** Projected vertices are snapped to a fixed-point grid of 1/[`SUBPIXEL`] pixel
//! and the edge functions are evaluated exactly in integers, so a point on an edge shared by two
//! triangles gets edge values of opposite sign and equal magnitude in both. A centre lying exactly on
//! an edge goes to the triangle for which that edge is *owned* (the top-left rule: after both
//! triangles are put in the same winding, the shared edge runs in opposite directions, and exactly
//! one of the two directions is owned). Hence the projection of a closed mesh has neither cracks nor
//! doubly counted pixels along shared edges.
//!
//! Both orientations are drawn (no back-face culling), so open surfaces show from either side.
//! Triangles with zero projected area (edge-on) cover nothing.
//!
//! **Parallelism and determinism.** The image is cut into horizontal bands of [`BAND_ROWS`] rows;
//! triangles are binned (in increasing index order) into every band their row range meets, and each
//! band is rasterised independently on the rayon pool. The per-pixel winner is the lexicographic
//! minimum of (depth, triangle index), which does not depend on the processing order, so the buffer
//! is the same whatever the thread count.

use super::view::Camera;
use glam::DVec3;
use rayon::prelude::*;

/// Fixed-point subdivisions of a pixel used to snap projected vertices (8 bits).
pub const SUBPIXEL: i64 = 256;

/// Rows per rasterisation band.
pub const BAND_ROWS: usize = 16;

/// Projected coordinates beyond ±`LIMIT_PX` pixels make the triangle skipped: it keeps the exact
/// integer edge functions well inside `i64`.
const LIMIT_PX: f64 = (1u64 << 20) as f64;

/// The facet buffer of one view: the visible triangle and its depth per pixel.
///
/// Pixel `(x, y)` is entry `y * camera.width + x`.
#[derive(Clone, Debug, PartialEq)]
pub struct FacetBuffer {
    /// The camera the buffer was drawn with.
    pub camera: Camera,
    /// Visible triangle index per pixel, or `u32::MAX` on background.
    pub facet: Vec<u32>,
    /// Depth of the visible point (world units, larger is farther, see [`Camera::project`]), or NaN on
    /// background.
    pub depth: Vec<f32>,
}

impl FacetBuffer {
    /// Raster width in pixels.
    pub fn width(&self) -> usize {
        self.camera.width
    }

    /// Raster height in pixels.
    pub fn height(&self) -> usize {
        self.camera.height
    }

    /// Number of pixels showing some triangle.
    pub fn covered(&self) -> usize {
        self.facet.iter().filter(|&&t| t != u32::MAX).count()
    }

    /// Barycentric coordinates (λ_a, λ_b, λ_c) of pixel `(x, y)`'s centre in the triangle it shows,
    /// for its corners in the order of `triangles[t]`, so that a per-vertex quantity q interpolates as
    /// λ_a q_a + λ_b q_b + λ_c q_c. They are computed from the unsnapped projection, clamped to
    /// [0, 1] and renormalised to sum to 1 (the snapping may put a centre a hair outside).
    /// `None` on background or outside the raster; `positions` and `triangles` must be the ones the
    /// buffer was drawn from.
    pub fn barycentric(
        &self,
        positions: &[DVec3],
        triangles: &[[u32; 3]],
        x: usize,
        y: usize,
    ) -> Option<[f64; 3]> {
        if x >= self.width() || y >= self.height() {
            return None;
        }
        let t = self.facet[y * self.width() + x];
        if t == u32::MAX {
            return None;
        }
        let [a, b, c] = triangles[t as usize].map(|i| self.camera.project(positions[i as usize]));
        Some(barycentric_2d(
            [a.x, a.y],
            [b.x, b.y],
            [c.x, c.y],
            [x as f64 + 0.5, y as f64 + 0.5],
        ))
    }
}

/// Barycentric coordinates of `p` in the 2-D triangle (a, b, c), clamped to [0, 1] and renormalised;
/// a degenerate triangle gives (1/3, 1/3, 1/3).
pub fn barycentric_2d(a: [f64; 2], b: [f64; 2], c: [f64; 2], p: [f64; 2]) -> [f64; 3] {
    let cross = |o: [f64; 2], u: [f64; 2], v: [f64; 2]| {
        (u[0] - o[0]) * (v[1] - o[1]) - (u[1] - o[1]) * (v[0] - o[0])
    };
    let area = cross(a, b, c);
    if !(area.is_finite() && area != 0.0) {
        return [1.0 / 3.0; 3];
    }
    let l = [
        cross(p, b, c) / area,
        cross(a, p, c) / area,
        cross(a, b, p) / area,
    ]
    .map(|v| v.clamp(0.0, 1.0));
    let sum = l[0] + l[1] + l[2];
    if sum > 0.0 {
        l.map(|v| v / sum)
    } else {
        [1.0 / 3.0; 3]
    }
}

/// A triangle ready for scan conversion: snapped corners in positive winding and corner depths.
#[derive(Clone, Copy, Debug)]
struct Setup {
    /// Fixed-point corners (x, y), wound so that the doubled area is positive.
    p: [[i64; 2]; 3],
    /// Depths of the corners, in the same order.
    z: [f64; 3],
    /// Doubled area in fixed point squared (> 0).
    area: i64,
    /// Pixel bounds, inclusive, clamped to the raster.
    x0: usize,
    x1: usize,
    y0: usize,
    y1: usize,
}

/// Edge function of the directed edge a → b at p: positive on the interior side of a positively
/// wound triangle (twice the signed area of (a, b, p)).
#[inline]
fn edge(a: [i64; 2], b: [i64; 2], p: [i64; 2]) -> i64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// Whether the directed edge a → b owns the centres lying exactly on it. For d = b − a ≠ 0, exactly
/// one of d and −d is owned.
#[inline]
fn owns(a: [i64; 2], b: [i64; 2]) -> bool {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    dy < 0 || (dy == 0 && dx > 0)
}

/// The smallest integer k with k·SUBPIXEL + SUBPIXEL/2 ≥ v (first pixel whose centre is ≥ v).
#[inline]
fn first_centre_at_or_after(v: i64) -> i64 {
    (v - SUBPIXEL / 2 + SUBPIXEL - 1).div_euclid(SUBPIXEL)
}

/// The largest integer k with k·SUBPIXEL + SUBPIXEL/2 ≤ v.
#[inline]
fn last_centre_at_or_before(v: i64) -> i64 {
    (v - SUBPIXEL / 2).div_euclid(SUBPIXEL)
}

fn setup(projected: &[DVec3], tri: [u32; 3], width: usize, height: usize) -> Option<Setup> {
    let q = tri.map(|i| projected[i as usize]);
    if q.iter()
        .any(|p| !(p.x.abs() < LIMIT_PX && p.y.abs() < LIMIT_PX && p.z.is_finite()))
    {
        return None;
    }
    let snap = |v: f64| (v * SUBPIXEL as f64).round() as i64;
    let mut p = q.map(|v| [snap(v.x), snap(v.y)]);
    let mut z = q.map(|v| v.z);
    let mut area = edge(p[0], p[1], p[2]);
    if area == 0 {
        return None;
    }
    if area < 0 {
        p.swap(1, 2);
        z.swap(1, 2);
        area = -area;
    }
    let (xmin, xmax) = (
        p.iter().map(|v| v[0]).min().unwrap(),
        p.iter().map(|v| v[0]).max().unwrap(),
    );
    let (ymin, ymax) = (
        p.iter().map(|v| v[1]).min().unwrap(),
        p.iter().map(|v| v[1]).max().unwrap(),
    );
    let x0 = first_centre_at_or_after(xmin).max(0);
    let x1 = last_centre_at_or_before(xmax).min(width as i64 - 1);
    let y0 = first_centre_at_or_after(ymin).max(0);
    let y1 = last_centre_at_or_before(ymax).min(height as i64 - 1);
    if x0 > x1 || y0 > y1 {
        return None;
    }
    Some(Setup {
        p,
        z,
        area,
        x0: x0 as usize,
        x1: x1 as usize,
        y0: y0 as usize,
        y1: y1 as usize,
    })
}

/// Rasterises `triangles` over `positions` with `camera` (see the module documentation for the
/// sampling, fill and depth rules). Indices must be `< positions.len()`. An empty mesh gives an all
/// background buffer.
pub fn rasterize(positions: &[DVec3], triangles: &[[u32; 3]], camera: &Camera) -> FacetBuffer {
    let (width, height) = (camera.width, camera.height);
    let projected: Vec<DVec3> = positions.par_iter().map(|&p| camera.project(p)).collect();
    let setups: Vec<Option<Setup>> = triangles
        .par_iter()
        .map(|&t| setup(&projected, t, width, height))
        .collect();
    let bands = height.div_ceil(BAND_ROWS).max(1);
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); bands];
    for (t, s) in setups.iter().enumerate() {
        if let Some(s) = s {
            for bin in &mut bins[s.y0 / BAND_ROWS..=s.y1 / BAND_ROWS] {
                bin.push(t as u32);
            }
        }
    }
    let mut facet = vec![u32::MAX; width * height];
    let mut depth = vec![f32::NAN; width * height];
    let band_len = (BAND_ROWS * width).max(1);
    facet
        .par_chunks_mut(band_len)
        .zip(depth.par_chunks_mut(band_len))
        .zip(bins.par_iter())
        .enumerate()
        .for_each(|(band, ((facet, depth), bin))| {
            let row0 = band * BAND_ROWS;
            let rows = facet.len() / width.max(1);
            let mut zbuf = vec![f64::INFINITY; facet.len()];
            for &t in bin {
                let s = setups[t as usize].as_ref().unwrap();
                let (ya, yb) = (s.y0.max(row0), s.y1.min(row0 + rows - 1));
                draw(s, t, row0, ya, yb, width, facet, &mut zbuf);
            }
            for (d, z) in depth.iter_mut().zip(&zbuf) {
                if z.is_finite() {
                    *d = *z as f32;
                }
            }
        });
    FacetBuffer {
        camera: *camera,
        facet,
        depth,
    }
}

/// Scan-converts rows `ya..=yb` of triangle `t` into a band starting at row `row0`.
#[allow(clippy::too_many_arguments)]
fn draw(
    s: &Setup,
    t: u32,
    row0: usize,
    ya: usize,
    yb: usize,
    width: usize,
    facet: &mut [u32],
    zbuf: &mut [f64],
) {
    let [a, b, c] = s.p;
    // Edge i is opposite corner i: its function is corner i's unnormalised barycentric weight.
    let edges = [(b, c), (c, a), (a, b)];
    let bias = edges.map(|(u, v)| if owns(u, v) { 0 } else { 1 });
    // Per-step increments of each edge function along x and y (one pixel = SUBPIXEL units).
    let step_x = edges.map(|(u, v)| -(v[1] - u[1]) * SUBPIXEL);
    let inv_area = 1.0 / s.area as f64;
    for y in ya..=yb {
        let py = y as i64 * SUBPIXEL + SUBPIXEL / 2;
        let px = s.x0 as i64 * SUBPIXEL + SUBPIXEL / 2;
        let mut w = edges.map(|(u, v)| edge(u, v, [px, py]));
        let row = (y - row0) * width;
        for x in s.x0..=s.x1 {
            if w[0] >= bias[0] && w[1] >= bias[1] && w[2] >= bias[2] {
                let z =
                    (w[0] as f64 * s.z[0] + w[1] as f64 * s.z[1] + w[2] as f64 * s.z[2]) * inv_area;
                let i = row + x;
                if z < zbuf[i] || (z == zbuf[i] && t < facet[i]) {
                    zbuf[i] = z;
                    facet[i] = t;
                }
            }
            for k in 0..3 {
                w[k] += step_x[k];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::View;

    /// A camera whose pixels are world units: front view of [0, n]² (margin-free by construction of
    /// the test geometry: we use the fitted camera and project, so tests only rely on `project`).
    fn camera(lo: DVec3, hi: DVec3, side: usize) -> Camera {
        Camera::fit(View::Front, lo, hi, side)
    }

    fn square(z: f64, lo: f64, hi: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        (
            vec![
                DVec3::new(lo, lo, z),
                DVec3::new(hi, lo, z),
                DVec3::new(hi, hi, z),
                DVec3::new(lo, hi, z),
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
    }

    #[test]
    fn a_square_covers_its_projected_area() {
        let (positions, triangles) = square(0.0, 0.0, 1.0);
        let cam = camera(DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0), 200);
        let buffer = rasterize(&positions, &triangles, &cam);
        let a = cam.project(positions[0]);
        let c = cam.project(positions[2]);
        // Pixel centres k + 0.5 inside [lo, hi].
        let centres = |lo: f64, hi: f64| ((hi - 0.5).floor() - (lo - 0.5).ceil() + 1.0) as usize;
        let (nx, ny) = (
            centres(a.x.min(c.x), a.x.max(c.x)),
            centres(a.y.min(c.y), a.y.max(c.y)),
        );
        let covered = buffer.covered();
        // Exactly the centres inside, up to one pixel row and column lost to the snapping.
        assert!(
            covered.abs_diff(nx * ny) <= nx + ny,
            "{covered} vs {nx} x {ny}"
        );
        let covered = covered as f64;
        assert!(covered > 0.8 * (200.0 * 200.0));
        // Background is MAX / NaN, foreground finite depth.
        for (t, d) in buffer.facet.iter().zip(&buffer.depth) {
            assert_eq!(*t == u32::MAX, d.is_nan());
        }
        // Both orientations are drawn: the reversed square covers the same pixels.
        let reversed: Vec<[u32; 3]> = triangles.iter().map(|&[a, b, c]| [a, c, b]).collect();
        let back = rasterize(&positions, &reversed, &cam);
        assert_eq!(back.facet, buffer.facet);
    }

    #[test]
    fn the_nearer_triangle_hides_the_farther() {
        // Front view looks along −Z: larger z is nearer.
        let (mut positions, mut triangles) = square(0.0, 0.0, 1.0);
        let (near, near_tris) = square(0.5, 0.25, 0.75);
        triangles.extend(near_tris.iter().map(|t| t.map(|i| i + 4)));
        positions.extend(near);
        let cam = camera(DVec3::ZERO, DVec3::new(1.0, 1.0, 0.5), 100);
        let buffer = rasterize(&positions, &triangles, &cam);
        let centre = cam.project(DVec3::new(0.5, 0.5, 0.0));
        let i = centre.y as usize * cam.width + centre.x as usize;
        assert!(buffer.facet[i] >= 2, "near square visible");
        let corner = cam.project(DVec3::new(0.1, 0.1, 0.0));
        let j = corner.y as usize * cam.width + corner.x as usize;
        assert!(
            buffer.facet[j] < 2,
            "far square visible outside the near one"
        );
        assert!(buffer.depth[i] < buffer.depth[j]);
        // Drawing order does not matter: the same picture with the near square first.
        let swapped: Vec<[u32; 3]> = triangles[2..]
            .iter()
            .chain(&triangles[..2])
            .copied()
            .collect();
        let other = rasterize(&positions, &swapped, &cam);
        let remap = |t: u32| if t == u32::MAX { t } else { (t + 2) % 4 };
        assert_eq!(
            other.facet.iter().map(|&t| remap(t)).collect::<Vec<_>>(),
            buffer.facet
        );
        // Exact ties go to the smaller index: the same triangle twice.
        let twice = [triangles[0], triangles[0]];
        let tie = rasterize(&positions, &twice, &cam);
        assert!(tie.facet.iter().all(|&t| t == 0 || t == u32::MAX));
        assert!(tie.covered() > 0);
    }

    #[test]
    fn a_fan_has_no_gaps_along_shared_edges() {
        // A regular fan of many thin triangles around an irrational centre: every pixel whose centre
        // is well inside the disc polygon is covered exactly once.
        let n = 37;
        let centre = DVec3::new(0.123_456, -0.0789, 0.0);
        let mut positions = vec![centre];
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64 + 0.01;
            positions.push(centre + DVec3::new(a.cos(), a.sin(), 0.0));
        }
        let triangles: Vec<[u32; 3]> = (0..n)
            .map(|k| [0, 1 + k as u32, 1 + ((k + 1) % n) as u32])
            .collect();
        let cam = camera(DVec3::splat(-1.0), DVec3::splat(1.0), 257);
        let buffer = rasterize(&positions, &triangles, &cam);
        let inner = (std::f64::consts::PI / n as f64).cos() * cam.scale() - 1.5;
        let c = cam.project(centre);
        let mut checked = 0;
        for y in 0..cam.height {
            for x in 0..cam.width {
                let (dx, dy) = (x as f64 + 0.5 - c.x, y as f64 + 0.5 - c.y);
                if (dx * dx + dy * dy).sqrt() < inner {
                    assert_ne!(buffer.facet[y * cam.width + x], u32::MAX, "gap at {x},{y}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 10_000);
        // Two coplanar copies of the fan split differently cover the same pixel set (no pixel is
        // lost or gained by where the shared edges run), and each pixel is owned by one triangle.
        let mut counts = vec![0u32; cam.width * cam.height];
        for t in 0..n {
            let one = rasterize(&positions, &triangles[t..t + 1], &cam);
            for (k, &f) in one.facet.iter().enumerate() {
                counts[k] += u32::from(f != u32::MAX);
            }
        }
        assert!(
            counts.iter().all(|&k| k <= 1),
            "a pixel drawn by two triangles"
        );
        let union = counts.iter().filter(|&&k| k == 1).count();
        assert_eq!(union, buffer.covered());
    }

    #[test]
    fn barycentric_coordinates_interpolate_the_corners() {
        let (positions, triangles) = square(0.0, 0.0, 1.0);
        let cam = camera(DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0), 64);
        let buffer = rasterize(&positions, &triangles, &cam);
        for y in 0..cam.height {
            for x in 0..cam.width {
                if let Some(l) = buffer.barycentric(&positions, &triangles, x, y) {
                    let t = triangles[buffer.facet[y * cam.width + x] as usize];
                    let p: DVec3 = (0..3).map(|k| positions[t[k] as usize] * l[k]).sum();
                    let q = cam.project(p);
                    assert!((l.iter().sum::<f64>() - 1.0).abs() < 1e-12);
                    assert!((q.x - (x as f64 + 0.5)).abs() < 0.05, "{q} at {x}");
                    assert!((q.y - (y as f64 + 0.5)).abs() < 0.05);
                }
            }
        }
        assert_eq!(buffer.barycentric(&positions, &triangles, 0, 0), None);
    }

    #[test]
    fn an_empty_mesh_is_all_background() {
        let cam = camera(DVec3::ZERO, DVec3::ZERO, 8);
        let buffer = rasterize(&[], &[], &cam);
        assert_eq!(buffer.covered(), 0);
        assert!(buffer.depth.iter().all(|d| d.is_nan()));
    }
}
