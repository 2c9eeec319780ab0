//! Wavefront OBJ: `v x y z [w]` and `f` statements with `v`, `v/vt`, `v//vn` or `v/vt/vn` corners,
//! positive (1-based) or negative (relative) indices. Every other statement (`vt vn vp l p o g s
//! mtllib usemtl`, unknown ones) and `#` comments are ignored.
//!
//! Positive indices may refer forward (to a `v` further down, which some exporters write); they are
//! checked once the whole file is read. Negative indices are relative to the vertices read so far and
//! are checked at once.

use std::path::Path;

use glam::DVec3;

use super::text::{self, Lines};
use super::{MeshError, RawMesh};

/// A face corner that referred past the vertices read so far; checked at the end.
struct ForwardRef {
    facet: usize,
    index: i64,
    line: usize,
}

pub(crate) fn parse(bytes: &[u8], path: &Path) -> Result<RawMesh, MeshError> {
    let parse_error = |line: usize, message: String| MeshError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    let mut polygons_triangulated = 0;
    let mut face_offsets = Vec::new();
    let mut polygon: Vec<u32> = Vec::new();
    let mut forward: Vec<ForwardRef> = Vec::new();
    let mut facet = 0;

    for (line, content) in Lines::new(bytes) {
        let mut tokens = text::tokens(text::strip_comment(content));
        match tokens.next() {
            Some(b"v") => {
                let mut xyz = [0.0; 3];
                for (axis, slot) in xyz.iter_mut().enumerate() {
                    let token = tokens.next().ok_or_else(|| {
                        parse_error(
                            line,
                            format!(
                                "vertex {}: expected 3 coordinates, found {axis}",
                                positions.len()
                            ),
                        )
                    })?;
                    *slot = text::parse_f64(token).ok_or_else(|| {
                        parse_error(
                            line,
                            format!(
                                "vertex {}: {:?} is not a number",
                                positions.len(),
                                text::show(token)
                            ),
                        )
                    })?;
                }
                text::push_vertex(&mut positions, DVec3::from_array(xyz), path, Some(line))?;
            }
            Some(b"f") => {
                polygon.clear();
                for token in tokens {
                    let head = token.split(|&b| b == b'/').next().unwrap_or(token);
                    let index = text::parse_i64(head).ok_or_else(|| {
                        parse_error(
                            line,
                            format!(
                                "facet {facet}: {:?} is not a vertex index",
                                text::show(token)
                            ),
                        )
                    })?;
                    let count = positions.len() as i64;
                    let resolved = match index {
                        0 => {
                            return Err(parse_error(
                                line,
                                format!(
                                    "facet {facet}: vertex index 0 is invalid (OBJ counts from 1)"
                                ),
                            ));
                        }
                        i if i < 0 => count + i,
                        i => {
                            if i > count {
                                forward.push(ForwardRef { facet, index, line });
                            }
                            i - 1
                        }
                    };
                    if resolved < 0 {
                        return Err(MeshError::IndexOutOfRange {
                            path: path.to_path_buf(),
                            facet,
                            index,
                            vertices: positions.len(),
                            line: Some(line),
                        });
                    }
                    // Indices beyond u32 are out of range for any mesh we can hold.
                    polygon.push(u32::try_from(resolved).unwrap_or(u32::MAX));
                }
                if polygon.len() < 3 {
                    return Err(text::short_polygon(path, line, facet, polygon.len()));
                }
                polygons_triangulated +=
                    usize::from(text::push_face(&mut triangles, &mut face_offsets, &polygon));
                facet += 1;
            }
            _ => {}
        }
    }

    let vertices = positions.len();
    if let Some(bad) = forward.iter().find(|r| r.index > vertices as i64) {
        return Err(MeshError::IndexOutOfRange {
            path: path.to_path_buf(),
            facet: bad.facet,
            index: bad.index,
            vertices,
            line: Some(bad.line),
        });
    }
    Ok(RawMesh {
        positions,
        triangles,
        polygons_triangulated,
        face_offsets,
        path: path.to_path_buf(),
    })
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use crate::io::MeshError;
    use crate::io::testing::{message, read};

    #[test]
    fn reads_every_corner_form_and_ignores_other_statements() {
        let text = "# comment\nmtllib a.mtl\no thing\ng group\ns 1\nusemtl m\n\
                    v 0 0 0\nv 1 0 0 # trailing comment\nv 1 1 0\nv 0 1 0 1.0\n\
                    vt 0 0\nvn 0 0 1\nvp 0.5\nl 1 2\nunknown statement here\n\
                    f 1 2 3\nf 1/1 3/1 4/1\nf 1//1 2//1 4//1\nf 2/1/1 3/1/1 4/1/1\nf -4 -3 -2 -1\n";
        let raw = read("a.obj", text).unwrap();
        assert_eq!(raw.positions.len(), 4);
        assert_eq!(raw.positions[1], DVec3::new(1.0, 0.0, 0.0));
        assert_eq!(
            raw.triangles,
            vec![
                [0, 1, 2],
                [0, 2, 3],
                [0, 1, 3],
                [1, 2, 3],
                [0, 1, 2],
                [0, 2, 3]
            ]
        );
        assert_eq!(raw.polygons_triangulated, 1);
    }

    #[test]
    fn accepts_forward_references_and_crlf() {
        let raw = read("a.obj", "f 1 2 3\r\nv 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\n").unwrap();
        assert_eq!(raw.triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn reports_malformed_lines() {
        let error = read("bad.obj", "v 0 0 0\nv 1 0 0\nv 1 x 0\n").unwrap_err();
        assert!(
            matches!(error, MeshError::Parse { line: 3, .. }),
            "{error:?}"
        );
        assert_eq!(
            message(&error, "bad.obj"),
            "bad.obj:3: vertex 2: \"x\" is not a number"
        );

        let error = read("bad.obj", "v 0 0\n").unwrap_err();
        assert!(
            matches!(error, MeshError::Parse { line: 1, .. }),
            "{error:?}"
        );

        let error = read("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n").unwrap_err();
        assert!(
            matches!(error, MeshError::Parse { line: 4, .. }),
            "{error:?}"
        );

        let error = read("bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n").unwrap_err();
        assert!(
            matches!(error, MeshError::Parse { line: 3, .. }),
            "{error:?}"
        );

        let error = read("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 a 3\n").unwrap_err();
        assert!(
            matches!(error, MeshError::Parse { line: 4, .. }),
            "{error:?}"
        );
    }

    #[test]
    fn reports_indices_out_of_range() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n\nf 1 2 9\n";
        let error = read("range.obj", text).unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::IndexOutOfRange {
                    facet: 1,
                    index: 9,
                    vertices: 3,
                    line: Some(6),
                    ..
                }
            ),
            "{error:?}"
        );
        assert_eq!(
            message(&error, "range.obj"),
            "range.obj:6: facet 1: vertex index 9 out of range (the file has 3 vertices)"
        );
        let error = read("range.obj", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\n").unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::IndexOutOfRange {
                    facet: 0,
                    index: -3,
                    vertices: 2,
                    line: Some(3),
                    ..
                }
            ),
            "{error:?}"
        );
    }

    #[test]
    fn reports_non_finite_coordinates() {
        for value in ["nan", "inf", "-infinity", "1e999"] {
            let error = read("nan.obj", format!("v 0 0 0\nv 0 {value} 0\n")).unwrap_err();
            assert!(
                matches!(
                    error,
                    MeshError::NonFinite {
                        vertex: 1,
                        line: Some(2),
                        ..
                    }
                ),
                "{value}: {error:?}"
            );
        }
    }
}
