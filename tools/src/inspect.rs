//! `rectmesh inspect`: measures any polygon mesh (ours or another tool's) against a reference
//! triangle surface, with the same quality measures as the `output` object of `remesh`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use rectmesh::PolyMesh;
use rectmesh::components::FacetGeometry;
use rectmesh::io::{Format, LoadedMesh, load, load_polygon_mesh};
use rectmesh::meshing::quality::{OutputQuality, QualityParams, output_quality};
use rectmesh::metric::MetricParams;
use rectmesh::topology::Topology;
use serde::Serialize;

use crate::report::InputReport;
use crate::run::{CliError, check_not_input, check_output, write_file};

/// Arguments of `rectmesh inspect`.
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// The polygon mesh to measure (OBJ, OFF, PLY or STL), read as written: faces stay polygons and
    /// nothing is repaired.
    pub polymesh: PathBuf,
    /// The reference triangle surface (repaired on intake as by `remesh`).
    #[arg(long)]
    pub reference: PathBuf,
    /// ε, the normal-deviation tolerance in degrees, in (0, 90).
    #[arg(
        long,
        default_value_t = 15.0,
        value_name = "DEG",
        allow_negative_numbers = true
    )]
    pub epsilon: f64,
    /// Write the JSON report to this file.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// Print the JSON report on stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
}

/// The report of `rectmesh inspect` (keys documented in `docs/report.md`).
#[derive(Debug, Serialize)]
pub struct InspectReport {
    /// The reference surface, as `remesh` reports its input.
    pub input: InputReport,
    /// The polygon mesh file.
    pub polymesh: PolymeshReport,
    /// The thresholds of the measures.
    pub params: InspectParams,
    /// The measures.
    pub output: OutputQuality,
}

/// The `polymesh` object: the measured file as read.
#[derive(Debug, Serialize)]
pub struct PolymeshReport {
    pub path: String,
    pub format: String,
    /// Polygons in the file.
    pub polygons: usize,
    /// Vertices in the file (used or not).
    pub vertices_in_file: usize,
}

/// The `params` object.
#[derive(Debug, Serialize)]
pub struct InspectParams {
    pub epsilon_deg: f64,
    pub flat_tolerance_deg: f64,
    pub right_angle_tolerance_deg: f64,
}

/// Runs `rectmesh inspect`.
pub fn inspect(args: &InspectArgs, quiet: bool) -> Result<(), CliError> {
    MetricParams {
        epsilon_deg: args.epsilon,
        ..MetricParams::default()
    }
    .validate()
    .map_err(|e| CliError::Usage(format!("--epsilon: {e}")))?;
    let inputs = [args.polymesh.as_path(), args.reference.as_path()];
    if let Some(path) = &args.report {
        check_not_input(path, &inputs)?;
        check_output(path)?;
    }

    let LoadedMesh {
        mesh,
        report: intake,
        ..
    } = load(&args.reference)?;
    let format = Format::from_path(&args.polymesh)?;
    let poly = load_polygon_mesh(&args.polymesh)?;
    let topology = Topology::new(&mesh);
    let geometry = FacetGeometry::of_mesh(&mesh, &topology);
    let params = QualityParams {
        epsilon_deg: args.epsilon,
        ..QualityParams::default()
    };
    let output = output_quality(&mesh, &geometry, &poly, None, &params);

    let report = InspectReport {
        input: InputReport::new(
            args.reference.display().to_string(),
            &intake,
            mesh.facet_count(),
            mesh.vertex_count(),
        ),
        polymesh: PolymeshReport {
            path: args.polymesh.display().to_string(),
            format: format.name().to_string(),
            polygons: poly.polygons.len(),
            vertices_in_file: poly.positions.len(),
        },
        params: InspectParams {
            epsilon_deg: params.epsilon_deg,
            flat_tolerance_deg: params.flat_tolerance_deg,
            right_angle_tolerance_deg: params.right_angle_tolerance_deg,
        },
        output,
    };
    let json = serde_json::to_string_pretty(&report).expect("the report serialises");
    if let Some(path) = &args.report {
        write_file(path, &inputs, |w| w.write_all(json.as_bytes()))?;
    }
    if args.json {
        println!("{json}");
    } else if !quiet {
        println!("{}", summary(&report, &poly));
    }
    Ok(())
}

/// The human summary: a few lines, the main figures of the report.
fn summary(report: &InspectReport, poly: &PolyMesh) -> String {
    let q = &report.output;
    // Corner counts in numeric order (the report's keys sort as strings).
    let degrees: BTreeMap<usize, usize> = q
        .degree_histogram
        .iter()
        .filter_map(|(k, &v)| Some((k.parse().ok()?, v)))
        .collect();
    let degrees = degrees
        .iter()
        .map(|(k, v)| format!("{v}×{k}"))
        .collect::<Vec<_>>()
        .join(", ");
    let (a, d) = (&q.aspect_ratio, &q.normal_deviation_deg);
    format!(
        "{} against {} ({} facets): {} polygons, {} vertices ({} in file)\n\
         corners per polygon: {degrees}; near-rectangles {:.1} % ({:.1} % of the area); {} T-junctions\n\
         aspect ratio: median {:.2}, p90 {:.2}, max {:.2}\n\
         normal deviation: mean {:.2}°, p50 {:.2}°, p95 {:.2}°, max {:.2}°; {:.1} % of the area within ε = {}°",
        report.polymesh.path,
        report.input.path,
        report.input.facets,
        q.polygons,
        q.vertices,
        poly.positions.len(),
        100.0 * q.near_rectangles,
        100.0 * q.near_rectangle_area,
        q.t_junctions,
        a.median,
        a.p90,
        a.max,
        d.mean,
        d.p50,
        d.p95,
        d.max,
        100.0 * q.area_fraction_within_epsilon,
        report.params.epsilon_deg,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;
    use rectmesh::io::{write_polygon_mesh, write_tri_mesh};

    /// A 2×1 grid of unit quads in z = 0 written as `quads.obj`, and its triangulation as
    /// `reference.off`.
    fn files(dir: &std::path::Path) -> (PathBuf, PathBuf) {
        let positions: Vec<DVec3> = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [2.0, 1.0, 0.0],
        ]
        .map(DVec3::from_array)
        .to_vec();
        let quads = dir.join("quads.obj");
        write_polygon_mesh(&quads, &positions, &[vec![0, 1, 4, 3], vec![1, 2, 5, 4]]).unwrap();
        let reference = dir.join("reference.off");
        let triangles = vec![[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]];
        write_tri_mesh(
            &reference,
            &rectmesh::TriMesh {
                positions,
                triangles,
            },
        )
        .unwrap();
        (quads, reference)
    }

    fn args(polymesh: PathBuf, reference: PathBuf, report: Option<PathBuf>) -> InspectArgs {
        InspectArgs {
            polymesh,
            reference,
            epsilon: 15.0,
            report,
            json: false,
        }
    }

    #[test]
    fn writes_the_report() {
        let dir = tempfile::tempdir().unwrap();
        let (quads, reference) = files(dir.path());
        let out = dir.path().join("report.json");
        inspect(&args(quads, reference, Some(out.clone())), true).unwrap();
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert_eq!(json["input"]["facets"], 4, "{json}");
        assert_eq!(json["input"]["format"], "off", "{json}");
        assert_eq!(json["polymesh"]["polygons"], 2, "{json}");
        assert_eq!(json["polymesh"]["format"], "obj", "{json}");
        let output = &json["output"];
        assert_eq!(output["polygons"], 2, "{json}");
        assert_eq!(output["vertices"], 6, "{json}");
        assert_eq!(output["degree_histogram"]["4"], 2, "{json}");
        assert_eq!(output["near_rectangles"], 1.0, "{json}");
        assert_eq!(output["normal_deviation_deg"]["max"], 0.0, "{json}");
        assert_eq!(output["area_fraction_within_epsilon"], 1.0, "{json}");
        assert!(
            output.get("region_normal_deviation_deg").is_none(),
            "{json}"
        );
    }

    #[test]
    fn refuses_bad_epsilon_and_overwriting_an_input() {
        let dir = tempfile::tempdir().unwrap();
        let (quads, reference) = files(dir.path());
        let mut bad = args(quads.clone(), reference.clone(), None);
        bad.epsilon = 90.0;
        let error = inspect(&bad, true).unwrap_err();
        assert_eq!(error.exit_code(), 2, "{error}");
        for target in [&quads, &reference] {
            let over = args(quads.clone(), reference.clone(), Some(target.clone()));
            let error = inspect(&over, true).unwrap_err();
            assert_eq!(error.exit_code(), 2, "{error}");
        }
        let missing = args(dir.path().join("missing.obj"), reference, None);
        assert_eq!(inspect(&missing, true).unwrap_err().exit_code(), 3);
    }
}
