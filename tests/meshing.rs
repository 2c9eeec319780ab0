//! Stage 3 (paper §5): partition, extraction and short-edge collapse on shapes with known answers
//! and on the shared real meshes.

mod common;

use rectmesh::TriMesh;
use rectmesh::decomposition::{DecompositionParams, Greedy};
use rectmesh::meshing::partition::disk_regions;
use rectmesh::meshing::quality::{OutputQuality, QualityParams, output_quality};
use rectmesh::meshing::{Meshing, MeshingParams, mesh};
use rectmesh::shapes::{Shape, ShapeParams, generate};

use common::Prepared;

fn shape(s: Shape, resolution: u32, jitter: f64) -> TriMesh {
    generate(
        s,
        &ShapeParams {
            resolution,
            jitter,
            seed: 3,
        },
    )
}

/// Metric, converged decomposition and meshing of `mesh` at ε.
fn remesh(mesh_in: TriMesh, epsilon_deg: f64) -> (Prepared, Meshing) {
    let p = Prepared::new(mesh_in, epsilon_deg, 2);
    let meshing = {
        let input = p.input();
        let mut g = Greedy::new(&input, DecompositionParams::default());
        g.run(&input);
        let generators: Vec<u32> = g.generator_facets();
        mesh(&input, &generators, &MeshingParams::default())
    };
    (p, meshing)
}

/// The partition and the polygon mesh are valid: every facet in one region, every region a disk,
/// one polygon per region, a valid oriented polygon mesh.
fn assert_valid(p: &Prepared, m: &Meshing, what: &str) {
    let nr = m.partition.region_count();
    assert!(
        m.partition
            .region_of_facet
            .iter()
            .all(|&r| (r as usize) < nr),
        "{what}: every facet in a region"
    );
    let input = p.input();
    let disks = disk_regions(&input, &m.partition.region_of_facet, nr);
    assert!(disks.iter().all(|&d| d), "{what}: every region is a disk");
    assert_eq!(m.mesh.polygons.len(), nr, "{what}: one polygon per region");
    assert_eq!(m.extraction.stats.multi_loop_regions, 0, "{what}");
    if let Err(e) = m.mesh.validate() {
        panic!("{what}: invalid polygon mesh: {e}");
    }
}

#[test]
fn box_is_six_quads_on_eight_vertices() {
    for (resolution, jitter) in [(2, 0.0), (6, 0.0), (9, 0.3)] {
        let (p, m) = remesh(shape(Shape::Box, resolution, jitter), 15.0);
        let what = format!("box {resolution} jitter {jitter}");
        assert_valid(&p, &m, &what);
        assert_eq!(m.mesh.polygons.len(), 6, "{what}");
        assert!(
            m.mesh.polygons.iter().all(|q| q.len() == 4),
            "{what}: quads"
        );
        assert_eq!(m.mesh.positions.len(), 8, "{what}");
    }
}

/// The open half-cylinder patch at ε = 15°: strips along the axis, nearly all rectangles.
#[test]
fn half_cylinder_is_axis_strips() {
    let Some(path) = common::mesh_path("cylinder.off") else {
        return;
    };
    let (p, m) = remesh(rectmesh::io::load(&path).unwrap().mesh, 15.0);
    assert_valid(&p, &m, "cylinder.off");
    let q = quality(&p, &m, 15.0);
    assert!(q.near_rectangles >= 0.8, "{q:?}");
    // Each strip spans the whole length 3 of the patch along its axis.
    let (lo, hi) = p.mesh.bounds().unwrap();
    let extent = hi - lo;
    let axis = (0..3)
        .min_by(|&a, &b| (extent[a] - 3.0).abs().total_cmp(&(extent[b] - 3.0).abs()))
        .unwrap();
    for poly in 0..m.mesh.polygons.len() {
        let along: Vec<f64> = m.mesh.polygon_points(poly).map(|p| p[axis]).collect();
        let span = along.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - along.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(span > 2.9, "polygon {poly} spans {span} along the axis");
    }
    assert!(q.area_fraction_within_epsilon >= 0.95, "{q:?}");
}

fn quality(p: &Prepared, m: &Meshing, epsilon_deg: f64) -> OutputQuality {
    output_quality(
        &p.mesh,
        &p.geometry,
        &m.mesh,
        Some(&m.partition.region_of_facet),
        &QualityParams {
            epsilon_deg,
            ..QualityParams::default()
        },
    )
}

/// A box, regular or jittered: zero normal deviation and no T-junction.
#[test]
fn box_has_zero_deviation_and_no_t_junction() {
    let (p, m) = remesh(shape(Shape::Box, 7, 0.3), 15.0);
    let q = quality(&p, &m, 15.0);
    assert_eq!(q.t_junctions, 0);
    assert!(q.normal_deviation_deg.max < 1e-9, "{q:?}");
    assert_eq!(q.near_rectangles, 1.0);
}

/// Capped cylinder: the side strips (the polygons spanning the whole height) have aspect ratio
/// near H / (2r·sin ε): each spans about 2ε of arc, so its width is the chord 2r·sin ε. Orphan
/// slivers the decomposition leaves between strips are regions of their own and not strips.
#[test]
fn capped_cylinder_side_aspect() {
    let mesh = shape(Shape::CappedCylinder, 48, 0.0);
    let (lo, hi) = mesh.bounds().unwrap();
    let (r, h) = ((hi.x - lo.x) / 2.0, hi.z - lo.z);
    let (p, m) = remesh(mesh, 15.0);
    assert_valid(&p, &m, "capped cylinder");
    let expected = h / (2.0 * r * 15f64.to_radians().sin());
    let mut side = Vec::new();
    for poly in 0..m.mesh.polygons.len() {
        let n = m.mesh.newell_normal(poly);
        if n.z.abs() < 0.5 {
            let pts: Vec<_> = m.mesh.polygon_points(poly).collect();
            let zs = pts.iter().map(|p| p.z);
            let span =
                zs.clone().fold(f64::NEG_INFINITY, f64::max) - zs.fold(f64::INFINITY, f64::min);
            let width = pts
                .iter()
                .flat_map(|a| {
                    pts.iter()
                        .map(move |b| glam::DVec2::new(a.x - b.x, a.y - b.y).length())
                })
                .fold(0.0, f64::max);
            if span > 0.99 * h {
                side.push(span / width);
            }
        }
    }
    assert!(!side.is_empty());
    side.sort_by(f64::total_cmp);
    let median = side[side.len() / 2];
    assert!(
        (median / expected - 1.0).abs() < 0.35,
        "median side aspect {median}, expected about {expected}"
    );
}

/// Ellipsoid: the polygon count strictly increases as ε decreases (paper Fig. 11).
#[test]
fn ellipsoid_polygon_count_grows_as_epsilon_shrinks() {
    let counts: Vec<usize> = [15.0, 10.0, 6.0]
        .iter()
        .map(|&eps| {
            let (p, m) = remesh(shape(Shape::Ellipsoid, 24, 0.0), eps);
            assert_valid(&p, &m, &format!("ellipsoid ε = {eps}"));
            let q = quality(&p, &m, eps);
            assert!(q.area_fraction_within_epsilon >= 0.95, "ε = {eps}: {q:?}");
            m.mesh.polygons.len()
        })
        .collect();
    eprintln!("ellipsoid polygons at ε = 15°, 10°, 6°: {counts:?}");
    assert!(counts[0] < counts[1] && counts[1] < counts[2], "{counts:?}");
}

/// Metric, decomposition (lazy re-costing, stopped after `budget` operators at most) and meshing.
fn remesh_budget(mesh_in: TriMesh, epsilon_deg: f64, budget: usize) -> (Prepared, Meshing, bool) {
    use rectmesh::decomposition::Recosting;
    let p = Prepared::new(mesh_in, epsilon_deg, 2);
    let (meshing, converged) = {
        let input = p.input();
        let params = DecompositionParams {
            recosting: Recosting::Lazy,
            ..DecompositionParams::default()
        };
        let mut g = Greedy::new(&input, params);
        g.step(&input, budget);
        let generators: Vec<u32> = g.generator_facets();
        (
            mesh(&input, &generators, &MeshingParams::default()),
            g.converged(),
        )
    };
    (p, meshing, converged)
}

/// Edges inside a region (both facets in it) whose dihedral angle exceeds `limit_deg`.
fn creases_inside_regions(p: &Prepared, m: &Meshing, limit_deg: f64) -> usize {
    let cos = limit_deg.to_radians().cos();
    let region = &m.partition.region_of_facet;
    let mut count = 0;
    for (f, nb) in p.topology.neighbors.iter().enumerate() {
        for &k in nb {
            if k != rectmesh::topology::NO_FACET
                && (f as u32) < k
                && region[f] == region[k as usize]
                && p.geometry[f].normal.dot(p.geometry[k as usize].normal) < cos - 1e-12
            {
                count += 1;
            }
        }
    }
    count
}

/// fandisk at ε = 15°: no polygon spans a crease sharper than 2ε.
#[test]
fn fandisk_polygons_do_not_span_creases() {
    let Some(path) = common::mesh_path("fandisk.off") else {
        return;
    };
    let (p, m, converged) =
        remesh_budget(rectmesh::io::load(&path).unwrap().mesh, 15.0, usize::MAX);
    assert!(converged);
    assert_valid(&p, &m, "fandisk");
    assert_eq!(creases_inside_regions(&p, &m, 30.0), 0);
    let q = quality(&p, &m, 15.0);
    assert!(q.area_fraction_within_epsilon >= 0.95, "{q:?}");
    slivers_are_absorbed_within_the_guard(&p, &m);
}

/// The sliver absorption (on by default) merged regions, keeps every facet within ε of its region's
/// metric normal, and leaves fewer regions than the same partition without it.
fn slivers_are_absorbed_within_the_guard(p: &Prepared, m: &Meshing) {
    use rectmesh::meshing::partition::{PartitionParams, partition};
    let input = p.input();
    // The regions' generators (placed ones and orphan seeds), the same list for both partitions.
    let generators: Vec<u32> = m.partition.region_generator.clone();
    let with = partition(&input, &generators, &PartitionParams::default());
    let without = partition(
        &input,
        &generators,
        &PartitionParams {
            sliver_ratio: 0.0,
            ..PartitionParams::default()
        },
    );
    assert!(with.repairs.absorbed > 0, "{:?}", with.repairs);
    assert_eq!(without.repairs.absorbed, 0);
    assert!(
        with.region_count() < without.region_count(),
        "{} regions with the absorption, {} without",
        with.region_count(),
        without.region_count()
    );
    for (f, &r) in with.region_of_facet.iter().enumerate() {
        let normal = input.metrics[with.region_generator[r as usize] as usize].normal;
        assert!(
            p.geometry[f].normal.dot(normal) >= input.cos_epsilon,
            "facet {f} strays beyond ε from region {r}'s metric normal"
        );
    }
    let disks = disk_regions(&input, &with.region_of_facet, with.region_count());
    assert!(disks.iter().all(|&d| d), "every region is a disk");
}

/// Every shared mesh but amo gives a valid polygon mesh, and, where the decomposition converged,
/// at least 95% of its area within ε. fandisk is left to `fandisk_polygons_do_not_span_creases`,
/// which runs the same job and checks all of this and more. The meshes of more than 25K facets (elephant, sphere) stop
/// the decomposition after 300 operators, which leaves much of their surface to the orphan passes of
/// the partition: a harder case for the validity of the meshing, not an easier one. amo (180K
/// facets) needs minutes for its metric alone in a debug build; `rectmesh-bench` runs it.
#[test]
fn every_shared_mesh_gives_a_valid_polygon_mesh() {
    for path in common::all_mesh_paths() {
        if path
            .file_name()
            .is_some_and(|n| n == "amo.off" || n == "fandisk.off")
        {
            continue;
        }
        let mesh = rectmesh::io::load(&path).unwrap().mesh;
        let budget = if mesh.facet_count() > 25_000 {
            300
        } else {
            usize::MAX
        };
        let what = path.display().to_string();
        let started = std::time::Instant::now();
        let (p, m, converged) = remesh_budget(mesh, 15.0, budget);
        eprintln!(
            "{what}: {} polygons, converged {converged}, {:.1} s",
            m.mesh.polygons.len(),
            started.elapsed().as_secs_f64()
        );
        assert_valid(&p, &m, &what);
        assert_eq!(creases_inside_regions(&p, &m, 30.0), 0, "{what}");
        if converged {
            let q = quality(&p, &m, 15.0);
            // torus.stl needs the tolerance refinement (93.8% without it, 96.1% with it).
            assert!(q.area_fraction_within_epsilon >= 0.95, "{what}: {q:?}");
        }
    }
}

/// Stray area fractions of the regions of `m` of at least `min_facets` facets: the area of the
/// region's facets beyond ε of its polygon's Newell normal over the region's area.
fn stray_fractions(p: &Prepared, m: &Meshing, epsilon_deg: f64, min_facets: usize) -> Vec<f64> {
    let input = p.input();
    let cos_eps = epsilon_deg.to_radians().cos();
    let (offsets, ids) = m.partition.facets_by_region();
    (0..m.partition.region_count())
        .filter(|&r| (offsets[r + 1] - offsets[r]) as usize >= min_facets)
        .map(|r| {
            let n = m.extraction.mesh.newell_normal(r);
            let (mut area, mut stray) = (0.0, 0.0);
            for &f in &ids[offsets[r] as usize..offsets[r + 1] as usize] {
                let g = &input.geometry[f as usize];
                area += g.area;
                if g.normal.dot(n) < cos_eps {
                    stray += g.area;
                }
            }
            stray / area
        })
        .collect()
}

/// The tolerance refinement on torus.stl at ε = 15°: without it some polygons have more than
/// 15% of their area beyond ε of their normal and the whole mesh stays under 95% within ε; with it
/// (the default) the split regions bring the fraction over 95%, every polygon is valid, and no
/// region of 8 facets or more keeps more than 15% stray area unless every round was used.
/// On a box it does nothing.
#[test]
fn tolerance_refinement_splits_straying_regions() {
    use rectmesh::meshing::refine::RefineParams;
    let Some(path) = common::mesh_path("torus.stl") else {
        return;
    };
    let p = Prepared::new(rectmesh::io::load(&path).unwrap().mesh, 15.0, 2);
    let input = p.input();
    let mut g = Greedy::new(&input, DecompositionParams::default());
    g.run(&input);
    let generators = g.generator_facets();
    let off = MeshingParams {
        refine: RefineParams {
            rounds: 0,
            ..RefineParams::default()
        },
        ..MeshingParams::default()
    };
    let before = mesh(&input, &generators, &off);
    let after = mesh(&input, &generators, &MeshingParams::default());
    assert_eq!(before.refine.splits, 0);
    assert!(after.refine.splits > 0, "{:?}", after.refine);
    assert_valid(&p, &after, "torus.stl refined");
    let worst = |m: &Meshing| {
        stray_fractions(&p, m, 15.0, 8)
            .into_iter()
            .fold(0.0f64, f64::max)
    };
    assert!(worst(&before) > 0.15, "{}", worst(&before));
    let defaults = RefineParams::default();
    assert!(
        after.refine.rounds == defaults.rounds || worst(&after) <= defaults.max_stray_fraction,
        "{:?}: worst {}",
        after.refine,
        worst(&after)
    );
    let (qb, qa) = (quality(&p, &before, 15.0), quality(&p, &after, 15.0));
    assert!(qb.area_fraction_within_epsilon < 0.95, "{qb:?}");
    assert!(qa.area_fraction_within_epsilon >= 0.95, "{qa:?}");
    assert!(after.mesh.polygons.len() > before.mesh.polygons.len());

    let (_, boxed) = remesh(shape(Shape::Box, 6, 0.0), 15.0);
    assert_eq!(boxed.refine.splits, 0);
}

/// After a change of the generator set, the local re-meshing re-floods only the zone around it:
/// the result is a valid polygon mesh, every region it reports unchanged is a region of the
/// previous partition facet for facet (with its generator and seed), the zone is a small part of
/// the surface, and the result is close to a fresh run on the same generators. An empty change
/// gives back the previous partition.
#[test]
fn local_remeshing_changes_only_the_zone() {
    use rectmesh::meshing::partition::PartitionChange;
    use rectmesh::meshing::remesh_after_change;
    for (name, mesh_in) in [
        ("torus", shape(Shape::Torus, 48, 0.2)),
        ("ellipsoid", shape(Shape::Ellipsoid, 20, 0.1)),
    ] {
        let (p, before) = remesh(mesh_in, 15.0);
        let input = p.input();
        let n = input.geometry.len();
        let params = MeshingParams::default();
        let mut generators: Vec<u32> = before.partition.region_generator.clone();
        generators.sort_unstable();
        generators.dedup();
        let unchanged = remesh_after_change(
            &input,
            &before,
            &generators,
            &PartitionChange::default(),
            &params,
        )
        .expect("an empty zone");
        assert_eq!(unchanged.1.zone_facets, 0, "{name}");
        assert_eq!(
            unchanged.0.partition.region_of_facet, before.partition.region_of_facet,
            "{name}"
        );
        assert_eq!(unchanged.0.mesh, before.mesh, "{name}");

        // Remove one generator and place another on a facet far from it.
        let removed = generators[generators.len() / 3];
        let added = (0..n as u32)
            .find(|f| generators.binary_search(f).is_err() && f % 7 == 3)
            .unwrap();
        let mut changed_set: Vec<u32> = generators
            .iter()
            .copied()
            .filter(|&g| g != removed)
            .chain([added])
            .collect();
        changed_set.sort_unstable();
        let change = PartitionChange {
            generators: &[removed, added],
            facets: &[],
        };
        let (after, stats) =
            remesh_after_change(&input, &before, &changed_set, &change, &params).unwrap();
        let what = format!("{name} after the change");
        let fresh = mesh(&input, &changed_set, &params);
        assert_valid(&p, &after, &what);
        assert!(stats.zone_facets > 0, "{what}");
        assert!(
            stats.zone_facets * 4 < n,
            "{what}: {} of {n} facets re-flooded",
            stats.zone_facets
        );
        let regions_of = |m: &Meshing| {
            let (offsets, ids) = m.partition.facets_by_region();
            (0..m.partition.region_count())
                .map(|r| {
                    (
                        ids[offsets[r] as usize..offsets[r + 1] as usize].to_vec(),
                        m.partition.region_generator[r],
                        m.partition.region_seed[r],
                    )
                })
                .collect::<Vec<_>>()
        };
        let old_regions = regions_of(&before);
        let new_regions = regions_of(&after);
        let mut kept = 0;
        for (r, region) in new_regions.iter().enumerate() {
            if stats.changed_regions.binary_search(&(r as u32)).is_err() {
                assert!(
                    old_regions.contains(region),
                    "{what}: region {r} is unchanged"
                );
                kept += 1;
            }
        }
        assert!(kept * 2 > old_regions.len(), "{what}: {kept} regions kept");
        // Ids are stable too: most kept regions keep their id (and their polygon's).
        let same_id = (0..new_regions.len().min(old_regions.len()))
            .filter(|&r| new_regions[r] == old_regions[r])
            .count();
        assert!(
            same_id * 10 >= kept * 9,
            "{what}: {same_id} of {kept} kept regions keep their id"
        );
        // The removed generator no longer grows a region, except that its facet, if no other
        // generator covers it, seeds an orphan region of its own, as in a fresh run; and the
        // added one has a region.
        assert_eq!(
            after.partition.region_generator.contains(&removed),
            fresh.partition.region_generator.contains(&removed),
            "{what}: the removed generator's facet"
        );
        // ... and such a region is a new one of the change, not the generator's old region kept.
        for (r, &g) in after.partition.region_generator.iter().enumerate() {
            assert!(
                g != removed || stats.changed_regions.binary_search(&(r as u32)).is_ok(),
                "{what}: region {r} of the removed generator was kept"
            );
        }
        assert!(after.partition.region_generator.contains(&added), "{what}");
        let (a, b) = (after.mesh.polygons.len(), fresh.mesh.polygons.len());
        assert!(
            a.abs_diff(b) * 10 <= b,
            "{what}: {a} polygons against {b} for a fresh run"
        );
    }
}

/// [`extract_after_change`] equals a whole extraction after relabelled facets (regions that grow,
/// shrink, split off pieces or vanish), renumbered regions and moved vertices, boundary ones
/// included.
#[test]
fn extraction_after_a_change_equals_a_whole_extraction() {
    use rectmesh::meshing::extract::{extract, extract_after_change};
    use rectmesh::topology::NO_FACET;
    for (name, mesh_in) in [
        ("cad part", shape(Shape::CadPart, 12, 0.1)),
        ("saddle", shape(Shape::Saddle, 24, 0.2)),
        ("open cylinder", shape(Shape::Cylinder, 24, 0.0)),
        ("plane with a hole", shape(Shape::PlaneWithHole, 24, 0.3)),
    ] {
        let (p, m) = remesh(mesh_in, 15.0);
        let input = p.input();
        let previous = &m.extraction;
        assert_eq!(
            *previous,
            extract(
                input.positions,
                input.triangles,
                input.topology,
                &m.partition
            ),
            "{name}: the meshing's extraction is that of its partition"
        );
        let nr = m.partition.region_count() as u32;
        let mut next = m.partition.clone();
        // Every 23rd facet joins the region of a neighbour.
        for f in (0..input.triangles.len()).step_by(23) {
            if let Some(&k) = input.topology.neighbors[f].iter().find(|&&k| k != NO_FACET) {
                next.region_of_facet[f] = next.region_of_facet[k as usize];
            }
        }
        // The first and last region swap ids, the ones in between keep theirs.
        for r in &mut next.region_of_facet {
            if *r == 0 || *r == nr - 1 {
                *r = nr - 1 - *r;
            }
        }
        // Every 17th vertex moves, by up to half the mean edge length or so.
        let scale = (input.geometry.iter().map(|g| g.area).sum::<f64>()
            / input.geometry.len() as f64)
            .sqrt()
            * 0.5;
        let mut positions = input.positions.to_vec();
        let moved: Vec<u32> = (0..positions.len() as u32).step_by(17).collect();
        for &v in &moved {
            let k = f64::from(v);
            positions[v as usize] += glam::DVec3::new(k.sin(), k.cos(), (2.0 * k).sin()) * scale;
        }
        let whole = extract(&positions, input.triangles, input.topology, &next);
        let local = extract_after_change(
            &positions,
            input.triangles,
            input.topology,
            &next,
            &m.partition.region_of_facet,
            previous,
            &moved,
        );
        assert_eq!(local, whole, "{name}");
        assert_ne!(
            whole.mesh, previous.mesh,
            "{name}: the change changes the mesh"
        );
        // Nothing changed: the previous extraction back.
        let same = extract_after_change(
            input.positions,
            input.triangles,
            input.topology,
            &m.partition,
            &m.partition.region_of_facet,
            previous,
            &[],
        );
        assert_eq!(same, *previous, "{name}");
    }
}

/// The border degree after a change is counted as a whole extraction counts it, also on an
/// unrepaired facet that repeats a vertex (hosts may hand sessions such meshes).
#[test]
fn extraction_after_a_change_counts_degenerate_facets_alike() {
    use rectmesh::meshing::extract::{extract, extract_after_change};
    use rectmesh::meshing::partition::Partition;
    use rectmesh::topology::Topology;
    // A strip of four triangles and a facet [1, 0, 0].
    let positions = (0..6)
        .map(|i| glam::DVec3::new(f64::from(i / 2), f64::from(i % 2), 0.0))
        .collect();
    let mesh = TriMesh {
        positions,
        triangles: vec![[0, 2, 1], [1, 2, 3], [2, 4, 3], [3, 4, 5], [1, 0, 0]],
    };
    let topology = Topology::new(&mesh);
    let partition = |labels: Vec<u32>| Partition {
        region_generator: vec![0; 1 + *labels.iter().max().unwrap() as usize],
        region_seed: vec![0; 1 + *labels.iter().max().unwrap() as usize],
        region_of_facet: labels,
        ..Partition::default()
    };
    let before = partition(vec![0, 0, 1, 1, 2]);
    let after = partition(vec![0, 1, 1, 1, 2]);
    let (p, t) = (&mesh.positions, &mesh.triangles);
    let previous = extract(p, t, &topology, &before);
    let whole = extract(p, t, &topology, &after);
    let local = extract_after_change(
        p,
        t,
        &topology,
        &after,
        &before.region_of_facet,
        &previous,
        &[],
    );
    assert_eq!(local.border_degree, whole.border_degree);
    assert_eq!(local, whole);
}
