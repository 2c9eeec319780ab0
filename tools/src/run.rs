//! The commands.

use crate::report::{
    DecompositionSummary, InputReport, MeshingSummary, MetricSummary, OutputReport, OutputTimings,
    ParamsReport, Report, Timings, write_energy_csv, write_metric_csv, write_polygon_csv,
};
use crate::visuals::Visuals;
use crate::{RemeshArgs, ShapeArgs, Until};
use rectmesh::PolyMesh;
use rectmesh::components::{FacetGeometry, FacetId};
use rectmesh::decomposition::{
    CandidateSelection, DecompositionInput, DecompositionParams, EnergyParams,
};
use rectmesh::io::{IntakeReport, LoadedMesh, MeshError, write_atomically, write_tri_mesh};
use rectmesh::meshing::MeshingParams;
use rectmesh::meshing::partition::PartitionParams;
use rectmesh::meshing::quality::{QualityParams, output_quality};
use rectmesh::metric::MetricParams;
use rectmesh::render::maps::nearest_covering_generator;
use rectmesh::shapes::{Shape, ShapeParams, generate};
use rectmesh::smoothing::SmoothingParams;
use rectmesh_systems::metric::MetricReport;
use rectmesh_systems::{EventSink, Params, Session, SessionError, Stage};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A failed command, with the exit code it maps to.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Input(#[from] MeshError),
    #[error(transparent)]
    Session(#[from] SessionError),
    #[error("cannot write {path}: {source}")]
    Output {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl CliError {
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Usage(_) | CliError::Session(SessionError::InvalidEpsilon(_)) => 2,
            CliError::Input(MeshError::Write { .. }) | CliError::Output { .. } => 4,
            CliError::Input(_) | CliError::Session(_) => 3,
        }
    }
}

/// Refuses an output path that is one of the input files.
pub(crate) fn check_not_input(output: &Path, inputs: &[&Path]) -> Result<(), CliError> {
    let Ok(out) = output.canonicalize() else {
        return Ok(());
    };
    for input in inputs {
        if input.canonicalize().is_ok_and(|i| i == out) {
            return Err(CliError::Usage(format!(
                "refusing to overwrite the input {} with an output",
                input.display()
            )));
        }
    }
    Ok(())
}

/// Fails with the error a later write of `path` would give (missing or read-only folder, a
/// directory in its place), without touching `path`.
pub(crate) fn check_output(path: &Path) -> Result<(), CliError> {
    rectmesh::io::check_writable(path).map_err(|source| CliError::Output {
        path: path.into(),
        source,
    })
}

/// Fails with the error a later `create_dir_all(dir)` and write into it would give, creating
/// nothing: an existing `dir` must be a writable folder; otherwise its nearest existing ancestor.
pub(crate) fn check_folder(dir: &Path) -> Result<(), CliError> {
    let not_folder = |path: &Path| CliError::Output {
        path: path.into(),
        source: std::io::Error::new(std::io::ErrorKind::NotADirectory, "not a folder"),
    };
    let mut missing = None;
    for at in dir.ancestors() {
        let at = if at.as_os_str().is_empty() {
            Path::new(".")
        } else {
            at
        };
        if at.exists() {
            if !at.is_dir() {
                return Err(not_folder(at));
            }
            // A probe beside the first missing folder (which cannot exist), or inside `dir`.
            let probe = missing.map_or_else(
                || at.join("input-iso.png"),
                |name: &std::ffi::OsStr| at.join(name),
            );
            return check_output(&probe);
        }
        missing = at.file_name();
    }
    Ok(())
}

/// Writes `path` atomically, refusing to overwrite any of `inputs`.
pub(crate) fn write_file(
    path: &Path,
    inputs: &[&Path],
    write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<(), CliError> {
    check_not_input(path, inputs)?;
    write_atomically(path, write).map_err(|source| CliError::Output {
        path: path.into(),
        source,
    })
}

/// What one remeshing run produced, for the report and the summary.
struct RunOutcome {
    report: Report,
    csv: Vec<u8>,
    energy_csv: Vec<u8>,
    /// The polygon mesh, when the run reached the partition.
    mesh: Option<PolyMesh>,
    polygon_csv: Vec<u8>,
    /// What the maps and pictures show, when they were asked for.
    visuals: Option<Visuals>,
}

struct RunInput {
    loaded: LoadedMesh,
    label: String,
    epsilon_deg: f64,
    smoothing: Option<SmoothingParams>,
    threads: Option<usize>,
    until: Until,
    decomposition: DecompositionParams,
    load_seconds: f64,
    quiet: bool,
    started: Instant,
    want_csv: bool,
    want_visuals: bool,
    meshing: MeshingParams,
}

fn run_pipeline(run: RunInput) -> Result<RunOutcome, CliError> {
    let params = Params {
        metric: MetricParams {
            epsilon_deg: run.epsilon_deg,
            ..Params::default().metric
        },
        smoothing: run.smoothing,
        threads: run.threads,
        decomposition: run.decomposition,
        meshing: run.meshing,
        until: match run.until {
            Until::Metric => Stage::Metric,
            Until::Decomposition => Stage::Decomposition,
            Until::Partition => Stage::Partition,
            Until::Mesh => Stage::Mesh,
        },
        ..Params::default()
    };
    let LoadedMesh {
        mesh,
        facet_origin,
        report: intake,
    } = run.loaded;
    let (facets, vertices) = (mesh.facet_count(), mesh.vertex_count());
    let mut session = Session::new(mesh, params)?;
    let (tx, rx) = crossbeam::channel::unbounded();
    session.world_mut().insert_resource(EventSink(Some(tx)));
    let bar = crate::progress::spawn(rx, run.quiet);
    session.run();
    session.world_mut().insert_resource(EventSink(None));
    let _ = bar.join();

    let metrics = session.metrics();
    let metric_report = *session.world().resource::<MetricReport>();
    let geometry = facet_geometry(&mut session);
    // Output deviation is measured against the input's own normals, smoothed or not: the
    // session's geometry unless the normals were smoothed.
    let reference = match run.smoothing {
        Some(_) => {
            let surface = session.surface();
            FacetGeometry::of_mesh(&surface.mesh, &surface.topology)
        }
        None => geometry.clone(),
    };
    let mean_area = geometry.iter().map(|g| g.area).sum::<f64>() / geometry.len().max(1) as f64;
    let threads = session
        .world()
        .resource::<rectmesh_systems::EnginePool>()
        .0
        .current_num_threads();
    let mut csv = Vec::new();
    if run.want_csv {
        write_metric_csv(&mut csv, &facet_origin, &geometry, &metrics).map_err(|source| {
            CliError::Output {
                path: "metric CSV".into(),
                source,
            }
        })?;
    }
    let mut energy_csv = Vec::new();
    let decomposition = session.decomposition().greedy.as_ref().map(|g| {
        let coverage = g.coverage();
        let counts = g.counts();
        let applied = (counts.add + counts.delete + counts.relocate).max(1);
        write_energy_csv(&mut energy_csv, g.log()).expect("writing to memory succeeds");
        DecompositionSummary {
            generators: g.generators().len(),
            candidates: g.candidates().len(),
            coverage_energy: g.coverage_energy(),
            conformity_energy: g.conformity_energy(),
            energy: g.energy(),
            orphan_facets: coverage.iter().filter(|&&v| v == 0).count(),
            overlap_facets: coverage.iter().filter(|&&v| v >= 2).count(),
            operators: counts,
            recosted_per_operator: g.recosted_after_fill() as f64 / applied as f64,
            bounded_per_operator: g.bounded_after_fill() as f64 / applied as f64,
        }
    });
    let decomposition_seconds = decomposition
        .as_ref()
        .map(|_| session.decomposition().seconds);
    let meshing_seconds = session.meshing().seconds;
    let mut polygon_csv = Vec::new();
    let (meshing, output, poly) = match session.meshing().meshing.as_ref() {
        Some(m) if run.until >= Until::Partition => {
            let surface = session.surface();
            let quality = output_quality(
                &surface.mesh,
                &reference,
                &m.mesh,
                Some(&m.partition.region_of_facet),
                &QualityParams {
                    epsilon_deg: run.epsilon_deg,
                    ..QualityParams::default()
                },
            );
            write_polygon_csv(&mut polygon_csv, m, &facet_origin)
                .expect("writing to memory succeeds");
            let summary = MeshingSummary {
                beta: if run.until == Until::Mesh {
                    run.meshing.beta
                } else {
                    0.0
                },
                regions: m.partition.region_count(),
                repairs: m.partition.repairs,
                extraction: m.extraction.stats,
                collapse: m.collapse,
                refine: m.refine,
            };
            let output = OutputReport {
                path: None,
                quality,
                timings_s: OutputTimings {
                    meshing: meshing_seconds,
                    total: 0.0,
                },
            };
            (Some(summary), Some(output), Some(m.mesh.clone()))
        }
        _ => (None, None, None),
    };
    let visuals = run.want_visuals.then(|| {
        visuals_of(
            &session,
            &geometry,
            &reference,
            &metrics,
            run.epsilon_deg,
            run.decomposition.energy.alpha,
        )
    });
    // The selection the candidates were built with (Auto resolved), else the one asked for.
    let built_selection = session
        .decomposition()
        .greedy
        .as_ref()
        .map_or(run.decomposition.candidates, |g| g.params().candidates);
    let report = Report {
        input: InputReport::new(run.label, &intake, facets, vertices),
        params: ParamsReport {
            epsilon_deg: run.epsilon_deg,
            smooth_normals: run.smoothing.is_some(),
            smooth_strength: run.smoothing.map(|s| s.strength),
            threads,
            until: match run.until {
                Until::Metric => "metric",
                Until::Decomposition => "decomposition",
                Until::Partition => "partition",
                Until::Mesh => "mesh",
            },
            beta: run.meshing.beta,
            sliver_ratio: run.meshing.partition.sliver_ratio,
            alpha: run.decomposition.energy.alpha,
            seed: run.decomposition.seed,
            relocate_fraction: run.decomposition.relocate_fraction,
            candidate_net: match built_selection {
                CandidateSelection::Net {
                    metric_tolerance, ..
                } => Some(metric_tolerance),
                CandidateSelection::All | CandidateSelection::Auto => None,
            },
            candidates: match built_selection {
                CandidateSelection::Net { .. } => "net",
                CandidateSelection::All => "all",
                CandidateSelection::Auto => "auto",
            },
        },
        timings_s: Timings {
            load: run.load_seconds,
            metric: metric_report.seconds,
            decomposition: decomposition_seconds,
            meshing: meshing.as_ref().map(|_| meshing_seconds),
            write: None,
            total: run.started.elapsed().as_secs_f64(),
        },
        metric: MetricSummary::new(&metrics, &metric_report.stats, mean_area),
        decomposition,
        meshing,
        output,
    };
    Ok(RunOutcome {
        report,
        csv,
        energy_csv,
        mesh: poly,
        polygon_csv,
        visuals,
    })
}

/// Gathers what the maps and pictures show from a finished session.
fn visuals_of(
    session: &Session,
    geometry: &[FacetGeometry],
    reference: &[FacetGeometry],
    metrics: &[rectmesh::metric::FacetMetric],
    epsilon_deg: f64,
    alpha: f64,
) -> Visuals {
    let surface = session.surface();
    let mut visuals = Visuals {
        mesh: surface.mesh.clone(),
        metrics: metrics.to_vec(),
        alpha,
        epsilon_deg,
        ..Visuals::default()
    };
    if let Some(greedy) = session.decomposition().greedy.as_ref() {
        let input = DecompositionInput::new(
            &surface.mesh,
            geometry,
            metrics,
            &surface.topology,
            MetricParams {
                epsilon_deg,
                ..MetricParams::default()
            }
            .cos_epsilon(),
        );
        // Generators are candidate ids; the maps and pictures name them by their facet.
        let generators: Vec<u32> = greedy.generator_facets();
        visuals.nearest_generator = Some(nearest_covering_generator(&input, &generators));
        visuals.generators = Some(generators);
        visuals.coverage = Some(greedy.coverage().to_vec());
        visuals.vertex_conformity = Some(greedy.vertex_energies().to_vec());
        visuals.log = greedy.log().to_vec();
    }
    if let Some(m) = session.meshing().meshing.as_ref() {
        let normals: Vec<glam::DVec3> = (0..m.mesh.polygons.len())
            .map(|p| m.mesh.newell_normal(p))
            .collect();
        visuals.deviation_deg = Some(
            reference
                .iter()
                .zip(&m.partition.region_of_facet)
                .map(|(g, &r)| {
                    let n = normals[r as usize];
                    if n == glam::DVec3::ZERO {
                        f64::NAN
                    } else {
                        g.normal.dot(n).clamp(-1.0, 1.0).acos().to_degrees()
                    }
                })
                .collect(),
        );
        visuals.region_of_facet = Some(m.partition.region_of_facet.clone());
        visuals.polymesh = Some(m.mesh.clone());
    }
    visuals.geometry = reference.to_vec();
    visuals
}

/// Stamps the total time, at the end of the run, into the report's timings.
fn finish_timings(report: &mut Report, started: Instant) {
    let total = started.elapsed().as_secs_f64();
    report.timings_s.total = total;
    if let Some(o) = report.output.as_mut() {
        o.timings_s.total = total;
    }
}

fn facet_geometry(session: &mut Session) -> Vec<FacetGeometry> {
    let world = session.world_mut();
    let mut q = world.query::<(&FacetId, &FacetGeometry)>();
    let mut chunks = q
        .contiguous_iter(world)
        .expect("facet components are dense");
    chunks.next().map(|(_, g)| g.to_vec()).unwrap_or_default()
}

fn summary(report: &Report) -> String {
    let m = &report.metric;
    let decomposition = report.decomposition.as_ref().map_or(String::new(), |d| {
        format!(
            "\ndecomposition in {:.2} s: {} generators of {} candidates ({}), E_v = {}, E_f = {:.3}, {} orphan and {} overlap facets; operators: {} add, {} delete, {} relocate",
            report.timings_s.decomposition.unwrap_or(0.0),
            d.generators,
            d.candidates,
            match report.params.candidate_net {
                Some(tau) => format!("an ε-net of tolerance {tau}"),
                None => "all facets, identical ones merged".to_string(),
            },
            d.coverage_energy,
            d.conformity_energy,
            d.orphan_facets,
            d.overlap_facets,
            d.operators.add,
            d.operators.delete,
            d.operators.relocate
        )
    });
    let metric = format!(
        "{}: {} facets ({} in file), {} vertices; metric at ε = {}° in {:.2} s: aspect ratio median {:.2}, max {:.1}; {} floods for {} facets",
        report.input.path,
        report.input.facets,
        report.input.facets_in_file,
        report.input.vertices,
        report.params.epsilon_deg,
        report.timings_s.metric,
        m.aspect_ratio.median,
        m.aspect_ratio.max,
        m.floods,
        report.input.facets,
    );
    let output = report.output.as_ref().map_or(String::new(), |o| {
        let q = &o.quality;
        format!(
            "\nmesh in {:.2} s: {} polygons, {} vertices, {:.0}% near-rectangles ({:.0}% of the area), {} T-junctions; normal deviation mean {:.1}°, p95 {:.1}°, {:.1}% of the area within ε{}",
            o.timings_s.meshing,
            q.polygons,
            q.vertices,
            100.0 * q.near_rectangles,
            100.0 * q.near_rectangle_area,
            q.t_junctions,
            q.normal_deviation_deg.mean,
            q.normal_deviation_deg.p95,
            100.0 * q.area_fraction_within_epsilon,
            o.path.as_ref().map_or(String::new(), |p| format!(" → {p}")),
        )
    });
    metric + &decomposition + &output
}

fn smoothing_of(enabled: bool, strength: f64) -> Result<Option<SmoothingParams>, CliError> {
    if !enabled {
        return Ok(None);
    }
    if !(strength > 0.0 && strength <= 1.0) {
        return Err(CliError::Usage(format!(
            "--smooth-strength must lie in (0, 1], got {strength}"
        )));
    }
    Ok(Some(SmoothingParams {
        strength,
        ..SmoothingParams::default()
    }))
}

fn decomposition_of(
    alpha: f64,
    seed: u64,
    fraction: f64,
    net: Option<f64>,
    all_candidates: bool,
    epsilon_deg: f64,
) -> Result<DecompositionParams, CliError> {
    if let Some(tau) = net
        && !(tau.is_finite() && tau >= 0.0)
    {
        return Err(CliError::Usage(format!(
            "--candidate-net must be a finite number ≥ 0, got {tau}"
        )));
    }
    if !(alpha.is_finite() && alpha >= 0.0) {
        return Err(CliError::Usage(format!(
            "--alpha must be a finite number ≥ 0, got {alpha}"
        )));
    }
    if !(0.0..=1.0).contains(&fraction) {
        return Err(CliError::Usage(format!(
            "--relocate-fraction must lie in [0, 1], got {fraction}"
        )));
    }
    Ok(DecompositionParams {
        energy: EnergyParams {
            alpha,
            ..EnergyParams::default()
        },
        relocate_fraction: fraction,
        seed,
        candidates: match (net, all_candidates) {
            (Some(metric_tolerance), _) => CandidateSelection::Net {
                metric_tolerance,
                normal_tolerance_deg: epsilon_deg / 3.0,
            },
            (None, true) => CandidateSelection::All,
            (None, false) => CandidateSelection::Auto,
        },
        ..DecompositionParams::default()
    })
}

fn check_epsilon(epsilon: f64) -> Result<(), CliError> {
    MetricParams {
        epsilon_deg: epsilon,
        ..MetricParams::default()
    }
    .validate()
    .map_err(|e| CliError::Usage(format!("--epsilon: {e}")))
}

fn check_threads(threads: Option<usize>) -> Result<(), CliError> {
    match threads {
        Some(0) => Err(CliError::Usage("--threads must be at least 1".into())),
        _ => Ok(()),
    }
}

pub fn remesh(args: &RemeshArgs, quiet: bool) -> Result<(), CliError> {
    let started = Instant::now();
    check_epsilon(args.epsilon)?;
    check_threads(args.threads)?;
    let smoothing = smoothing_of(args.smooth_normals, args.smooth_strength)?;
    let decomposition = decomposition_of(
        args.alpha,
        args.seed,
        args.relocate_fraction,
        args.candidate_net,
        args.all_candidates,
        args.epsilon,
    )?;
    if args.energy_csv.is_some() && args.until == Until::Metric {
        return Err(CliError::Usage(
            "--energy-csv needs --until decomposition".into(),
        ));
    }
    if !(0.0..1.0).contains(&args.beta) {
        return Err(CliError::Usage(format!(
            "--beta must lie in [0, 1), got {}",
            args.beta
        )));
    }
    if !(0.0..=1.0).contains(&args.sliver_ratio) {
        return Err(CliError::Usage(format!(
            "--sliver-ratio must lie in [0, 1], got {}",
            args.sliver_ratio
        )));
    }
    let meshes = args.until >= Until::Partition;
    if !meshes && (args.output.is_some() || args.polygon_csv.is_some()) {
        return Err(CliError::Usage(
            "-o and --polygon-csv need --until partition or mesh".into(),
        ));
    }
    if meshes
        && args.output.is_none()
        && args.report.is_none()
        && !args.json
        && args.exr.is_none()
        && args.png_dir.is_none()
    {
        return Err(CliError::Usage(
            "remesh needs -o OUT (or --report FILE, --json, --exr FILE or --png-dir DIR)".into(),
        ));
    }
    if let Some(out) = &args.output {
        rectmesh::io::Format::from_path(out).map_err(|_| {
            CliError::Usage(format!(
                "-o {}: the output extension must be .obj, .off, .ply or .stl",
                out.display()
            ))
        })?;
    }
    if !(16..=8192).contains(&args.image_size) {
        return Err(CliError::Usage(format!(
            "--image-size must lie in 16..=8192, got {}",
            args.image_size
        )));
    }
    // No output over the input, and every output file writable: found now, not after the work.
    let files = [
        &args.report,
        &args.metric_csv,
        &args.energy_csv,
        &args.output,
        &args.polygon_csv,
        &args.exr,
    ];
    for out in files.into_iter().chain([&args.png_dir]).flatten() {
        check_not_input(out, &[&args.input])?;
    }
    // Files inside a --png-dir that does not exist yet are written after the pictures make it.
    let pending = args.png_dir.as_ref().filter(|d| !d.exists());
    for out in files.into_iter().flatten() {
        if !pending.is_some_and(|d| out.starts_with(d)) {
            check_output(out)?;
        }
    }
    if let Some(dir) = &args.png_dir {
        check_folder(dir)?;
    }
    let loaded = rectmesh::io::load(&args.input)?;
    let load_seconds = started.elapsed().as_secs_f64();
    let outcome = run_pipeline(RunInput {
        loaded,
        label: args.input.display().to_string(),
        epsilon_deg: args.epsilon,
        smoothing,
        threads: args.threads,
        until: args.until,
        decomposition,
        load_seconds,
        quiet,
        started,
        want_csv: args.metric_csv.is_some(),
        want_visuals: args.exr.is_some() || args.png_dir.is_some(),
        meshing: MeshingParams {
            beta: args.beta,
            partition: PartitionParams {
                sliver_ratio: args.sliver_ratio,
                ..PartitionParams::default()
            },
            ..MeshingParams::default()
        },
    })?;
    let mut outcome = outcome;
    if let (Some(path), Some(mesh)) = (&args.output, &outcome.mesh) {
        check_not_input(path, &[&args.input])?;
        let t = Instant::now();
        rectmesh::io::write_polygon_mesh(path, &mesh.positions, &mesh.polygons)?;
        outcome.report.timings_s.write = Some(t.elapsed().as_secs_f64());
        if let Some(o) = outcome.report.output.as_mut() {
            o.path = Some(path.display().to_string());
        }
    }
    finish_timings(&mut outcome.report, started);
    if let Some(path) = &args.polygon_csv {
        write_file(path, &[&args.input], |w| w.write_all(&outcome.polygon_csv))?;
    }
    if let Some(path) = &args.metric_csv {
        write_file(path, &[&args.input], |w| w.write_all(&outcome.csv))?;
    }
    if let Some(path) = &args.energy_csv {
        write_file(path, &[&args.input], |w| w.write_all(&outcome.energy_csv))?;
    }
    if let Some(visuals) = &outcome.visuals {
        if let Some(path) = &args.exr {
            let bar = crate::progress::spinner("writing the EXR maps", quiet);
            let written = crate::visuals::write_exr(visuals, path, args.image_size, &[&args.input]);
            crate::progress::done(bar);
            written?;
        }
        if let Some(dir) = &args.png_dir {
            let bar = crate::progress::spinner("drawing the pictures and plots", quiet);
            let written = crate::visuals::write_pngs(visuals, dir, &[&args.input]);
            crate::progress::done(bar);
            written?;
        }
    }
    let json = serde_json::to_string_pretty(&outcome.report).expect("the report serialises");
    if let Some(path) = &args.report {
        write_file(path, &[&args.input], |w| w.write_all(json.as_bytes()))?;
    }
    if args.json {
        println!("{json}");
    } else if !quiet {
        println!("{}", summary(&outcome.report));
    }
    Ok(())
}

pub fn shape(args: &ShapeArgs, quiet: bool) -> Result<(), CliError> {
    let shape = Shape::from_name(&args.name).ok_or_else(|| {
        let names: Vec<&str> = Shape::ALL.iter().map(|s| s.name()).collect();
        CliError::Usage(format!(
            "unknown shape {:?}; expected one of: {}",
            args.name,
            names.join(", ")
        ))
    })?;
    if args.resolution == 0 || args.resolution > 4096 {
        return Err(CliError::Usage(format!(
            "--resolution must lie in 1..=4096, got {}",
            args.resolution
        )));
    }
    if !(0.0..=0.45).contains(&args.jitter) {
        return Err(CliError::Usage(format!(
            "--jitter must lie in [0, 0.45], got {}",
            args.jitter
        )));
    }
    let mesh = generate(
        shape,
        &ShapeParams {
            resolution: args.resolution,
            jitter: args.jitter,
            seed: args.seed,
        },
    );
    write_tri_mesh(&args.output, &mesh)?;
    if !quiet {
        println!(
            "{}: {} {} facets, {} vertices",
            args.output.display(),
            shape.name(),
            mesh.facet_count(),
            mesh.vertex_count()
        );
    }
    Ok(())
}

/// `rectmesh` with no arguments: the whole method on the built-in CAD-like part, outputs in
/// `./rectmesh-out/`.
pub fn default_job(quiet: bool) -> Result<(), CliError> {
    let started = Instant::now();
    let dir = PathBuf::from("rectmesh-out");
    std::fs::create_dir_all(&dir).map_err(|source| CliError::Output {
        path: dir.clone(),
        source,
    })?;
    let shape = Shape::CadPart;
    let mesh = generate(shape, &ShapeParams::default());
    let input_path = dir.join("input-cad-part.obj");
    write_tri_mesh(&input_path, &mesh)?;
    let facets = mesh.facet_count();
    let loaded = LoadedMesh {
        facet_origin: (0..facets as u32).collect(),
        report: IntakeReport {
            format: "built-in".into(),
            facets_in_file: facets,
            vertices_in_file: mesh.vertex_count(),
            polygons_triangulated: 0,
            repairs: Default::default(),
        },
        mesh,
    };
    let outcome = run_pipeline(RunInput {
        loaded,
        label: format!("built-in {}", shape.name()),
        epsilon_deg: 15.0,
        smoothing: None,
        threads: None,
        until: Until::Mesh,
        decomposition: DecompositionParams::default(),
        load_seconds: started.elapsed().as_secs_f64(),
        quiet,
        started,
        want_csv: true,
        want_visuals: true,
        meshing: MeshingParams::default(),
    })?;
    let mut outcome = outcome;
    let mesh_path = dir.join("remeshed-cad-part.obj");
    let polygon_path = dir.join("polygons.csv");
    if let Some(mesh) = &outcome.mesh {
        rectmesh::io::write_polygon_mesh(&mesh_path, &mesh.positions, &mesh.polygons)?;
        if let Some(o) = outcome.report.output.as_mut() {
            o.path = Some(mesh_path.display().to_string());
        }
    }
    finish_timings(&mut outcome.report, started);
    write_file(&polygon_path, &[], |w| w.write_all(&outcome.polygon_csv))?;
    let report_path = dir.join("report.json");
    let csv_path = dir.join("metric.csv");
    let energy_path = dir.join("energy.csv");
    let json = serde_json::to_string_pretty(&outcome.report).expect("the report serialises");
    write_file(&report_path, &[], |w| w.write_all(json.as_bytes()))?;
    write_file(&csv_path, &[], |w| w.write_all(&outcome.csv))?;
    write_file(&energy_path, &[], |w| w.write_all(&outcome.energy_csv))?;
    let exr_path = dir.join("maps.exr");
    let mut pictures = Vec::new();
    if let Some(visuals) = &outcome.visuals {
        let bar = crate::progress::spinner("writing the EXR maps, pictures and plots", quiet);
        let written = crate::visuals::write_exr(visuals, &exr_path, 1024, &[])
            .and_then(|()| crate::visuals::write_pngs(visuals, &dir, &[]));
        crate::progress::done(bar);
        pictures = written?;
    }
    if !quiet {
        println!("{}", summary(&outcome.report));
        println!("wrote:");
        for (path, what) in [
            (&input_path, "the input triangle mesh"),
            (&mesh_path, "the remeshed polygon mesh"),
            (&polygon_path, "one row per polygon (CSV)"),
            (&report_path, "the JSON report"),
            (&csv_path, "the per-facet metric (CSV)"),
            (&energy_path, "the energy log of the decomposition (CSV)"),
            (
                &exr_path,
                "EXR maps of seven views (coverage, ids, energies, normals)",
            ),
        ] {
            println!("  {:<32} {what}", path.display());
        }
        for (path, what) in &pictures {
            println!("  {:<32} {what}", path.display());
        }
    }
    Ok(())
}
