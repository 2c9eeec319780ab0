//! The command line as a user's script sees it: exit codes, outputs, report keys, CSV rows.

#[path = "../../tests/common/mod.rs"]
mod common;

use std::path::Path;
use std::process::{Command, Output};

fn rectmesh(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rectmesh"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the program runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn help_has_examples() {
    let dir = tempfile::tempdir().unwrap();
    let o = rectmesh(&["--help"], dir.path());
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("Examples:") && text.contains("rectmesh remesh"),
        "{text}"
    );
    let o = rectmesh(&["remesh", "--help"], dir.path());
    assert!(String::from_utf8_lossy(&o.stdout).contains("--epsilon"));
}

#[test]
fn shape_then_remesh_writes_report_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let o = rectmesh(
        &["shape", "box", "--resolution", "4", "-o", "box.off"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = rectmesh(
        &[
            "remesh",
            "box.off",
            "--until",
            "metric",
            "--report",
            "r.json",
            "--metric-csv",
            "m.csv",
            "--quiet",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.is_empty(), "--quiet prints nothing");
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("r.json")).unwrap()).unwrap();
    let facets = report["input"]["facets"].as_u64().unwrap();
    // The 2 × 1.5 × 1 box at resolution 4 has 4 × 3 × 2 cells along its axes.
    assert_eq!(
        facets,
        4 * (4 * 3 + 3 * 2 + 2 * 4),
        "a grid of split quads per face"
    );
    for key in ["facets_in_file", "vertices", "repairs"] {
        assert!(!report["input"][key].is_null(), "input.{key}");
    }
    assert_eq!(report["params"]["epsilon_deg"].as_f64(), Some(15.0));
    for key in ["load", "metric"] {
        assert!(
            report["timings_s"][key].as_f64().unwrap() >= 0.0,
            "timings_s.{key}"
        );
    }
    let median = report["metric"]["aspect_ratio"]["median"].as_f64().unwrap();
    let max = report["metric"]["aspect_ratio"]["max"].as_f64().unwrap();
    assert!(
        (1.0..=2.0 + 1e-9).contains(&median) && max <= 2.0 + 1e-9,
        "box faces have aspect ≤ 2"
    );
    let csv = std::fs::read_to_string(dir.path().join("m.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("facet,px,py,pz,nx,ny,nz,gx,gy,gz,ux,uy,uz,vx,vy,vz")
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len() as u64, facets);
    assert!(rows.iter().all(|r| r.split(',').count() == 16));
}

#[test]
fn bad_epsilon_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    rectmesh(
        &["shape", "sphere", "--resolution", "4", "-o", "s.obj"],
        dir.path(),
    );
    for eps in ["0", "90", "-3", "120"] {
        let o = rectmesh(
            &["remesh", "s.obj", "--until", "metric", "--epsilon", eps],
            dir.path(),
        );
        assert_eq!(o.status.code(), Some(2), "ε = {eps}: {}", stderr(&o));
        assert!(stderr(&o).contains("epsilon"), "{}", stderr(&o));
    }
}

#[test]
fn missing_and_malformed_inputs_are_refused_with_their_names() {
    let dir = tempfile::tempdir().unwrap();
    let o = rectmesh(&["remesh", "nope.off", "--until", "metric"], dir.path());
    assert_eq!(o.status.code(), Some(3));
    assert!(stderr(&o).contains("nope.off"), "{}", stderr(&o));
    std::fs::write(
        dir.path().join("bad.off"),
        "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
    )
    .unwrap();
    let o = rectmesh(&["remesh", "bad.off", "--until", "metric"], dir.path());
    assert_eq!(o.status.code(), Some(3));
    assert!(
        stderr(&o).contains("bad.off") && stderr(&o).contains('7'),
        "{}",
        stderr(&o)
    );
    std::fs::write(dir.path().join("mesh.xyz"), "1 2 3\n").unwrap();
    let o = rectmesh(&["remesh", "mesh.xyz", "--until", "metric"], dir.path());
    assert_eq!(o.status.code(), Some(3));
    assert!(!stderr(&o).contains("panicked"));
}

#[test]
fn never_overwrites_the_input() {
    let dir = tempfile::tempdir().unwrap();
    rectmesh(
        &["shape", "box", "--resolution", "2", "-o", "b.off"],
        dir.path(),
    );
    let before = std::fs::read(dir.path().join("b.off")).unwrap();
    let o = rectmesh(
        &["remesh", "b.off", "--until", "metric", "--report", "b.off"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read(dir.path().join("b.off")).unwrap(), before);
}

#[test]
fn no_arguments_runs_the_default_job() {
    let dir = tempfile::tempdir().unwrap();
    let o = rectmesh(&[], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    for file in [
        "report.json",
        "metric.csv",
        "energy.csv",
        "remeshed-cad-part.obj",
        "polygons.csv",
        "maps.exr",
        "input-iso.png",
        "metric-iso.png",
        "decomposition-iso.png",
        "partition-iso.png",
        "mesh-iso.png",
        "plot-energy.png",
        "plot-deviation.png",
        "plot-shift-vectors.png",
    ] {
        assert!(
            dir.path().join("rectmesh-out").join(file).is_file(),
            "{file} written"
        );
        assert!(out.contains(file), "the summary names {file}: {out}");
    }
}

#[test]
fn every_shared_mesh_passes_the_metric_stage() {
    let dir = tempfile::tempdir().unwrap();
    for path in common::all_mesh_paths()
        .into_iter()
        .filter(|p| !p.ends_with("amo.off"))
    {
        let o = rectmesh(
            &[
                "remesh",
                path.to_str().unwrap(),
                "--until",
                "metric",
                "--json",
            ],
            dir.path(),
        );
        assert!(o.status.success(), "{}: {}", path.display(), stderr(&o));
        let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(report["input"]["facets"].as_u64().unwrap() > 0);
    }
}

#[test]
fn decomposition_report_and_energy_log() {
    let dir = tempfile::tempdir().unwrap();
    rectmesh(
        &["shape", "box", "--resolution", "3", "-o", "box.obj"],
        dir.path(),
    );
    let o = rectmesh(
        &[
            "remesh",
            "box.obj",
            "--until",
            "decomposition",
            "--alpha",
            "0.5",
            "--seed",
            "4",
            "--relocate-fraction",
            "0.3",
            "--energy-csv",
            "e.csv",
            "--report",
            "r.json",
            "--quiet",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("r.json")).unwrap()).unwrap();
    assert_eq!(r["params"]["alpha"].as_f64(), Some(0.5));
    assert_eq!(r["params"]["seed"].as_u64(), Some(4));
    assert_eq!(r["params"]["relocate_fraction"].as_f64(), Some(0.3));
    assert!(r["timings_s"]["decomposition"].as_f64().unwrap() >= 0.0);
    let d = &r["decomposition"];
    assert_eq!(
        d["generators"].as_u64(),
        Some(6),
        "one generator per box face"
    );
    assert_eq!(d["coverage_energy"].as_u64(), Some(0));
    assert_eq!(d["orphan_facets"].as_u64(), Some(0));
    assert_eq!(d["overlap_facets"].as_u64(), Some(0));
    assert!(d["conformity_energy"].as_f64().is_some());
    let ops = &d["operators"];
    let applied: u64 = ["add", "delete", "relocate"]
        .iter()
        .map(|k| ops[*k].as_u64().unwrap())
        .sum();
    let csv = std::fs::read_to_string(dir.path().join("e.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("step,operator,delta,e_coverage,e_conformity")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len() as u64, applied);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row[0], (i + 1).to_string());
        assert!(["add", "delete", "relocate"].contains(&row[1]));
        assert!(
            row[2].parse::<f64>().unwrap() < 0.0,
            "every applied operator lowers E"
        );
    }
    let last = rows.last().unwrap();
    assert_eq!(last[3], "0", "E_v after the last step");
    assert!(r["params"]["candidate_net"].is_null());
    assert_eq!(
        r["params"]["candidates"].as_str(),
        Some("all"),
        "a small mesh keeps one candidate per facet by default"
    );
    assert!(d["bounded_per_operator"].as_f64().unwrap() >= 0.0);

    // The candidate ε-net: recorded in the report, still one generator per face.
    let o = rectmesh(
        &[
            "remesh",
            "box.obj",
            "--until",
            "decomposition",
            "--candidate-net",
            "0.2",
            "--report",
            "net.json",
            "--quiet",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let r = read_json(&dir.path().join("net.json"));
    assert_eq!(r["params"]["candidate_net"].as_f64(), Some(0.2));
    assert_eq!(r["params"]["candidates"].as_str(), Some("net"));
    assert_eq!(r["decomposition"]["generators"].as_u64(), Some(6));
    assert!(
        r["decomposition"]["candidates"].as_u64().unwrap() <= d["candidates"].as_u64().unwrap()
    );

    // One candidate per facet and a net at once: a usage error.
    let o = rectmesh(
        &[
            "remesh",
            "box.obj",
            "--candidate-net",
            "0.2",
            "--all-candidates",
            "-o",
            "both.obj",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!dir.path().join("both.obj").exists());
}

#[test]
fn energy_csv_needs_the_decomposition() {
    let dir = tempfile::tempdir().unwrap();
    rectmesh(
        &["shape", "box", "--resolution", "2", "-o", "b.obj"],
        dir.path(),
    );
    let o = rectmesh(
        &[
            "remesh",
            "b.obj",
            "--until",
            "metric",
            "--energy-csv",
            "e.csv",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    let o = rectmesh(
        &[
            "remesh",
            "b.obj",
            "--until",
            "decomposition",
            "--alpha",
            "-1",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    let o = rectmesh(&["remesh", "b.obj", "--candidate-net", "-0.5"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--candidate-net"), "{}", stderr(&o));
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn remesh_writes_the_polygon_mesh_and_inspect_reproduces_its_figures() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert!(
        rectmesh(&["shape", "cad-part", "-o", "part.obj"], d)
            .status
            .success()
    );
    let o = rectmesh(
        &[
            "remesh",
            "part.obj",
            "-o",
            "quads.obj",
            "--report",
            "r.json",
            "--polygon-csv",
            "p.csv",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = String::from_utf8_lossy(&o.stdout);
    assert!(summary.contains("polygons"), "{summary}");
    assert!(
        summary.contains("candidates (all facets, identical ones merged)"),
        "the summary says how the candidates were chosen: {summary}"
    );
    let report = read_json(&d.join("r.json"));
    let out = &report["output"];
    for key in [
        "polygons",
        "vertices",
        "degree_histogram",
        "near_rectangles",
        "near_rectangle_area",
        "t_junctions",
        "aspect_ratio",
        "normal_deviation_deg",
        "area_fraction_within_epsilon",
        "region_normal_deviation_deg",
        "region_area_fraction_within_epsilon",
    ] {
        assert!(!out[key].is_null(), "output.{key} missing: {out}");
    }
    assert!(out["timings_s"]["meshing"].as_f64().unwrap() >= 0.0);
    assert!(out["timings_s"]["total"].as_f64().unwrap() > 0.0);
    let polygons = out["polygons"].as_u64().unwrap();
    let csv = std::fs::read_to_string(d.join("p.csv")).unwrap();
    assert_eq!(
        csv.lines().next(),
        Some("polygon,region,generator_facet,corners,area")
    );
    assert_eq!(csv.lines().count() as u64, polygons + 1);
    let faces = std::fs::read_to_string(d.join("quads.obj"))
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("f "))
        .count();
    assert_eq!(faces as u64, polygons);

    let o = rectmesh(
        &[
            "inspect",
            "quads.obj",
            "--reference",
            "part.obj",
            "--report",
            "i.json",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let inspected = read_json(&d.join("i.json"));
    let theirs = &inspected["output"];
    // Every non-region figure agrees within 1e-6.
    fn close(a: &serde_json::Value, b: &serde_json::Value, path: &str) {
        match (a, b) {
            (serde_json::Value::Object(x), serde_json::Value::Object(y)) => {
                for (k, v) in x {
                    close(v, &y[k], &format!("{path}.{k}"));
                }
            }
            (serde_json::Value::Number(x), serde_json::Value::Number(y)) => {
                let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
                assert!((x - y).abs() <= 1e-6, "{path}: {x} vs {y}");
            }
            _ => assert_eq!(a, b, "{path}"),
        }
    }
    for key in [
        "polygons",
        "vertices",
        "degree_histogram",
        "near_rectangles",
        "near_rectangle_area",
        "t_junctions",
        "aspect_ratio",
        "normal_deviation_deg",
        "area_fraction_within_epsilon",
    ] {
        close(&out[key], &theirs[key], key);
    }
}

#[test]
fn remesh_output_rules() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert!(
        rectmesh(&["shape", "box", "-o", "box.obj"], d)
            .status
            .success()
    );
    // Box: six quads on eight vertices.
    let o = rectmesh(&["remesh", "box.obj", "-o", "out.off", "--quiet"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let off = std::fs::read_to_string(d.join("out.off")).unwrap();
    let counts: Vec<&str> = off.lines().nth(1).unwrap().split_whitespace().collect();
    assert_eq!(&counts[..2], &["8", "6"], "{off}");
    // Never over the input, β in range, -o only with a mesh stage, a mesh stage needs an output.
    for (args, code) in [
        (&["remesh", "box.obj", "-o", "box.obj"][..], 2),
        (
            &["remesh", "box.obj", "-o", "x.obj", "--beta", "1.5"][..],
            2,
        ),
        (
            &["remesh", "box.obj", "-o", "x.obj", "--sliver-ratio", "-0.1"][..],
            2,
        ),
        (
            &["remesh", "box.obj", "-o", "x.obj", "--until", "metric"][..],
            2,
        ),
        (&["remesh", "box.obj"][..], 2),
        (&["remesh", "box.obj", "-o", "x.xyz"][..], 2),
    ] {
        let o = rectmesh(args, d);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {}", stderr(&o));
    }
    assert!(d.join("box.obj").exists() && !d.join("x.obj").exists());
    // An output that cannot be written fails before any work (exit code 4, the path named), so
    // nothing else is written either.
    std::fs::create_dir(d.join("a-folder.obj")).unwrap();
    for args in [
        &[
            "remesh",
            "box.obj",
            "-o",
            "ok.obj",
            "--report",
            "missing/r.json",
        ][..],
        &[
            "remesh",
            "box.obj",
            "-o",
            "missing/x.obj",
            "--report",
            "ok.json",
        ][..],
        &[
            "remesh",
            "box.obj",
            "-o",
            "a-folder.obj",
            "--report",
            "ok.json",
        ][..],
    ] {
        let o = rectmesh(args, d);
        assert_eq!(o.status.code(), Some(4), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("missing") || stderr(&o).contains("a-folder"),
            "{}",
            stderr(&o)
        );
        assert!(!d.join("ok.obj").exists() && !d.join("ok.json").exists());
    }
    let o = rectmesh(
        &[
            "inspect",
            "out.off",
            "--reference",
            "box.obj",
            "--report",
            "missing/r.json",
        ],
        d,
    );
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    // A path ending with a separator would fail at the write's rename: refused up front too.
    let o = rectmesh(
        &["remesh", "box.obj", "-o", "ok.obj", "--report", "ok.json/"],
        d,
    );
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    assert!(!d.join("ok.obj").exists());
    // A failed run creates no --png-dir; a report may go into the one the pictures create.
    let o = rectmesh(
        &["remesh", "no-such.obj", "--png-dir", "pics", "-o", "ok.obj"],
        d,
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(!d.join("pics").exists());
    let o = rectmesh(
        &[
            "remesh",
            "box.obj",
            "--png-dir",
            "pics",
            "--report",
            "pics/r.json",
            "--quiet",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("pics/r.json").exists() && d.join("pics/mesh-iso.png").exists());
    // --until partition stops before the collapse.
    let o = rectmesh(
        &[
            "remesh",
            "box.obj",
            "--until",
            "partition",
            "--json",
            "--quiet",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["params"]["until"], "partition");
    assert_eq!(report["meshing"]["collapse"]["collapsed"], 0);
    assert_eq!(report["output"]["polygons"], 6);
    // The sliver absorption's ratio is reported; a box has no slivers to absorb.
    assert_eq!(report["params"]["sliver_ratio"].as_f64(), Some(0.1));
    assert_eq!(report["meshing"]["repairs"]["absorbed"], 0);
}

/// The layer names and each layer's channel names of an EXR file.
fn exr_layers(path: &Path) -> Vec<(String, Vec<String>)> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_file(path)
        .unwrap();
    image
        .layer_data
        .iter()
        .map(|layer| {
            (
                layer
                    .attributes
                    .layer_name
                    .as_ref()
                    .map(|n| n.to_string())
                    .unwrap_or_default(),
                layer
                    .channel_data
                    .list
                    .iter()
                    .map(|c| c.name.to_string())
                    .collect(),
            )
        })
        .collect()
}

/// Width and height of a PNG file, and the share of its pixels that are not white.
fn png_facts(path: &Path) -> (u32, u32, f64) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buffer).unwrap();
    let pixels = buffer[..info.buffer_size()].chunks(3);
    let n = (info.width * info.height) as f64;
    let inked = pixels.filter(|p| p != &[255, 255, 255]).count() as f64;
    (info.width, info.height, inked / n)
}

#[test]
fn exr_maps_and_pictures_of_every_stage() {
    let dir = tempfile::tempdir().unwrap();
    let o = rectmesh(
        &["shape", "box", "--resolution", "4", "-o", "box.off"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = rectmesh(
        &[
            "remesh",
            "box.off",
            "-o",
            "quads.obj",
            "--exr",
            "maps.exr",
            "--image-size",
            "96",
            "--png-dir",
            "pictures",
            "--quiet",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let layers = exr_layers(&dir.path().join("maps.exr"));
    let names: Vec<&str> = layers.iter().map(|(n, _)| n.as_str()).collect();
    for view in ["front", "back", "left", "right", "top", "bottom", "iso"] {
        assert!(names.contains(&view), "part {view} in {names:?}");
    }
    for (name, channels) in &layers {
        for channel in rectmesh::render::maps::CHANNELS {
            assert!(
                channels.iter().any(|c| c == channel),
                "{name} has {channel}: {channels:?}"
            );
        }
    }
    for picture in [
        "input-iso.png",
        "metric-iso.png",
        "decomposition-iso.png",
        "partition-iso.png",
        "mesh-iso.png",
        "plot-shift-vectors.png",
        "plot-energy.png",
        "plot-deviation.png",
    ] {
        let (w, h, inked) = png_facts(&dir.path().join("pictures").join(picture));
        assert!(w > 0 && h > 0, "{picture}");
        // Surface pictures fill much of the frame; plots are lines and text on white.
        let least = if picture.starts_with("plot-") && picture != "plot-shift-vectors.png" {
            0.01
        } else {
            0.1
        };
        assert!(inked > least, "{picture}: {inked:.2} of the pixels drawn");
    }
    for svg in ["plot-energy.svg", "plot-deviation.svg"] {
        let text = std::fs::read_to_string(dir.path().join("pictures").join(svg)).unwrap();
        assert!(
            text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
            "{svg}"
        );
    }
    // --until metric still writes every channel and the pictures it can.
    let o = rectmesh(
        &[
            "remesh",
            "box.off",
            "--until",
            "metric",
            "--exr",
            "metric.exr",
            "--image-size",
            "64",
            "--png-dir",
            "early",
            "--quiet",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(exr_layers(&dir.path().join("metric.exr")).len(), 7);
    assert!(dir.path().join("early/metric-iso.png").is_file());
    assert!(!dir.path().join("early/mesh-iso.png").exists());
}
