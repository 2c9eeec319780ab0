//! Reading a polygon mesh as the file has it: faces kept as polygons, nothing repaired.

use std::path::Path;

use super::{MeshError, RawMesh, read_raw};
use crate::polymesh::PolyMesh;

/// Reads a mesh file (OBJ, OFF, PLY or STL, chosen by extension) as a [`PolyMesh`]: the file's
/// vertices in file order and its faces as polygons, in file order, each loop as written.
///
/// No repair: no welding, reordering, reorientation or removal of anything; a polygon that repeats
/// a vertex stays as written. Coordinates are parsed exactly as [`read_raw`] does, so a mesh written
/// by [`crate::io::write_polygon_mesh`] as OBJ, OFF or PLY reads back bit-identically (STL stores
/// `f32` triangles, each with three fresh vertices, so it reads back as a triangle soup).
///
/// Fails with the parsers' errors — `NotFound`, `UnknownFormat`, `Parse`/`Malformed`/`Truncated`,
/// `NonFinite` for a NaN or infinite coordinate, `IndexOutOfRange` for a face naming a missing
/// vertex — and with `Empty` when the file has no vertices or no faces.
pub fn load_polygon_mesh(path: &Path) -> Result<PolyMesh, MeshError> {
    polygon_mesh(read_raw(path)?)
}

/// The faces of a parsed mesh, rebuilt from their fan triangles.
pub(crate) fn polygon_mesh(raw: RawMesh) -> Result<PolyMesh, MeshError> {
    let RawMesh {
        positions,
        triangles,
        face_offsets,
        path,
        ..
    } = raw;
    let empty = |reason: &str| MeshError::Empty {
        path: path.clone(),
        reason: reason.to_string(),
    };
    if positions.is_empty() {
        return Err(empty("the file has no vertices"));
    }
    if face_offsets.is_empty() || triangles.is_empty() {
        return Err(empty("the file has no faces"));
    }
    if triangles.len() >= u32::MAX as usize {
        return Err(MeshError::TooLarge {
            path,
            message: format!("more than {} triangles", u32::MAX),
        });
    }
    let ends = face_offsets
        .iter()
        .skip(1)
        .map(|&o| o as usize)
        .chain(std::iter::once(triangles.len()));
    let polygons = face_offsets
        .iter()
        .zip(ends)
        .map(|(&start, end)| {
            // Face (v₀, v₁, …, v_{k−1}) was fanned into (v₀, vⱼ, vⱼ₊₁), j = 1 … k − 2.
            let fan = &triangles[start as usize..end];
            let mut polygon = Vec::with_capacity(fan.len() + 2);
            if let Some(first) = fan.first() {
                polygon.extend_from_slice(first);
                polygon.extend(fan[1..].iter().map(|t| t[2]));
            }
            polygon
        })
        .collect();
    Ok(PolyMesh {
        positions,
        polygons,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::testing::read;

    #[test]
    fn rebuilds_every_face_as_written() {
        let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\n\
                    f 1 2 3 4\nf 2 5 6\nf 4 3 6 5 2 1\nf 1 1 2\n";
        let mesh = polygon_mesh(read("a.obj", text).unwrap()).unwrap();
        assert_eq!(
            mesh.polygons,
            vec![
                vec![0, 1, 2, 3],
                vec![1, 4, 5],
                vec![3, 2, 5, 4, 1, 0],
                vec![0, 0, 1]
            ]
        );
        assert_eq!(mesh.positions.len(), 6);
    }

    #[test]
    fn refuses_files_without_faces() {
        let error = polygon_mesh(read("a.obj", "v 0 0 0\nv 1 0 0\n").unwrap()).unwrap_err();
        assert!(matches!(error, MeshError::Empty { .. }), "{error:?}");
        let error = polygon_mesh(read("a.off", "OFF\n0 0 0\n").unwrap()).unwrap_err();
        assert!(matches!(error, MeshError::Empty { .. }), "{error:?}");
    }
}
