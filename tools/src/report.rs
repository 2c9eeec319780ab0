//! The JSON report and the per-facet metric CSV.

use rectmesh::io::IntakeReport;
use rectmesh::metric::{FacetMetric, MetricStats};
use serde::Serialize;
use std::io::Write;

/// The machine-readable report (`--report FILE.json`). Every key is documented in `docs/report.md`.
#[derive(Debug, Serialize)]
pub struct Report {
    pub input: InputReport,
    pub params: ParamsReport,
    pub timings_s: Timings,
    pub metric: MetricSummary,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decomposition: Option<DecompositionSummary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub meshing: Option<MeshingSummary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub output: Option<OutputReport>,
}

/// The `meshing` object: what the partition, extraction and collapse did.
#[derive(Debug, Serialize)]
pub struct MeshingSummary {
    /// β of the collapse (0 when stopped at the partition).
    pub beta: f64,
    /// Regions of the partition (= polygons).
    pub regions: usize,
    pub repairs: rectmesh::meshing::partition::PartitionRepairs,
    pub extraction: rectmesh::meshing::extract::ExtractionStats,
    pub collapse: rectmesh::meshing::collapse::CollapseStats,
    /// What the tolerance refinement split (`rounds`, `splits`).
    pub refine: rectmesh::meshing::refine::RefineStats,
}

/// The `output` object: the quality figures of the polygon mesh and where it was written.
#[derive(Debug, Serialize)]
pub struct OutputReport {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub path: Option<String>,
    #[serde(flatten)]
    pub quality: rectmesh::meshing::quality::OutputQuality,
    pub timings_s: OutputTimings,
}

/// `output.timings_s`: the meshing stage and the whole run, seconds.
#[derive(Debug, Default, Serialize)]
pub struct OutputTimings {
    pub meshing: f64,
    pub total: f64,
}

/// The `decomposition` object of the report.
#[derive(Debug, Serialize)]
pub struct DecompositionSummary {
    pub generators: usize,
    pub candidates: usize,
    /// E_v = Σ_f (v(f) − 1)².
    pub coverage_energy: u64,
    /// E_f, not multiplied by α.
    pub conformity_energy: f64,
    /// E = E_v + α·E_f.
    pub energy: f64,
    /// Facets covered by no generator.
    pub orphan_facets: usize,
    /// Facets covered by two generators or more.
    pub overlap_facets: usize,
    pub operators: rectmesh::decomposition::OperatorCounts,
    /// Operators evaluated exactly after applied ones, per applied operator.
    pub recosted_per_operator: f64,
    /// Lower bounds pushed instead of exact evaluations (lazy re-costing), per applied operator.
    pub bounded_per_operator: f64,
}

/// Writes the energy log: `step,operator,delta,e_coverage,e_conformity`, one row per applied
/// operator, the energies being those after the step.
pub fn write_energy_csv(
    out: &mut dyn Write,
    log: &[rectmesh::decomposition::LogEntry],
) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(out);
    writeln!(w, "step,operator,delta,e_coverage,e_conformity")?;
    for e in log {
        writeln!(
            w,
            "{},{},{},{},{}",
            e.step,
            e.operator.name(),
            e.delta,
            e.coverage_energy,
            e.conformity_energy
        )?;
    }
    w.flush()
}

#[derive(Debug, Serialize)]
pub struct InputReport {
    pub path: String,
    pub format: String,
    /// Facets after repair.
    pub facets: usize,
    /// Facets as read, after triangulation.
    pub facets_in_file: usize,
    pub vertices: usize,
    pub vertices_in_file: usize,
    pub polygons_triangulated: usize,
    pub repairs: rectmesh::io::Repairs,
}

impl InputReport {
    pub fn new(path: String, intake: &IntakeReport, facets: usize, vertices: usize) -> Self {
        InputReport {
            path,
            format: intake.format.clone(),
            facets,
            facets_in_file: intake.facets_in_file,
            vertices,
            vertices_in_file: intake.vertices_in_file,
            polygons_triangulated: intake.polygons_triangulated,
            repairs: intake.repairs,
        }
    }
}

#[derive(Debug, Serialize)]
pub struct ParamsReport {
    pub epsilon_deg: f64,
    pub smooth_normals: bool,
    pub smooth_strength: Option<f64>,
    pub threads: usize,
    pub until: &'static str,
    pub alpha: f64,
    pub seed: u64,
    pub relocate_fraction: f64,
    /// τ_m of the candidate ε-net the candidates were built with, null when every facet is a
    /// candidate.
    pub candidate_net: Option<f64>,
    /// `all` (one candidate per facet), `net` (the ε-net), or `auto` when the run stopped before
    /// the candidates were built.
    pub candidates: &'static str,
    pub beta: f64,
    /// The sliver absorption's area ratio (0: off).
    pub sliver_ratio: f64,
}

#[derive(Debug, Default, Serialize)]
pub struct Timings {
    pub load: f64,
    pub metric: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decomposition: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub meshing: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub write: Option<f64>,
    pub total: f64,
}

/// Distribution summary of a positive quantity.
#[derive(Debug, Serialize)]
pub struct Distribution {
    pub min: f64,
    pub median: f64,
    pub p90: f64,
    pub max: f64,
    pub mean: f64,
}

impl Distribution {
    pub fn of(mut values: Vec<f64>) -> Self {
        values.retain(|v| v.is_finite());
        if values.is_empty() {
            return Distribution {
                min: f64::NAN,
                median: f64::NAN,
                p90: f64::NAN,
                max: f64::NAN,
                mean: f64::NAN,
            };
        }
        values.sort_by(f64::total_cmp);
        let at = |p: f64| values[((values.len() - 1) as f64 * p).round() as usize];
        Distribution {
            min: values[0],
            median: at(0.5),
            p90: at(0.9),
            max: values[values.len() - 1],
            mean: values.iter().sum::<f64>() / values.len() as f64,
        }
    }
}

#[derive(Debug, Serialize)]
pub struct MetricSummary {
    /// |u| / |v| with |u| ≥ |v|.
    pub aspect_ratio: Distribution,
    /// Rectangle area 4|u||v| relative to the mean facet area.
    pub area_in_facets: Distribution,
    pub floods: usize,
    pub shared_facets: usize,
    pub sandwich_facets: usize,
    pub facets_visited: usize,
    pub fallbacks: usize,
}

impl MetricSummary {
    pub fn new(metrics: &[FacetMetric], stats: &MetricStats, mean_facet_area: f64) -> Self {
        MetricSummary {
            aspect_ratio: Distribution::of(metrics.iter().map(FacetMetric::aspect_ratio).collect()),
            area_in_facets: Distribution::of(
                metrics.iter().map(|m| m.area() / mean_facet_area).collect(),
            ),
            floods: stats.floods,
            shared_facets: stats.shared_facets,
            sandwich_facets: stats.sandwich_facets,
            facets_visited: stats.facets_visited,
            fallbacks: stats.fallbacks,
        }
    }
}

/// Writes the metric CSV: one row per facet, `facet` being the facet's index in the file's
/// triangulated face order, then centroid p, unit normal n, rectangle centre Γ = g and the half-axis
/// vectors u and v.
pub fn write_metric_csv(
    out: &mut dyn Write,
    facet_origin: &[u32],
    geometry: &[rectmesh::components::FacetGeometry],
    metrics: &[FacetMetric],
) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(out);
    writeln!(w, "facet,px,py,pz,nx,ny,nz,gx,gy,gz,ux,uy,uz,vx,vy,vz")?;
    for ((origin, g), m) in facet_origin.iter().zip(geometry).zip(metrics) {
        let (p, n) = (g.centroid, g.normal);
        writeln!(
            w,
            "{origin},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            p.x,
            p.y,
            p.z,
            n.x,
            n.y,
            n.z,
            m.center.x,
            m.center.y,
            m.center.z,
            m.u.x,
            m.u.y,
            m.u.z,
            m.v.x,
            m.v.y,
            m.v.z
        )?;
    }
    w.flush()
}

/// Writes one row per output polygon: `polygon,region,generator_facet,corners,area`, the generator
/// facet numbered as in the input file (like the metric CSV), `corners` its non-flat vertices and
/// `area` its Newell area.
pub fn write_polygon_csv(
    out: &mut dyn Write,
    meshing: &rectmesh::meshing::Meshing,
    facet_origin: &[u32],
) -> std::io::Result<()> {
    let flat = rectmesh::meshing::quality::QualityParams::default().flat_tolerance_deg;
    let mut w = std::io::BufWriter::new(out);
    writeln!(w, "polygon,region,generator_facet,corners,area")?;
    for (p, &g) in meshing.partition.region_generator.iter().enumerate() {
        let corners = rectmesh::meshing::quality::interior_angles_deg(&meshing.mesh, p)
            .iter()
            .filter(|a| (*a - 180.0).abs() > flat)
            .count();
        let area = 0.5 * rectmesh::polymesh::newell_vector(meshing.mesh.polygon_points(p)).length();
        writeln!(w, "{p},{p},{},{corners},{area}", facet_origin[g as usize])?;
    }
    w.flush()
}
