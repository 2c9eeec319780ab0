//! The EXR coverage maps of a converged box, written to memory and read back with the exr crate.

mod common;

use common::Prepared;
use exr::prelude::*;
use rectmesh::decomposition::{DecompositionParams, Greedy};
use rectmesh::render::View;
use rectmesh::render::exr_maps::write_exr;
use rectmesh::render::maps::{CHANNELS, MapInputs, coverage_maps, nearest_covering_generator};
use rectmesh::shapes::{Shape, ShapeParams, generate};
use std::collections::{BTreeMap, BTreeSet};
use std::io::Cursor;

/// One read-back part: its size and its channels by stored name.
struct Part {
    width: usize,
    height: usize,
    channels: BTreeMap<String, FlatSamples>,
}

fn read_parts(bytes: Vec<u8>) -> BTreeMap<String, Part> {
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_buffered(Cursor::new(bytes))
        .expect("readable EXR");
    image
        .layer_data
        .into_iter()
        .map(|layer| {
            let name = layer
                .attributes
                .layer_name
                .as_ref()
                .expect("every part is named")
                .to_string();
            let channels = layer
                .channel_data
                .list
                .into_iter()
                .map(|c| (c.name.to_string(), c.sample_data))
                .collect();
            (
                name,
                Part {
                    width: layer.size.0,
                    height: layer.size.1,
                    channels,
                },
            )
        })
        .collect()
}

fn u32s(part: &Part, name: &str) -> Vec<u32> {
    match &part.channels[name] {
        FlatSamples::U32(v) => v.clone(),
        other => panic!("{name} is not u32: {:?}", other.len()),
    }
}

fn f32s(part: &Part, name: &str) -> Vec<f32> {
    match &part.channels[name] {
        FlatSamples::F32(v) => v.clone(),
        other => panic!("{name} is not f32: {:?}", other.len()),
    }
}

#[test]
fn a_converged_box_round_trips_through_exr() {
    let mesh = generate(
        Shape::Box,
        &ShapeParams {
            resolution: 4,
            jitter: 0.0,
            seed: 3,
        },
    );
    let p = Prepared::new(mesh, 15.0, 2);
    let input = p.input();
    let mut greedy = Greedy::new(&input, DecompositionParams::default());
    greedy.run(&input);
    let generators: Vec<u32> = greedy.generator_facets();
    assert_eq!(generators.len(), 6);
    let assigned = nearest_covering_generator(&input, &generators);
    assert!(assigned.iter().all(|g| generators.contains(g)));
    let serial = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| nearest_covering_generator(&input, &generators));
    assert_eq!(serial, assigned, "independent of the thread count");
    let normals: Vec<_> = p.geometry.iter().map(|g| g.normal).collect();
    let deviation = vec![0.0; p.mesh.facet_count()];
    let inputs = MapInputs {
        coverage: Some(greedy.coverage()),
        generator: Some(&assigned),
        region: None,
        vertex_conformity: Some(greedy.vertex_energies()),
        deviation_deg: Some(&deviation),
        metric: Some(&p.metrics),
        ..MapInputs::geometry(&p.mesh.positions, &p.mesh.triangles, &normals)
    };
    let maps = coverage_maps(&inputs, &View::ALL, 160);
    let mut bytes = Vec::new();
    write_exr(maps, &mut bytes).unwrap();
    // The headers store the plain channel names (the part name is a separate `name` attribute), and
    // the reader returns them as stored, without a `front.` prefix.
    let holds = |needle: &[u8]| bytes.windows(needle.len()).any(|w| w == needle);
    assert!(holds(b"energy.conformity\0") && holds(b"front\0"));
    assert!(!holds(b"front.coverage") && !holds(b"iso.N.X"));
    let parts = read_parts(bytes);

    // Seven parts named after the views, each with exactly the documented channels, unprefixed.
    let names: BTreeSet<&str> = parts.keys().map(String::as_str).collect();
    assert_eq!(names, View::ALL.iter().map(|v| v.name()).collect());
    let expected: BTreeSet<&str> = CHANNELS.into_iter().collect();
    for (name, part) in &parts {
        let stored: BTreeSet<&str> = part.channels.keys().map(String::as_str).collect();
        assert_eq!(stored, expected, "channels of part {name}");
        assert_eq!(part.width.max(part.height), 160);
        for samples in part.channels.values() {
            assert_eq!(samples.len(), part.width * part.height);
        }
    }

    let mut axis_generators = BTreeSet::new();
    for view in View::ALL {
        let part = &parts[view.name()];
        let facet = u32s(part, "facet");
        let generator = u32s(part, "generator");
        let region = u32s(part, "region");
        let coverage = f32s(part, "coverage");
        let n = ["N.X", "N.Y", "N.Z"].map(|c| f32s(part, c));
        let floats: Vec<(&str, Vec<f32>)> = CHANNELS
            .iter()
            .filter(|c| matches!(part.channels[**c], FlatSamples::F32(_)))
            .map(|&c| (c, f32s(part, c)))
            .collect();
        assert_eq!(floats.len(), 13, "every channel but the three ids is f32");
        let covered = facet.iter().filter(|&&f| f != u32::MAX).count();
        assert!(covered > facet.len() / 4, "{view:?} shows the box");
        assert!(covered < facet.len(), "{view:?} has background");
        for i in 0..facet.len() {
            assert_eq!(region[i], u32::MAX, "no partition: no region anywhere");
            if facet[i] == u32::MAX {
                assert_eq!(generator[i], u32::MAX);
                for (name, values) in &floats {
                    if !matches!(*name, "R" | "G" | "B") {
                        assert!(values[i].is_nan(), "background {name} at {i}");
                    }
                }
            } else {
                let f = facet[i] as usize;
                assert_eq!(coverage[i], 1.0, "converged box: v(f) = 1");
                assert_eq!(generator[i], assigned[f]);
                let normal = p.geometry[f].normal;
                for (channel, exact) in n.iter().zip(normal.to_array()) {
                    assert!(
                        (channel[i] as f64 - exact).abs() < 1e-6,
                        "normal of facet {f} in {view:?}"
                    );
                }
                for (name, values) in &floats {
                    assert!(values[i].is_finite(), "{name} computed at {i}");
                }
            }
        }
        if view != View::Iso {
            axis_generators.extend(generator.iter().copied().filter(|&g| g != u32::MAX));
        }
    }
    assert_eq!(axis_generators.len(), 6, "{axis_generators:?}");
}

#[test]
fn stages_not_reached_are_missing_everywhere() {
    let mesh = generate(
        Shape::Box,
        &ShapeParams {
            resolution: 2,
            jitter: 0.0,
            seed: 3,
        },
    );
    let p = Prepared::new(mesh, 15.0, 2);
    let normals: Vec<_> = p.geometry.iter().map(|g| g.normal).collect();
    let inputs = MapInputs::geometry(&p.mesh.positions, &p.mesh.triangles, &normals);
    let maps = coverage_maps(&inputs, &[View::Front, View::Iso], 64);
    let mut bytes = Vec::new();
    write_exr(maps, &mut bytes).unwrap();
    let parts = read_parts(bytes);
    assert_eq!(parts.len(), 2);
    for part in parts.values() {
        for id in ["generator", "region"] {
            assert!(u32s(part, id).iter().all(|&g| g == u32::MAX), "{id}");
        }
        assert!(u32s(part, "facet").iter().any(|&f| f != u32::MAX));
        for name in [
            "coverage",
            "energy.coverage",
            "energy.conformity",
            "deviation",
            "metric.aspect",
            "metric.area",
        ] {
            assert!(f32s(part, name).iter().all(|v| v.is_nan()), "{name}");
        }
        assert!(f32s(part, "depth").iter().any(|v| v.is_finite()));
    }
}

#[test]
fn partition_channels_follow_the_regions() {
    let mesh = generate(
        Shape::Box,
        &ShapeParams {
            resolution: 3,
            jitter: 0.2,
            seed: 5,
        },
    );
    let p = Prepared::new(mesh, 15.0, 2);
    let input = p.input();
    let mut greedy = Greedy::new(&input, DecompositionParams::default());
    greedy.run(&input);
    let generators: Vec<u32> = greedy.generator_facets();
    let meshing = rectmesh::meshing::mesh(
        &input,
        &generators,
        &rectmesh::meshing::MeshingParams::default(),
    );
    let regions = &meshing.partition.region_of_facet;
    let deviation: Vec<f64> = p
        .geometry
        .iter()
        .zip(regions)
        .map(|(g, &r)| {
            let n = meshing.mesh.newell_normal(r as usize);
            g.normal.dot(n).clamp(-1.0, 1.0).acos().to_degrees()
        })
        .collect();
    let normals: Vec<_> = p.geometry.iter().map(|g| g.normal).collect();
    let inputs = MapInputs {
        coverage: Some(greedy.coverage()),
        region: Some(regions),
        deviation_deg: Some(&deviation),
        ..MapInputs::geometry(&p.mesh.positions, &p.mesh.triangles, &normals)
    };
    let maps = coverage_maps(&inputs, &View::AXES, 96);
    let mut bytes = Vec::new();
    write_exr(maps, &mut bytes).unwrap();
    let parts = read_parts(bytes);
    let mut seen = BTreeSet::new();
    for view in View::AXES {
        let part = &parts[view.name()];
        let facet = u32s(part, "facet");
        let region = u32s(part, "region");
        let dev = f32s(part, "deviation");
        let rgb = ["R", "G", "B"].map(|c| f32s(part, c));
        let mut colours = BTreeSet::new();
        for i in 0..facet.len() {
            if facet[i] == u32::MAX {
                assert_eq!(region[i], u32::MAX);
                continue;
            }
            assert_eq!(region[i], regions[facet[i] as usize], "{view:?} pixel {i}");
            assert!(dev[i].abs() < 1e-3, "a box face is planar: {}", dev[i]);
            let c = [rgb[0][i], rgb[1][i], rgb[2][i]];
            assert!(c.iter().all(|v| (0.0..=1.0).contains(v)), "{c:?}");
            colours.insert(c.map(f32::to_bits));
            seen.insert(region[i]);
        }
        assert!(!colours.is_empty());
    }
    assert_eq!(seen.len(), 6, "six faces, six regions: {seen:?}");
}
