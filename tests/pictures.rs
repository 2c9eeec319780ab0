//! Pictures of every stage: they decode, have the requested size, are not blank, and show what they
//! claim (rectangles, coverage colours, region borders, polygon edges).
//!
//! `RECTMESH_PICTURES=DIR` keeps the pictures in DIR for a look.

mod common;

use common::Prepared;
use rectmesh::decomposition::{DecompositionParams, Greedy};
use rectmesh::meshing::{MeshingParams, mesh};
use rectmesh::render::canvas::BACKGROUND;
use rectmesh::render::canvas::coverage_colour;
use rectmesh::render::pictures;
use rectmesh::render::{Canvas, View};
use rectmesh::shapes::{Shape, ShapeParams, generate};

const SIZE: usize = 320;

fn keep(name: &str, canvas: &Canvas) {
    if let Some(dir) = std::env::var_os("RECTMESH_PICTURES") {
        let dir = std::path::PathBuf::from(dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut bytes = Vec::new();
        canvas.write_png(&mut bytes).unwrap();
        std::fs::write(dir.join(name), bytes).unwrap();
    }
}

/// Decodes the PNG encoding of `canvas` and checks size and content survive.
fn decodes(canvas: &Canvas) {
    let mut bytes = Vec::new();
    canvas.write_png(&mut bytes).unwrap();
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap();
    let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buffer).unwrap();
    assert_eq!(
        (info.width as usize, info.height as usize),
        (canvas.width, canvas.height)
    );
    let flat: Vec<u8> = canvas.pixels.iter().flatten().copied().collect();
    assert_eq!(&buffer[..flat.len()], &flat[..]);
}

fn count(canvas: &Canvas, colour: impl Fn([u8; 3]) -> bool) -> usize {
    canvas.pixels.iter().filter(|&&p| colour(p)).count()
}

#[test]
fn every_stage_picture_of_the_cad_part_is_a_real_picture() {
    let p = Prepared::new(generate(Shape::CadPart, &ShapeParams::default()), 15.0, 2);
    let input = p.input();
    let mut greedy = Greedy::new(&input, DecompositionParams::default());
    greedy.run(&input);
    let generators: Vec<u32> = greedy.generator_facets();
    let meshing = mesh(&input, &generators, &MeshingParams::default());
    let view = View::Iso;

    let shaded = pictures::input_picture(&p.mesh, &p.geometry, view, SIZE);
    let metric = pictures::metric_picture(&p.mesh, &p.geometry, &p.metrics, view, SIZE, 16.0);
    let shift = pictures::shift_picture(&p.mesh, &p.geometry, &p.metrics, view, SIZE, 16.0);
    let decomposition = pictures::decomposition_picture(
        &p.mesh,
        &p.geometry,
        &p.metrics,
        greedy.coverage(),
        &generators,
        view,
        SIZE,
    );
    let partition = pictures::partition_picture(
        &p.mesh,
        &p.geometry,
        &meshing.partition.region_of_facet,
        view,
        SIZE,
    );
    let polygons = pictures::polymesh_picture(&meshing.mesh, view, SIZE);
    for (name, canvas) in [
        ("input", &shaded),
        ("metric", &metric),
        ("shift", &shift),
        ("decomposition", &decomposition),
        ("partition", &partition),
        ("mesh", &polygons),
    ] {
        keep(&format!("{name}-iso.png"), canvas);
        decodes(canvas);
        assert_eq!(canvas.width.max(canvas.height), SIZE, "{name}");
        let share = canvas.fraction_not(BACKGROUND);
        assert!(
            share > 0.2,
            "{name}: only {share:.2} of the pixels show the surface"
        );
    }
    // Overlays add their colours: rectangles in the metric picture, shift vectors in theirs,
    // dark borders on the partition and edges on the polygon mesh, none on the plain shading.
    let blue = |c: [u8; 3]| c[2] > 120 && c[0] < 80;
    let red = |c: [u8; 3]| c[0] > 150 && c[1] < 90 && c[2] < 90;
    let ink = |c: [u8; 3]| c.iter().all(|&k| k < 60);
    assert_eq!(count(&shaded, blue), 0);
    assert!(count(&metric, blue) > 200, "metric rectangles are drawn");
    assert!(count(&shift, red) > 20, "shift vectors are drawn");
    assert_eq!(count(&shaded, ink), 0);
    assert!(count(&partition, ink) > 500, "region borders are drawn");
    assert!(count(&polygons, ink) > 500, "polygon edges are drawn");
    // The decomposition shows the coverage colours it documents (shaded, so compared by hue).
    let orphans = greedy.coverage().iter().filter(|&&v| v == 0).count();
    let reddish = |c: [u8; 3]| c[0] as f64 > 2.0 * c[1] as f64 && c[0] as f64 > 2.0 * c[2] as f64;
    assert_eq!(coverage_colour(0), [214, 60, 60]);
    assert_eq!(
        count(&decomposition, reddish) > 0,
        orphans > 0,
        "orphan facets show red exactly when there are orphans ({orphans})"
    );
}

#[test]
fn pictures_of_an_empty_surface_do_not_panic() {
    let mesh = rectmesh::TriMesh::default();
    let canvas = pictures::input_picture(&mesh, &[], View::Front, 64);
    assert_eq!(canvas.width.max(canvas.height), 64);
    assert_eq!(canvas.fraction_not(BACKGROUND), 0.0);
    let poly = rectmesh::PolyMesh::default();
    let canvas = pictures::polymesh_picture(&poly, View::Iso, 64);
    assert_eq!(canvas.fraction_not(BACKGROUND), 0.0);
}
