//! Per-pixel coverage maps of a decomposition, one set per [`View`]: what the EXR file stores.
//!
//! Each view rasterises the surface ([`rasterize`]) and reads, at every pixel, the quantities of the
//! visible facet f (or of its corners, interpolated barycentrically at the pixel centre). The channel
//! set is fixed ([`CHANNELS`]) and every channel is always present:
//!
//! | channel | type | value at a pixel showing facet f |
//! |---|---|---|
//! | `coverage` | f32 | v(f), the number of placed generators whose covering set holds f |
//! | `generator` | u32 | the generator facet assigned to f by the caller (e.g. [`nearest_covering_generator`]) |
//! | `region` | u32 | the region of f in the partition |
//! | `facet` | u32 | f |
//! | `energy.coverage` | f32 | (v(f) − 1)², f's term of the coverage energy E_v |
//! | `energy.conformity` | f32 | Σ λ_w E_f(w) over f's corners w, λ the barycentrics of the centre |
//! | `deviation` | f32 | the normal deviation of f in degrees |
//! | `metric.aspect` | f32 | ‖u‖ / ‖v‖ of 𝓜_f |
//! | `metric.area` | f32 | 4‖u‖‖v‖ of 𝓜_f (world units²) |
//! | `depth` | f32 | depth of the visible point (world units from the view's near plane) |
//! | `N.X`, `N.Y`, `N.Z` | f32 | the unit facet normal n_f, world frame |
//! | `R`, `G`, `B` | f32 | a linear false-colour preview in [0, 1] |
//!
//! **Missing values.** On background pixels every id channel is `u32::MAX` and every float channel is
//! NaN, but for `R`, `G`, `B` which are 0. A stage that has not run (its [`MapInputs`] field is
//! `None`) gives `u32::MAX` ids or NaN floats on every pixel; so does an input id of `u32::MAX`.
//!
//! **Preview.** The base colour is the region's colour when regions exist, else the coverage colour
//! (`canvas::coverage_colour`: v = 0 red, 1 green, 2 yellow, ≥ 3 orange), else light grey; it is shaded by
//! 0.25 + 0.75 |n_f · d| for the viewing direction d and converted from sRGB to linear.

use super::canvas::{coverage_colour, id_colour};
use super::raster::{FacetBuffer, rasterize};
use super::view::{Camera, View};
use crate::decomposition::DecompositionInput;
use crate::decomposition::blockset::MeshOrder;
use crate::decomposition::candidates::{FloodScratch, covering_set};
use crate::metric::FacetMetric;
use glam::DVec3;
use rayon::prelude::*;

/// The channel names, in the order of [`ViewMaps::channels`].
pub const CHANNELS: [&str; 16] = [
    "coverage",
    "generator",
    "region",
    "facet",
    "energy.coverage",
    "energy.conformity",
    "deviation",
    "metric.aspect",
    "metric.area",
    "depth",
    "N.X",
    "N.Y",
    "N.Z",
    "R",
    "G",
    "B",
];

/// What the maps read. Per-facet slices are indexed by facet id, per-vertex slices by vertex id;
/// each optional field is `None` while its stage has not run.
#[derive(Clone, Copy, Debug)]
pub struct MapInputs<'a> {
    /// Vertex positions.
    pub positions: &'a [DVec3],
    /// Facet corner triples.
    pub triangles: &'a [[u32; 3]],
    /// Unit facet normals n_f.
    pub normals: &'a [DVec3],
    /// v(f) per facet.
    pub coverage: Option<&'a [u32]>,
    /// Generator facet per facet, `u32::MAX` for none.
    pub generator: Option<&'a [u32]>,
    /// Region per facet, `u32::MAX` for none.
    pub region: Option<&'a [u32]>,
    /// E_f(w) per vertex.
    pub vertex_conformity: Option<&'a [f64]>,
    /// Normal deviation per facet, degrees.
    pub deviation_deg: Option<&'a [f64]>,
    /// 𝓜_f per facet.
    pub metric: Option<&'a [FacetMetric]>,
}

impl<'a> MapInputs<'a> {
    /// Inputs with only the geometry: every optional stage `None`.
    pub fn geometry(
        positions: &'a [DVec3],
        triangles: &'a [[u32; 3]],
        normals: &'a [DVec3],
    ) -> Self {
        MapInputs {
            positions,
            triangles,
            normals,
            coverage: None,
            generator: None,
            region: None,
            vertex_conformity: None,
            deviation_deg: None,
            metric: None,
        }
    }
}

/// The samples of one channel, row-major (`y * width + x`).
#[derive(Clone, Debug, PartialEq)]
pub enum ChannelData {
    /// Ids; `u32::MAX` where there is none.
    U32(Vec<u32>),
    /// Measurements; NaN where there is none.
    F32(Vec<f32>),
}

/// One named channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// One of [`CHANNELS`].
    pub name: &'static str,
    /// Its samples.
    pub data: ChannelData,
}

/// Every channel of one view.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewMaps {
    /// The view.
    pub view: View,
    /// Raster width in pixels.
    pub width: usize,
    /// Raster height in pixels.
    pub height: usize,
    /// The channels, in the order of [`CHANNELS`].
    pub channels: Vec<Channel>,
}

impl ViewMaps {
    /// The channel called `name`.
    pub fn channel(&self, name: &str) -> Option<&Channel> {
        self.channels.iter().find(|c| c.name == name)
    }

    /// The u32 samples of channel `name`, if it is an id channel.
    pub fn u32s(&self, name: &str) -> Option<&[u32]> {
        match &self.channel(name)?.data {
            ChannelData::U32(v) => Some(v),
            ChannelData::F32(_) => None,
        }
    }

    /// The f32 samples of channel `name`, if it is a float channel.
    pub fn f32s(&self, name: &str) -> Option<&[f32]> {
        match &self.channel(name)?.data {
            ChannelData::F32(v) => Some(v),
            ChannelData::U32(_) => None,
        }
    }
}

/// The maps of `inputs` seen from each of `views`, the camera fitted to the bounds of the mesh with a
/// long side of `long_side` pixels. An empty mesh gives one 1 × 1 background raster per view.
pub fn coverage_maps(inputs: &MapInputs<'_>, views: &[View], long_side: usize) -> Vec<ViewMaps> {
    let bounds = inputs
        .positions
        .first()
        .map(|&p| {
            inputs
                .positions
                .iter()
                .fold((p, p), |(lo, hi), q| (lo.min(*q), hi.max(*q)))
        })
        .filter(|_| !inputs.triangles.is_empty());
    views
        .iter()
        .map(|&view| {
            let camera = match bounds {
                Some((lo, hi)) => Camera::fit(view, lo, hi, long_side),
                None => Camera::fit(view, DVec3::ZERO, DVec3::ZERO, 1),
            };
            let buffer = rasterize(inputs.positions, inputs.triangles, &camera);
            view_maps(inputs, &buffer)
        })
        .collect()
}

/// The channels of one rasterised view.
pub fn view_maps(inputs: &MapInputs<'_>, buffer: &FacetBuffer) -> ViewMaps {
    let (width, height) = (buffer.width(), buffer.height());
    let facet = &buffer.facet;
    let ids = |source: Option<&[u32]>| -> Vec<u32> {
        match source {
            Some(s) => facet
                .par_iter()
                .map(|&f| if f == u32::MAX { f } else { s[f as usize] })
                .collect(),
            None => vec![u32::MAX; facet.len()],
        }
    };
    let floats = |value: &(dyn Fn(usize) -> f64 + Sync)| -> Vec<f32> {
        facet
            .par_iter()
            .map(|&f| {
                if f == u32::MAX {
                    f32::NAN
                } else {
                    value(f as usize) as f32
                }
            })
            .collect()
    };
    let per_facet = |source: Option<&[f64]>| match source {
        Some(s) => floats(&|f| s[f]),
        None => vec![f32::NAN; facet.len()],
    };
    let nan = || vec![f32::NAN; facet.len()];

    let coverage = inputs
        .coverage
        .map_or_else(nan, |c| floats(&|f| c[f] as f64));
    let energy_coverage = inputs.coverage.map_or_else(nan, |c| {
        floats(&|f| {
            let d = c[f] as f64 - 1.0;
            d * d
        })
    });
    let conformity = match inputs.vertex_conformity {
        Some(e) => (0..facet.len())
            .into_par_iter()
            .map(|i| {
                let (x, y) = (i % width, i / width);
                match buffer.barycentric(inputs.positions, inputs.triangles, x, y) {
                    Some(l) => {
                        let t = inputs.triangles[facet[i] as usize];
                        (0..3).map(|k| l[k] * e[t[k] as usize]).sum::<f64>() as f32
                    }
                    None => f32::NAN,
                }
            })
            .collect(),
        None => nan(),
    };
    let (aspect, area) = match inputs.metric {
        Some(m) => (floats(&|f| m[f].aspect_ratio()), floats(&|f| m[f].area())),
        None => (nan(), nan()),
    };
    let depth: Vec<f32> = buffer.depth.clone();
    let normal = |k: usize| floats(&|f| inputs.normals[f].to_array()[k]);

    let forward = buffer.camera.forward();
    let preview: Vec<[f32; 3]> = facet
        .par_iter()
        .map(|&f| {
            if f == u32::MAX {
                return [0.0; 3];
            }
            let f = f as usize;
            let base = match (inputs.region, inputs.coverage) {
                (Some(r), _) if r[f] != u32::MAX => id_colour(r[f]),
                (Some(_), _) => [128, 128, 128],
                (None, Some(c)) => coverage_colour(c[f]),
                (None, None) => [200, 200, 200],
            };
            let shade = 0.25 + 0.75 * inputs.normals[f].dot(forward).abs().min(1.0);
            base.map(|c| (srgb_to_linear(c) * shade) as f32)
        })
        .collect();
    let component = |k: usize| preview.iter().map(|c| c[k]).collect::<Vec<f32>>();

    let data = [
        ChannelData::F32(coverage),
        ChannelData::U32(ids(inputs.generator)),
        ChannelData::U32(ids(inputs.region)),
        ChannelData::U32(facet.clone()),
        ChannelData::F32(energy_coverage),
        ChannelData::F32(conformity),
        ChannelData::F32(per_facet(inputs.deviation_deg)),
        ChannelData::F32(aspect),
        ChannelData::F32(area),
        ChannelData::F32(depth),
        ChannelData::F32(normal(0)),
        ChannelData::F32(normal(1)),
        ChannelData::F32(normal(2)),
        ChannelData::F32(component(0)),
        ChannelData::F32(component(1)),
        ChannelData::F32(component(2)),
    ];
    ViewMaps {
        view: buffer.camera.view,
        width,
        height,
        channels: CHANNELS
            .iter()
            .zip(data)
            .map(|(&name, data)| Channel { name, data })
            .collect(),
    }
}

/// The sRGB transfer function inverted: an 8-bit sRGB component to linear [0, 1].
pub fn srgb_to_linear(c: u8) -> f64 {
    let s = c as f64 / 255.0;
    if s <= 0.04045 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

/// For each facet f, the generator g (a facet id among `generators`) whose covering set C(g) holds f
/// with the smallest d∞(c(f), Γ(g)) = `metrics[g].linf(c(f))`, ties to the smaller generator id;
/// `u32::MAX` when no generator covers f.
///
/// The covering sets are flooded in parallel (one [`FloodScratch`] per rayon job); the assignment is
/// a minimum over (distance, id) pairs and so independent of the thread count.
pub fn nearest_covering_generator(input: &DecompositionInput<'_>, generators: &[u32]) -> Vec<u32> {
    let n = input.triangles.len();
    let nv = input.positions.len();
    let order = MeshOrder::of(input);
    let sets: Vec<(u32, Vec<(u32, f64)>)> = generators
        .par_iter()
        .map_init(
            || (FloodScratch::new(n, nv), Vec::new()),
            |(scratch, cov), &g| {
                covering_set(input, &order, g, scratch, cov);
                let m = &input.metrics[g as usize];
                let d = cov
                    .iter()
                    .map(|&f| (f, m.linf(input.geometry[f as usize].centroid)))
                    .collect();
                (g, d)
            },
        )
        .collect();
    let mut best: Vec<(f64, u32)> = vec![(f64::INFINITY, u32::MAX); n];
    for (g, set) in &sets {
        for &(f, d) in set {
            let b = &mut best[f as usize];
            if d < b.0 || (d == b.0 && *g < b.1) || b.1 == u32::MAX {
                *b = (d, *g);
            }
        }
    }
    best.into_iter().map(|(_, g)| g).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> (Vec<DVec3>, Vec<[u32; 3]>, Vec<DVec3>) {
        let positions = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
        ];
        let triangles = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let normals = triangles
            .iter()
            .map(|&[a, b, c]: &[u32; 3]| {
                let [a, b, c] = [a, b, c].map(|i| positions[i as usize]);
                (b - a).cross(c - a).normalize()
            })
            .collect();
        (positions, triangles, normals)
    }

    #[test]
    fn channels_follow_the_conventions() {
        let (positions, triangles, normals) = tetra();
        let coverage = vec![0, 1, 2, 1];
        let conformity = vec![1.0, 2.0, 3.0, 4.0];
        let inputs = MapInputs {
            coverage: Some(&coverage),
            vertex_conformity: Some(&conformity),
            ..MapInputs::geometry(&positions, &triangles, &normals)
        };
        let maps = coverage_maps(&inputs, &View::ALL, 48);
        assert_eq!(maps.len(), 7);
        for m in &maps {
            assert_eq!(
                m.channels.iter().map(|c| c.name).collect::<Vec<_>>(),
                CHANNELS
            );
            let facet = m.u32s("facet").unwrap();
            let cov = m.f32s("coverage").unwrap();
            let ec = m.f32s("energy.coverage").unwrap();
            let conf = m.f32s("energy.conformity").unwrap();
            let region = m.u32s("region").unwrap();
            let r = m.f32s("R").unwrap();
            assert!(facet.iter().any(|&f| f != u32::MAX));
            assert!(facet.contains(&u32::MAX));
            for i in 0..facet.len() {
                assert_eq!(region[i], u32::MAX, "no partition yet");
                assert!(m.f32s("deviation").unwrap()[i].is_nan());
                if facet[i] == u32::MAX {
                    assert!(cov[i].is_nan() && conf[i].is_nan());
                    assert!(m.f32s("N.X").unwrap()[i].is_nan());
                    assert_eq!(r[i], 0.0);
                } else {
                    let v = coverage[facet[i] as usize] as f32;
                    assert_eq!(cov[i], v);
                    assert_eq!(ec[i], (v - 1.0) * (v - 1.0));
                    let t = triangles[facet[i] as usize];
                    let lo = t
                        .iter()
                        .map(|&w| conformity[w as usize])
                        .fold(9.0, f64::min);
                    let hi = t
                        .iter()
                        .map(|&w| conformity[w as usize])
                        .fold(0.0, f64::max);
                    assert!(conf[i] as f64 >= lo - 1e-6 && conf[i] as f64 <= hi + 1e-6);
                    assert!((0.0..=1.0).contains(&r[i]));
                }
            }
        }
    }

    #[test]
    fn an_empty_mesh_gives_background() {
        let maps = coverage_maps(&MapInputs::geometry(&[], &[], &[]), &View::ALL, 64);
        assert_eq!(maps.len(), 7);
        assert!(maps.iter().all(|m| m.width == 1 && m.height == 1));
        assert_eq!(maps[0].u32s("facet").unwrap(), &[u32::MAX]);
        assert!(maps[0].f32s("depth").unwrap()[0].is_nan());
    }
}
