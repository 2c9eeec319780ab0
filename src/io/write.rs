//! Writing meshes: OBJ (n-gons), ASCII OFF, binary little-endian PLY and binary STL (fan-triangulated),
//! chosen by extension, always through [`write_atomically`] so a reader never sees a partial file.
//!
//! OBJ and OFF coordinates are written with Rust's shortest round-trip formatting and PLY as doubles,
//! so reading back gives the same `f64` values; STL stores `f32`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use glam::DVec3;

use super::{Format, MeshError};
use crate::mesh::TriMesh;

/// Writes a polygon mesh, the format chosen by the extension: `obj` and `off` keep n-gons, `ply` is
/// binary little-endian with `double` coordinates, `stl` is binary with polygons fan-triangulated.
///
/// Fails with `InvalidMesh` for a polygon of fewer than three vertices or a non-finite coordinate,
/// `IndexOutOfRange` for an index past `positions`, and `Write` when the file cannot be written.
pub fn write_polygon_mesh(
    path: &Path,
    positions: &[DVec3],
    polygons: &[Vec<u32>],
) -> Result<(), MeshError> {
    write_mesh(path, positions, polygons)
}

/// Writes a triangle mesh; see [`write_polygon_mesh`].
pub fn write_tri_mesh(path: &Path, mesh: &TriMesh) -> Result<(), MeshError> {
    write_mesh(path, &mesh.positions, &mesh.triangles)
}

fn write_mesh<P: AsRef<[u32]>>(
    path: &Path,
    positions: &[DVec3],
    polygons: &[P],
) -> Result<(), MeshError> {
    let format = Format::from_path(path)?;
    let invalid = |message: String| MeshError::InvalidMesh {
        path: path.to_path_buf(),
        message,
    };
    if let Some(vertex) = positions.iter().position(|p| !p.is_finite()) {
        return Err(invalid(format!(
            "vertex {vertex} has a non-finite coordinate"
        )));
    }
    for (facet, polygon) in polygons.iter().enumerate() {
        let polygon = polygon.as_ref();
        if polygon.len() < 3 {
            return Err(invalid(format!(
                "polygon {facet} has {} vertices",
                polygon.len()
            )));
        }
        if let Some(&index) = polygon.iter().find(|&&v| v as usize >= positions.len()) {
            return Err(MeshError::IndexOutOfRange {
                path: path.to_path_buf(),
                facet,
                index: i64::from(index),
                vertices: positions.len(),
                line: None,
            });
        }
    }
    let result = write_atomically(path, |out| match format {
        Format::Obj => write_obj(out, positions, polygons),
        Format::Off => write_off(out, positions, polygons),
        Format::Ply => write_ply(out, positions, polygons),
        Format::Stl => write_stl(out, positions, polygons),
    });
    result.map_err(|source| MeshError::Write {
        path: path.to_path_buf(),
        source,
    })
}

fn write_obj<P: AsRef<[u32]>>(
    out: &mut dyn Write,
    positions: &[DVec3],
    polygons: &[P],
) -> std::io::Result<()> {
    for p in positions {
        writeln!(out, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for polygon in polygons {
        out.write_all(b"f")?;
        for v in polygon.as_ref() {
            write!(out, " {}", u64::from(*v) + 1)?;
        }
        out.write_all(b"\n")?;
    }
    Ok(())
}

fn write_off<P: AsRef<[u32]>>(
    out: &mut dyn Write,
    positions: &[DVec3],
    polygons: &[P],
) -> std::io::Result<()> {
    writeln!(out, "OFF\n{} {} 0", positions.len(), polygons.len())?;
    for p in positions {
        writeln!(out, "{} {} {}", p.x, p.y, p.z)?;
    }
    for polygon in polygons {
        let polygon = polygon.as_ref();
        write!(out, "{}", polygon.len())?;
        for v in polygon {
            write!(out, " {v}")?;
        }
        out.write_all(b"\n")?;
    }
    Ok(())
}

fn write_ply<P: AsRef<[u32]>>(
    out: &mut dyn Write,
    positions: &[DVec3],
    polygons: &[P],
) -> std::io::Result<()> {
    let small = polygons
        .iter()
        .all(|p| p.as_ref().len() <= usize::from(u8::MAX));
    let count_type = if small { "uchar" } else { "uint" };
    write!(
        out,
        "ply\nformat binary_little_endian 1.0\ncomment written by rectmesh\n\
         element vertex {}\nproperty double x\nproperty double y\nproperty double z\n\
         element face {}\nproperty list {count_type} uint vertex_indices\nend_header\n",
        positions.len(),
        polygons.len()
    )?;
    for p in positions {
        for c in p.to_array() {
            out.write_all(&c.to_le_bytes())?;
        }
    }
    for polygon in polygons {
        let polygon = polygon.as_ref();
        if small {
            out.write_all(&[polygon.len() as u8])?;
        } else {
            out.write_all(&(polygon.len() as u32).to_le_bytes())?;
        }
        for v in polygon {
            out.write_all(&v.to_le_bytes())?;
        }
    }
    Ok(())
}

fn write_stl<P: AsRef<[u32]>>(
    out: &mut dyn Write,
    positions: &[DVec3],
    polygons: &[P],
) -> std::io::Result<()> {
    let triangles: u64 = polygons.iter().map(|p| p.as_ref().len() as u64 - 2).sum();
    let count = u32::try_from(triangles).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{triangles} triangles do not fit a binary STL"),
        )
    })?;
    // The header must not begin with `solid`, which readers take for ASCII.
    let mut header = [b' '; 80];
    header[..20].copy_from_slice(b"binary STL, rectmesh");
    out.write_all(&header)?;
    out.write_all(&count.to_le_bytes())?;
    let mut record = [0u8; 50];
    for polygon in polygons {
        let polygon = polygon.as_ref();
        for w in polygon[1..].windows(2) {
            let [a, b, c] = [polygon[0], w[0], w[1]].map(|v| positions[v as usize]);
            let normal = (b - a).cross(c - a).normalize_or_zero();
            for (slot, value) in record[..48]
                .chunks_exact_mut(4)
                .zip([normal, a, b, c].iter().flat_map(|v| v.to_array()))
            {
                slot.copy_from_slice(&(value as f32).to_le_bytes());
            }
            out.write_all(&record)?;
        }
    }
    Ok(())
}

/// Writes a file atomically: `write` fills a temporary file in the same folder, which is flushed,
/// synced to disk and renamed over `path`. On any failure the temporary file is removed and `path` is
/// left as it was.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let (temp, file) = create_temp(path)?;
    let result = (|| {
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&temp, path)
    })();
    match result {
        Ok(()) => {
            // Make the rename itself durable; not possible on every platform, so best effort.
            if let Some(dir) = path.parent().and_then(|d| File::open(folder(d)).ok()) {
                dir.sync_all().ok();
            }
            Ok(())
        }
        Err(error) => {
            std::fs::remove_file(&temp).ok();
            Err(error)
        }
    }
}

/// Checks, before any work is done, that [`write_atomically`] can later write `path`: creates and
/// removes the temporary file it would use beside `path`. Fails as that write would — a missing or
/// read-only folder, a path naming no file or ending with a separator, an existing directory in
/// its place (a symbolic link to one is fine: the write replaces the link).
/// `path` itself is not touched.
pub fn check_writable(path: &Path) -> std::io::Result<()> {
    let refuse = |kind, why: &str| Err(std::io::Error::new(kind, why.to_string()));
    // The write's rename would fail on a path ending with a separator, after all the work.
    let last = path.as_os_str().as_encoded_bytes().last().copied();
    if last == Some(b'/') || last == Some(std::path::MAIN_SEPARATOR as u8) {
        return refuse(
            std::io::ErrorKind::InvalidInput,
            "the path ends with a separator",
        );
    }
    // A symbolic link to a folder would be replaced by the write: only a real folder is refused.
    if std::fs::symlink_metadata(path).is_ok_and(|m| m.is_dir()) {
        return refuse(std::io::ErrorKind::IsADirectory, "the path is a directory");
    }
    let (temp, file) = create_temp(path)?;
    drop(file);
    std::fs::remove_file(&temp)
}

/// `dir`, or `.` for the empty parent of a bare file name.
fn folder(dir: &Path) -> &Path {
    if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    }
}

/// Creates a new, uniquely named temporary file beside `path`.
fn create_temp(path: &Path) -> std::io::Result<(PathBuf, File)> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(std::io::ErrorKind::InvalidInput, "the path names no file")
    })?;
    let dir = folder(path.parent().unwrap_or(Path::new("")));
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut temp_name = std::ffi::OsString::from(".");
        temp_name.push(name);
        temp_name.push(format!(".{}.{n}.tmp", std::process::id()));
        let temp = dir.join(temp_name);
        match File::options().write(true).create_new(true).open(&temp) {
            Ok(file) => return Ok((temp, file)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::{check_writable, write_atomically, write_polygon_mesh, write_tri_mesh};
    use crate::io::{MeshError, read_raw, repair};
    use crate::mesh::TriMesh;

    /// An outward box of quads, corners at values exact in `f32`.
    fn polygon_mesh() -> (Vec<DVec3>, Vec<Vec<u32>>) {
        let positions: Vec<DVec3> = (0..8)
            .map(|i| {
                DVec3::new(
                    (i & 1) as f64,
                    ((i >> 1) & 1) as f64 * 0.5,
                    (i >> 2) as f64 * 2.25,
                )
            })
            .collect();
        let polygons = vec![
            vec![0, 2, 3, 1],
            vec![4, 5, 7, 6],
            vec![0, 1, 5, 4],
            vec![2, 6, 7, 3],
            vec![0, 4, 6, 2],
            vec![1, 3, 7, 5],
        ];
        (positions, polygons)
    }

    fn fan(polygons: &[Vec<u32>]) -> Vec<[u32; 3]> {
        polygons
            .iter()
            .flat_map(|p| p[1..].windows(2).map(|w| [p[0], w[0], w[1]]))
            .collect()
    }

    #[test]
    fn obj_off_and_ply_round_trip_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let (mut positions, polygons) = polygon_mesh();
        positions[3] = DVec3::new(0.1 + 0.2, -1e-300, 123456.789 / 7.0);
        for name in ["m.obj", "m.off", "m.ply", "M.PLY"] {
            let path = dir.path().join(name);
            write_polygon_mesh(&path, &positions, &polygons).unwrap();
            let raw = read_raw(&path).unwrap();
            assert_eq!(raw.positions, positions, "{name}");
            assert_eq!(raw.triangles, fan(&polygons), "{name}");
            assert_eq!(raw.polygons_triangulated, 6, "{name}");
        }
    }

    #[test]
    fn stl_round_trips_through_welding() {
        let dir = tempfile::tempdir().unwrap();
        let (positions, polygons) = polygon_mesh();
        let path = dir.path().join("m.stl");
        write_polygon_mesh(&path, &positions, &polygons).unwrap();
        assert_eq!(std::fs::metadata(&path).unwrap().len(), 84 + 50 * 12);
        let raw = read_raw(&path).unwrap();
        assert_eq!(raw.positions.len(), 36);
        let (mesh, _, repairs) = repair(raw).unwrap();
        assert_eq!(repairs.merged_vertices, 28);
        // Welding numbers vertices by first use; the corners must match in place.
        let corners = |positions: &[DVec3], triangles: &[[u32; 3]]| -> Vec<DVec3> {
            triangles
                .iter()
                .flatten()
                .map(|&v| positions[v as usize])
                .collect()
        };
        assert_eq!(
            corners(&mesh.positions, &mesh.triangles),
            corners(&positions, &fan(&polygons))
        );
    }

    #[test]
    fn writes_tri_meshes() {
        let dir = tempfile::tempdir().unwrap();
        let mesh = TriMesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y],
            triangles: vec![[0, 1, 2]],
        };
        for name in ["t.obj", "t.off", "t.ply"] {
            let path = dir.path().join(name);
            write_tri_mesh(&path, &mesh).unwrap();
            let raw = read_raw(&path).unwrap();
            assert_eq!(
                (raw.positions, raw.triangles),
                (mesh.positions.clone(), mesh.triangles.clone())
            );
        }
    }

    #[test]
    fn ply_uses_wide_counts_for_large_polygons() {
        let dir = tempfile::tempdir().unwrap();
        let n = 300;
        let positions: Vec<DVec3> = (0..n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                DVec3::new(t.cos(), t.sin(), 0.0)
            })
            .collect();
        let polygons = vec![(0..n as u32).collect::<Vec<_>>()];
        let path = dir.path().join("big.ply");
        write_polygon_mesh(&path, &positions, &polygons).unwrap();
        let raw = read_raw(&path).unwrap();
        assert_eq!(raw.triangles.len(), n - 2);
        assert_eq!(raw.positions, positions);
    }

    #[test]
    fn refuses_invalid_meshes_and_unknown_formats() {
        let dir = tempfile::tempdir().unwrap();
        let (positions, _) = polygon_mesh();
        let error =
            write_polygon_mesh(&dir.path().join("a.obj"), &positions, &[vec![0, 1]]).unwrap_err();
        assert!(matches!(error, MeshError::InvalidMesh { .. }), "{error:?}");
        let error = write_polygon_mesh(&dir.path().join("a.obj"), &positions, &[vec![0, 1, 8]])
            .unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::IndexOutOfRange {
                    facet: 0,
                    index: 8,
                    ..
                }
            ),
            "{error:?}"
        );
        let error = write_polygon_mesh(&dir.path().join("a.dxf"), &positions, &[vec![0, 1, 2]])
            .unwrap_err();
        assert!(
            matches!(error, MeshError::UnknownFormat { ref extension, .. } if extension == "dxf")
        );
        let missing = dir.path().join("no/such/folder/a.obj");
        let error = write_polygon_mesh(&missing, &positions, &[vec![0, 1, 2]]).unwrap_err();
        assert!(matches!(error, MeshError::Write { .. }), "{error:?}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn atomic_writes_replace_whole_files_or_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        std::fs::write(&path, "old").unwrap();
        let error = write_atomically(&path, |out| {
            out.write_all(b"partial")?;
            Err(std::io::Error::other("disk full"))
        })
        .unwrap_err();
        assert_eq!(error.to_string(), "disk full");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "the temporary file is removed"
        );

        write_atomically(&path, |out| out.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn writability_is_checked_without_touching_anything() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        check_writable(&path).unwrap();
        assert!(!path.exists(), "nothing is created");
        std::fs::write(&path, "kept").unwrap();
        check_writable(&path).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "kept");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary left"
        );
        assert!(check_writable(&dir.path().join("no/such/folder/a.obj")).is_err());
        assert!(
            check_writable(dir.path()).is_err(),
            "a directory is no file"
        );
        assert!(
            check_writable(&dir.path().join("out.txt/")).is_err(),
            "a trailing separator"
        );
    }
}
