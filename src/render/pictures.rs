//! PNG pictures of every stage, each from one [`View`]: the shaded input, the metric (rectangles on
//! a sample of facets, paper Fig. 1b), the shift vectors c(f) → Γ(f) (Fig. 3), the decomposition
//! (coverage colours and the generators' rectangles), the partition (region colours and borders) and
//! the final polygon mesh (polygon colours and edges).
//!
//! Every picture is the surface rasterised by [`rasterize`], shaded two-sided by a fixed light from
//! over the viewer's shoulder, then overlays drawn with a depth test against the z-buffer so hidden
//! lines stay hidden. Sampled overlays are spaced in screen space, so pictures of dense meshes stay
//! legible at any resolution.

use glam::DVec3;

use super::canvas::{BACKGROUND, Canvas, Rgb, coverage_colour, id_colour, ramp};
use super::raster::{FacetBuffer, rasterize};
use super::view::{Camera, View};
use crate::PolyMesh;
use crate::components::FacetGeometry;
use crate::mesh::TriMesh;
use crate::metric::FacetMetric;

/// Colour of outlines and edges.
const INK: Rgb = [30, 34, 44];
/// Colour of the metric rectangles.
const RECTANGLE: Rgb = [24, 72, 160];
/// Colour of the shift vectors.
const SHIFT: Rgb = [200, 40, 30];
/// Neutral surface colour.
const CLAY: Rgb = [206, 200, 190];

/// A rasterised surface ready for overlays: the camera, the z-buffer and the shaded picture.
#[derive(Clone, Debug)]
pub struct Picture {
    pub canvas: Canvas,
    pub buffer: FacetBuffer,
    /// Depth tolerance of overlays: a point within it of the z-buffer counts as visible.
    depth_tolerance: f64,
}

impl Picture {
    /// Rasterises `triangles` from `view` at `long_side` pixels, each triangle painted with
    /// `colour(t)` shaded by its unit normal `normal(t)`.
    pub fn surface(
        positions: &[DVec3],
        triangles: &[[u32; 3]],
        view: View,
        long_side: usize,
        colour: impl Fn(u32) -> Rgb,
        normal: impl Fn(u32) -> DVec3,
    ) -> Self {
        let (lo, hi) = bounds(positions, triangles);
        let camera = Camera::fit(view, lo, hi, long_side);
        let buffer = rasterize(positions, triangles, &camera);
        let mut canvas = Canvas::new(camera.width, camera.height, BACKGROUND);
        let light = light_direction(&camera);
        for (pixel, &t) in buffer.facet.iter().enumerate() {
            if t == u32::MAX {
                continue;
            }
            canvas.pixels[pixel] = shade(colour(t), normal(t), light);
        }
        let depth_tolerance = 0.004 * (hi - lo).length().max(f64::MIN_POSITIVE);
        Self {
            canvas,
            buffer,
            depth_tolerance,
        }
    }

    /// The triangle surface `mesh`, facet t painted `colour(t)` and shaded by its facet normal.
    pub fn facets(
        mesh: &TriMesh,
        geometry: &[FacetGeometry],
        view: View,
        long_side: usize,
        colour: impl Fn(u32) -> Rgb,
    ) -> Self {
        Self::surface(
            &mesh.positions,
            &mesh.triangles,
            view,
            long_side,
            colour,
            |t| geometry[t as usize].normal,
        )
    }

    /// The triangle surface `mesh` in a neutral clay colour, shaded by its facet normals.
    pub fn clay(mesh: &TriMesh, geometry: &[FacetGeometry], view: View, long_side: usize) -> Self {
        Self::facets(mesh, geometry, view, long_side, |_| CLAY)
    }

    /// Outlines the rectangle Γ ± u ± v of `metric` where it is visible.
    pub fn rectangle(&mut self, metric: &FacetMetric, colour: Rgb, width: f64) {
        let corners = metric.corner_points();
        for i in 0..4 {
            self.segment(corners[i], corners[(i + 1) % 4], colour, width);
        }
    }

    /// The camera of the picture.
    pub fn camera(&self) -> &Camera {
        &self.buffer.camera
    }

    /// Whether the world point `p` is visible (not behind the surface) and inside the picture.
    pub fn visible(&self, p: DVec3) -> bool {
        let q = self.camera().project(p);
        let (x, y) = (q.x.floor(), q.y.floor());
        if x < 0.0 || y < 0.0 || x >= self.canvas.width as f64 || y >= self.canvas.height as f64 {
            return false;
        }
        let depth = self.buffer.depth[y as usize * self.canvas.width + x as usize];
        depth.is_nan() || q.z <= depth as f64 + self.depth_tolerance
    }

    /// Draws the segment `a`–`b` where it is visible, `width` pixels wide.
    pub fn segment(&mut self, a: DVec3, b: DVec3, colour: Rgb, width: f64) {
        let (pa, pb) = (self.camera().project(a), self.camera().project(b));
        let pixels = (pa.truncate() - pb.truncate()).length();
        if !pixels.is_finite() {
            return;
        }
        let pieces = (pixels / 2.0).ceil().clamp(1.0, 4096.0) as usize;
        for i in 0..pieces {
            let (s, t) = (i as f64 / pieces as f64, (i + 1) as f64 / pieces as f64);
            let mid = a.lerp(b, 0.5 * (s + t));
            if self.visible(mid) {
                let (p, q) = (pa.lerp(pb, s), pa.lerp(pb, t));
                self.canvas.line([p.x, p.y], [q.x, q.y], colour, width);
            }
        }
    }

    /// Darkens the pixels where the id of the visible element changes (element borders), and the
    /// silhouette against the background.
    pub fn outline(&mut self, id_of: impl Fn(u32) -> u32, colour: Rgb) {
        let (w, h) = (self.canvas.width, self.canvas.height);
        let id = |x: usize, y: usize| {
            let t = self.buffer.facet[y * w + x];
            if t == u32::MAX { u32::MAX } else { id_of(t) }
        };
        let mut border = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                let here = id(x, y);
                let right = if x + 1 < w { id(x + 1, y) } else { here };
                let down = if y + 1 < h { id(x, y + 1) } else { here };
                if here != right {
                    border[y * w + x] = true;
                    border[y * w + x + 1] = true;
                }
                if here != down {
                    border[y * w + x] = true;
                    border[(y + 1) * w + x] = true;
                }
            }
        }
        for (pixel, &b) in border.iter().enumerate() {
            if b && self.buffer.facet[pixel] != u32::MAX {
                self.canvas.pixels[pixel] = colour;
            }
        }
    }
}

/// The shaded input surface.
pub fn input_picture(
    mesh: &TriMesh,
    geometry: &[FacetGeometry],
    view: View,
    long_side: usize,
) -> Canvas {
    Picture::clay(mesh, geometry, view, long_side).canvas
}

/// The metric (paper Fig. 1b): the rectangle Γ ± u ± v of a sample of visible facets, spaced by
/// about `spacing` pixels, over the shaded surface.
pub fn metric_picture(
    mesh: &TriMesh,
    geometry: &[FacetGeometry],
    metrics: &[FacetMetric],
    view: View,
    long_side: usize,
    spacing: f64,
) -> Canvas {
    let mut picture = Picture::clay(mesh, geometry, view, long_side);
    for f in screen_sample(&picture, geometry, spacing) {
        picture.rectangle(&metrics[f as usize], RECTANGLE, 1.5);
    }
    picture.canvas
}

/// The shift vectors (paper Fig. 3): from each sampled facet's centroid c(f) to its rectangle
/// centre Γ(f), with a dot at c(f), spaced by about `spacing` pixels.
pub fn shift_picture(
    mesh: &TriMesh,
    geometry: &[FacetGeometry],
    metrics: &[FacetMetric],
    view: View,
    long_side: usize,
    spacing: f64,
) -> Canvas {
    let mut picture = Picture::clay(mesh, geometry, view, long_side);
    for f in screen_sample(&picture, geometry, spacing) {
        let (c, gamma) = (geometry[f as usize].centroid, metrics[f as usize].center);
        picture.segment(c, gamma, SHIFT, 1.5);
        let q = picture.camera().project(c);
        picture.canvas.fill_rect(
            q.x as i64 - 1,
            q.y as i64 - 1,
            q.x as i64 + 2,
            q.y as i64 + 2,
            INK,
        );
    }
    picture.canvas
}

/// The decomposition: facets coloured by coverage v(f) (0 red, 1 green, 2 yellow, 3+ orange),
/// the placed generators' rectangles outlined.
pub fn decomposition_picture(
    mesh: &TriMesh,
    geometry: &[FacetGeometry],
    metrics: &[FacetMetric],
    coverage: &[u32],
    generators: &[u32],
    view: View,
    long_side: usize,
) -> Canvas {
    let mut picture = Picture::facets(mesh, geometry, view, long_side, |t| {
        coverage_colour(coverage[t as usize])
    });
    for &g in generators {
        picture.rectangle(&metrics[g as usize], INK, 1.2);
    }
    picture.canvas
}

/// The partition: facets coloured by region, region borders drawn.
pub fn partition_picture(
    mesh: &TriMesh,
    geometry: &[FacetGeometry],
    region_of_facet: &[u32],
    view: View,
    long_side: usize,
) -> Canvas {
    let mut picture = Picture::facets(mesh, geometry, view, long_side, |t| {
        id_colour(region_of_facet[t as usize])
    });
    picture.outline(|t| region_of_facet[t as usize], INK);
    picture.canvas
}

/// The polygon mesh: polygons in distinct colours shaded by their Newell normals, edges drawn.
pub fn polymesh_picture(poly: &PolyMesh, view: View, long_side: usize) -> Canvas {
    let mut triangles = Vec::new();
    let mut polygon_of = Vec::new();
    for (p, polygon) in poly.polygons.iter().enumerate() {
        for t in crate::polymesh::triangulate(&poly.positions, polygon) {
            triangles.push(t);
            polygon_of.push(p as u32);
        }
    }
    let normals: Vec<DVec3> = (0..poly.polygons.len())
        .map(|p| poly.newell_normal(p))
        .collect();
    let mut picture = Picture::surface(
        &poly.positions,
        &triangles,
        view,
        long_side,
        |t| id_colour(polygon_of[t as usize]),
        |t| normals[polygon_of[t as usize] as usize],
    );
    let mut edges = std::collections::BTreeSet::new();
    for polygon in &poly.polygons {
        for i in 0..polygon.len() {
            let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
            edges.insert((a.min(b), a.max(b)));
        }
    }
    for (a, b) in edges {
        picture.segment(
            poly.positions[a as usize],
            poly.positions[b as usize],
            INK,
            1.3,
        );
    }
    picture.canvas
}

/// A per-facet scalar on the surface through the [`ramp`] colour map, `lo` → dark, `hi` → yellow;
/// NaN values grey.
pub fn scalar_picture(
    mesh: &TriMesh,
    geometry: &[FacetGeometry],
    value: &[f64],
    (lo, hi): (f64, f64),
    view: View,
    long_side: usize,
) -> Canvas {
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    Picture::facets(mesh, geometry, view, long_side, |t| {
        let v = value[t as usize];
        if v.is_nan() {
            [160, 160, 160]
        } else {
            ramp((v - lo) / span)
        }
    })
    .canvas
}

/// Facets visible at their centroid, greedily spaced at least `spacing` pixels apart on screen, in
/// a deterministic order (a fixed stride permutation of facet ids, so the sample is spread evenly).
fn screen_sample(picture: &Picture, geometry: &[FacetGeometry], spacing: f64) -> Vec<u32> {
    let n = geometry.len();
    if n == 0 {
        return Vec::new();
    }
    let cell = spacing.max(1.0);
    let (w, h) = (picture.canvas.width, picture.canvas.height);
    let (cw, ch) = (
        (w as f64 / cell).ceil() as usize,
        (h as f64 / cell).ceil() as usize,
    );
    let mut taken: Vec<Option<(f64, f64)>> = vec![None; cw * ch];
    let stride = coprime_stride(n);
    let mut out = Vec::new();
    for i in 0..n {
        let f = (i * stride) % n;
        let c = geometry[f].centroid;
        if !picture.visible(c) {
            continue;
        }
        let q = picture.camera().project(c);
        let (gx, gy) = ((q.x / cell) as usize, (q.y / cell) as usize);
        if gx >= cw || gy >= ch {
            continue;
        }
        let mut free = true;
        for y in gy.saturating_sub(1)..(gy + 2).min(ch) {
            for x in gx.saturating_sub(1)..(gx + 2).min(cw) {
                if let Some((px, py)) = taken[y * cw + x]
                    && (px - q.x).hypot(py - q.y) < cell
                {
                    free = false;
                }
            }
        }
        if free && taken[gy * cw + gx].is_none() {
            taken[gy * cw + gx] = Some((q.x, q.y));
            out.push(f as u32);
        }
    }
    out
}

/// A stride near n·0.618 coprime with n, so `i·stride mod n` visits every id once.
fn coprime_stride(n: usize) -> usize {
    let gcd = |mut a: usize, mut b: usize| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let mut s = ((n as f64 * 0.618_033_988_749_895) as usize).max(1);
    while gcd(s, n) != 1 {
        s += 1;
    }
    s
}

/// The bounding box of the vertices used by `triangles` (the unit cube when there are none).
fn bounds(positions: &[DVec3], triangles: &[[u32; 3]]) -> (DVec3, DVec3) {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for t in triangles {
        for &v in t {
            lo = lo.min(positions[v as usize]);
            hi = hi.max(positions[v as usize]);
        }
    }
    if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (DVec3::ZERO, DVec3::ONE)
    }
}

/// The light: from the viewer, raised and to the left, so faces at different angles read apart.
fn light_direction(camera: &Camera) -> DVec3 {
    let (right, up, forward) = camera.view.frame();
    (-forward + 0.45 * up - 0.3 * right).normalize()
}

/// Two-sided Lambert shading with an ambient floor.
fn shade(colour: Rgb, normal: DVec3, light: DVec3) -> Rgb {
    let lambert = normal.dot(light).abs();
    let k = 0.42 + 0.58 * if lambert.is_finite() { lambert } else { 0.0 };
    colour.map(|c| (c as f64 * k).round().clamp(0.0, 255.0) as u8)
}
