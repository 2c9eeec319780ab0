//! What `--exr` and `--png-dir` write: the EXR maps of the seven views, the pictures of every stage
//! reached and the plots, all from the data of one finished run.

use crate::run::{CliError, write_file};
use rectmesh::PolyMesh;
use rectmesh::components::FacetGeometry;
use rectmesh::decomposition::LogEntry;
use rectmesh::mesh::TriMesh;
use rectmesh::metric::FacetMetric;
use rectmesh::render::maps::{MapInputs, coverage_maps};
use rectmesh::render::{Canvas, View, pictures, plot};
use std::path::{Path, PathBuf};

/// Pixels on the long side of the pictures (the EXR maps take theirs from `--image-size`).
const PICTURE_SIZE: usize = 900;
/// Plot size, pixels.
const PLOT_SIZE: (usize, usize) = (900, 560);

/// The data of a finished run that the maps and pictures show; `None` for stages not reached.
#[derive(Debug, Default)]
pub struct Visuals {
    pub mesh: TriMesh,
    /// The input's own facet normals (not smoothed), centroids and areas.
    pub geometry: Vec<FacetGeometry>,
    pub metrics: Vec<FacetMetric>,
    pub coverage: Option<Vec<u32>>,
    pub generators: Option<Vec<u32>>,
    /// Per facet, the covering generator nearest in its own metric (u32::MAX: none).
    pub nearest_generator: Option<Vec<u32>>,
    pub vertex_conformity: Option<Vec<f64>>,
    pub log: Vec<LogEntry>,
    pub alpha: f64,
    pub region_of_facet: Option<Vec<u32>>,
    /// Per facet, degrees between its normal and its region's polygon normal.
    pub deviation_deg: Option<Vec<f64>>,
    pub polymesh: Option<PolyMesh>,
    pub epsilon_deg: f64,
}

/// Writes the EXR maps of every view to `path`, `size` pixels on the long side.
pub fn write_exr(
    visuals: &Visuals,
    path: &Path,
    size: usize,
    inputs: &[&Path],
) -> Result<(), CliError> {
    let normals: Vec<glam::DVec3> = visuals.geometry.iter().map(|g| g.normal).collect();
    let maps = coverage_maps(
        &MapInputs {
            positions: &visuals.mesh.positions,
            triangles: &visuals.mesh.triangles,
            normals: &normals,
            coverage: visuals.coverage.as_deref(),
            generator: visuals.nearest_generator.as_deref(),
            region: visuals.region_of_facet.as_deref(),
            vertex_conformity: visuals.vertex_conformity.as_deref(),
            deviation_deg: visuals.deviation_deg.as_deref(),
            metric: Some(&visuals.metrics),
        },
        &View::ALL,
        size,
    );
    write_file(path, inputs, |w| {
        rectmesh::render::exr_maps::write_exr(maps, w)
    })
}

/// One file of `--png-dir`.
enum Picture {
    Png(Canvas),
    Svg(String),
}

/// Writes the pictures of every stage reached and the plots into `dir`; returns the files written
/// with what each shows.
pub fn write_pngs(
    visuals: &Visuals,
    dir: &Path,
    inputs: &[&Path],
) -> Result<Vec<(PathBuf, &'static str)>, CliError> {
    std::fs::create_dir_all(dir).map_err(|source| CliError::Output {
        path: dir.into(),
        source,
    })?;
    let v = visuals;
    let (view, size, spacing) = (View::Iso, PICTURE_SIZE, 18.0);
    let (w, h) = PLOT_SIZE;
    let mut files: Vec<(&str, &'static str, Picture)> = vec![
        (
            "input-iso.png",
            "the input surface, shaded",
            Picture::Png(pictures::input_picture(&v.mesh, &v.geometry, view, size)),
        ),
        (
            "metric-iso.png",
            "the metric rectangles on a sample of facets",
            Picture::Png(pictures::metric_picture(
                &v.mesh,
                &v.geometry,
                &v.metrics,
                view,
                size,
                spacing,
            )),
        ),
        (
            "plot-shift-vectors.png",
            "shift vectors from facet centroids to rectangle centres",
            Picture::Png(pictures::shift_picture(
                &v.mesh,
                &v.geometry,
                &v.metrics,
                view,
                size,
                spacing,
            )),
        ),
    ];
    if let (Some(coverage), Some(generators)) = (&v.coverage, &v.generators) {
        files.push((
            "decomposition-iso.png",
            "coverage colours and the generators' rectangles",
            Picture::Png(pictures::decomposition_picture(
                &v.mesh,
                &v.geometry,
                &v.metrics,
                coverage,
                generators,
                view,
                size,
            )),
        ));
        files.push((
            "plot-energy.png",
            "the energy against applied operators",
            Picture::Png(plot::energy_plot(&v.log, v.alpha, w, h)),
        ));
        files.push((
            "plot-energy.svg",
            "the energy plot as SVG",
            Picture::Svg(plot::energy_plot_svg(&v.log, v.alpha, w, h)),
        ));
    }
    if let Some(regions) = &v.region_of_facet {
        files.push((
            "partition-iso.png",
            "the partition into regions",
            Picture::Png(pictures::partition_picture(
                &v.mesh,
                &v.geometry,
                regions,
                view,
                size,
            )),
        ));
    }
    if let Some(poly) = &v.polymesh {
        files.push((
            "mesh-iso.png",
            "the polygon mesh",
            Picture::Png(pictures::polymesh_picture(poly, view, size)),
        ));
    }
    if let Some(deviation) = &v.deviation_deg {
        let weight: Vec<f64> = v.geometry.iter().map(|g| g.area).collect();
        files.push((
            "plot-deviation.png",
            "the distribution of normal deviation, ε marked",
            Picture::Png(plot::deviation_histogram(
                deviation,
                &weight,
                v.epsilon_deg,
                w,
                h,
            )),
        ));
        files.push((
            "plot-deviation.svg",
            "the deviation histogram as SVG",
            Picture::Svg(plot::deviation_histogram_svg(
                deviation,
                &weight,
                v.epsilon_deg,
                w,
                h,
            )),
        ));
    }
    let mut written = Vec::new();
    for (name, what, picture) in files {
        let path = dir.join(name);
        write_file(&path, inputs, |out| match &picture {
            Picture::Png(canvas) => canvas.write_png(out),
            Picture::Svg(text) => out.write_all(text.as_bytes()),
        })?;
        written.push((path, what));
    }
    Ok(written)
}
