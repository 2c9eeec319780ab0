//! `rectmesh`: anisotropic polygonal surface remeshing from the command line.
//!
//! Exit codes: 0 success; 2 usage error (bad flags or values); 3 the input mesh was refused;
//! 4 an output could not be written; 1 anything else.

mod inspect;
mod progress;
mod report;
mod run;
mod visuals;

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

const EXAMPLES: &str = "\
Examples:
  rectmesh                                   remesh the built-in CAD-like part into ./rectmesh-out/
  rectmesh remesh part.obj -o part-quads.obj --report report.json
  rectmesh remesh part.obj -o out.obj --exr maps.exr --png-dir pictures/
  rectmesh remesh scan.ply -o out.ply --epsilon 10 --beta 0.25 --threads 2 --quiet
  rectmesh inspect other-tool.obj --reference part.obj --report theirs.json
  rectmesh remesh part.obj --until metric --report report.json --metric-csv metric.csv
  rectmesh remesh part.obj --until decomposition --alpha 0.5 --energy-csv energy.csv
  rectmesh remesh scan.ply --until metric --epsilon 10 --smooth-normals --threads 2
  rectmesh shape torus --resolution 48 -o torus.off
  rectmesh shape box --jitter 0.3 -o box.obj";

/// Anisotropic polygonal surface remeshing with a rectangular metric (Pellenard, Morvan, Alliez).
///
/// With no command, runs every stage built so far on the built-in CAD-like part and writes the
/// results into ./rectmesh-out/.
#[derive(Debug, Parser)]
#[command(name = "rectmesh", version, after_help = EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Print nothing but errors.
    #[arg(long, short, global = true)]
    quiet: bool,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Remesh a triangle mesh (OBJ, OFF, PLY or STL).
    #[command(after_help = EXAMPLES)]
    Remesh(Box<RemeshArgs>),
    /// Measure any polygon mesh against a reference triangle surface (the `output` figures of
    /// `remesh`), to compare remeshers on equal terms.
    #[command(after_help = EXAMPLES)]
    Inspect(inspect::InspectArgs),
    /// Write a built-in shape as a triangle mesh.
    #[command(after_help = EXAMPLES)]
    Shape(ShapeArgs),
}

/// The stage after which `remesh` stops.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, ValueEnum)]
enum Until {
    /// The per-facet anisotropic rectangular metric (paper §3).
    Metric,
    /// Greedy generator placement (paper §4).
    Decomposition,
    /// The discrete Voronoi partition and its polygon mesh, without the short-edge collapse.
    Partition,
    /// The whole method (the default).
    Mesh,
}

#[derive(Debug, clap::Args)]
struct RemeshArgs {
    /// The input triangle mesh.
    input: PathBuf,
    /// The output polygon mesh (.obj, .off or .ply; never the input).
    #[arg(short, long, value_name = "OUT")]
    output: Option<PathBuf>,
    /// Stop after this stage.
    #[arg(long, value_enum, default_value_t = Until::Mesh)]
    until: Until,
    /// β: collapse polygon edges shorter than β in the local metric (unit: the rectangle's
    /// half-side), in [0, 1).
    #[arg(
        long,
        default_value_t = 0.25,
        value_name = "B",
        allow_negative_numbers = true
    )]
    beta: f64,
    /// Sliver absorption: a region at most R times the area of a neighbour whose metric normal is
    /// within ε of all its facets joins that neighbour (fewer tiny polygons and T-junctions, the
    /// tolerance kept), in [0, 1]; 0 disables.
    #[arg(
        long,
        default_value_t = rectmesh::meshing::partition::PartitionParams::default().sliver_ratio,
        value_name = "R",
        allow_negative_numbers = true
    )]
    sliver_ratio: f64,
    /// Write one row per output polygon (`polygon,region,generator_facet,corners,area`) here.
    #[arg(long, value_name = "FILE.csv")]
    polygon_csv: Option<PathBuf>,
    /// Write EXR maps of the input seen from seven views (front, back, left, right, top, bottom,
    /// iso; one part each): coverage, generator, region and facet ids, energies, normal deviation,
    /// metric size and aspect, depth, normals, a false-colour preview. See docs/exr.md.
    #[arg(long, value_name = "FILE.exr")]
    exr: Option<PathBuf>,
    /// Pixels on the long side of each EXR view.
    #[arg(long, default_value_t = 1024, value_name = "N")]
    image_size: usize,
    /// Write PNG pictures of every stage reached (isometric view) and plots (plot-*.png, plus
    /// SVG twins) into this folder.
    #[arg(long, value_name = "DIR")]
    png_dir: Option<PathBuf>,
    /// ε, the normal-deviation tolerance in degrees, in (0, 90).
    #[arg(
        long,
        default_value_t = 15.0,
        value_name = "DEG",
        allow_negative_numbers = true
    )]
    epsilon: f64,
    /// Smooth facet normals (feature-preserving) before the metric, for noisy scans.
    #[arg(long)]
    smooth_normals: bool,
    /// Strength of the normal smoothing, in (0, 1].
    #[arg(
        long,
        default_value_t = 1.0,
        value_name = "S",
        requires = "smooth_normals"
    )]
    smooth_strength: f64,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Write the JSON report here.
    #[arg(long, value_name = "FILE.json")]
    report: Option<PathBuf>,
    /// Write the per-facet metric as CSV here.
    #[arg(long, value_name = "FILE.csv")]
    metric_csv: Option<PathBuf>,
    /// α, the weight of conformity against coverage in the decomposition energy.
    #[arg(
        long,
        default_value_t = 0.5,
        value_name = "A",
        allow_negative_numbers = true
    )]
    alpha: f64,
    /// Seed of the relocation samples.
    #[arg(long, default_value_t = 1, value_name = "S")]
    seed: u64,
    /// Fraction of the candidates covered by a generator tried as its relocation targets, in [0, 1].
    #[arg(
        long,
        default_value_t = 0.2,
        value_name = "F",
        allow_negative_numbers = true
    )]
    relocate_fraction: f64,
    /// Select candidate generators by a metric ε-net of tolerance TAU (metric units, e.g. 0.2)
    /// instead of one per facet: near-lossless, much faster on smooth surfaces with large
    /// rectangles (docs/decisions/0006-lazy-bounds-and-candidate-net.md). By default the net
    /// (TAU 0.5) is taken only where one candidate per facet would be too much work
    /// (docs/decisions/0010-automatic-candidate-net.md).
    #[arg(
        long,
        value_name = "TAU",
        allow_negative_numbers = true,
        conflicts_with = "all_candidates"
    )]
    candidate_net: Option<f64>,
    /// One candidate generator per facet whatever the work (the paper's candidate set).
    #[arg(long)]
    all_candidates: bool,
    /// Write the energy log (one row per applied operator) as CSV here.
    #[arg(long, value_name = "FILE.csv")]
    energy_csv: Option<PathBuf>,
    /// Print the JSON report on standard output instead of the human summary.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, clap::Args)]
struct ShapeArgs {
    /// The shape: box, cylinder, capped-cylinder, torus, capsule, ellipsoid, sphere, cone, saddle,
    /// cad-part, plane-with-hole, strip.
    name: String,
    /// Tessellation resolution (segments along the main circumference or side).
    #[arg(long, default_value_t = 32, value_name = "N")]
    resolution: u32,
    /// Irregular tessellation: vertex jitter as a fraction of the local edge length, in [0, 0.45].
    #[arg(long, default_value_t = 0.0, value_name = "J")]
    jitter: f64,
    /// Seed of the jitter.
    #[arg(long, default_value_t = 1, value_name = "S")]
    seed: u64,
    /// Output mesh (.obj, .off, .ply or .stl).
    #[arg(short, long, value_name = "FILE")]
    output: PathBuf,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => run::default_job(cli.quiet),
        Some(Command::Remesh(args)) => run::remesh(&args, cli.quiet),
        Some(Command::Shape(args)) => run::shape(&args, cli.quiet),
        Some(Command::Inspect(args)) => inspect::inspect(&args, cli.quiet),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rectmesh: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
