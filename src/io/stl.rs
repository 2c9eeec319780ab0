//! STL, binary and ASCII. Every triangle gets three fresh vertices (a soup); repair welds them.
//!
//! A file is binary when `84 + 50·n` equals its size, `n` being the little-endian facet count at byte
//! 80, even if it begins with `solid` (many binary writers put that in the header). Otherwise a file
//! beginning with `solid` is ASCII — unless it is shorter than its announced facets and control bytes
//! follow the header, which makes it a truncated binary file — and any other is binary (trailing bytes
//! after the announced facets are ignored). ASCII keywords are matched case-insensitively; a loop of more than three vertices is
//! fan-triangulated. Normals and attribute bytes are ignored.

use std::path::Path;

use glam::DVec3;

use super::text::{self, Lines};
use super::{MeshError, RawMesh};

pub(crate) fn parse(bytes: &[u8], path: &Path) -> Result<RawMesh, MeshError> {
    let announced = bytes
        .get(80..84)
        .and_then(|w| <[u8; 4]>::try_from(w).ok())
        .map(u32::from_le_bytes);
    let binary_size = announced.map(|n| 84 + 50 * u64::from(n));
    let starts_solid = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .and_then(|start| bytes.get(start..start + 5))
        .is_some_and(|w| w.eq_ignore_ascii_case(b"solid"));
    let truncated = |n: u32, size: u64| MeshError::Truncated {
        path: path.to_path_buf(),
        message: format!(
            "the binary STL header announces {n} facets ({size} bytes), the file has {} bytes",
            bytes.len()
        ),
    };
    match (announced, binary_size) {
        (Some(n), Some(size)) if size == bytes.len() as u64 => parse_binary(bytes, n, path),
        // A `solid` header over binary data that is too short for its announced facets is a
        // truncated binary file, not broken ASCII.
        (Some(n), Some(size)) if starts_solid && size > bytes.len() as u64 && !is_text(bytes) => {
            Err(truncated(n, size))
        }
        _ if starts_solid => parse_ascii(bytes, path),
        (Some(n), Some(size)) => {
            if size > bytes.len() as u64 {
                Err(truncated(n, size))
            } else {
                parse_binary(bytes, n, path)
            }
        }
        _ => Err(MeshError::Truncated {
            path: path.to_path_buf(),
            message: format!(
                "a binary STL needs an 84-byte header, the file has {} bytes",
                bytes.len()
            ),
        }),
    }
}

/// Whether the bytes after the 80-byte header (the first 512 of them) look like STL text: no
/// control byte but whitespace (bytes above ASCII are allowed, for UTF-8 names). Binary data holds
/// some: the facet count has a zero high byte below 2²⁴ facets, and so do most floats' encodings.
fn is_text(bytes: &[u8]) -> bool {
    bytes
        .iter()
        .skip(80)
        .take(512)
        .all(|&b| b >= 0x20 || b.is_ascii_whitespace())
}

/// Reads `n` facets; the caller checked that the file holds them.
fn parse_binary(bytes: &[u8], n: u32, path: &Path) -> Result<RawMesh, MeshError> {
    let n = n as usize;
    let facets = bytes.get(84..).unwrap_or_default().chunks_exact(50).take(n);
    let mut positions = Vec::with_capacity(3 * facets.len());
    let mut triangles = Vec::with_capacity(facets.len());
    for facet in facets {
        let first = positions.len() as u32;
        for corner in facet[12..48].chunks_exact(12) {
            let mut xyz = [0.0; 3];
            for (slot, word) in xyz.iter_mut().zip(corner.chunks_exact(4)) {
                let word: [u8; 4] = word.try_into().unwrap_or_default();
                *slot = f64::from(f32::from_le_bytes(word));
            }
            text::push_vertex(&mut positions, DVec3::from_array(xyz), path, None)?;
        }
        triangles.push([first, first + 1, first + 2]);
    }
    let face_offsets = (0..triangles.len() as u32).collect();
    Ok(RawMesh {
        positions,
        triangles,
        polygons_triangulated: 0,
        face_offsets,
        path: path.to_path_buf(),
    })
}

fn parse_ascii(bytes: &[u8], path: &Path) -> Result<RawMesh, MeshError> {
    let parse_error = |line: usize, message: String| MeshError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    let mut polygons_triangulated = 0;
    let mut face_offsets = Vec::new();
    // The open facet's number and first line; `polygon` holds its loop's vertex ids.
    let mut open: Option<(usize, usize)> = None;
    let mut polygon: Vec<u32> = Vec::new();
    let mut facet = 0;
    for (line, content) in Lines::new(bytes) {
        let mut tokens = text::tokens(content);
        let Some(keyword) = tokens.next() else {
            continue;
        };
        let is = |word: &[u8]| keyword.eq_ignore_ascii_case(word);
        if is(b"solid") || is(b"endsolid") || is(b"outer") || is(b"endloop") {
            continue;
        }
        if is(b"facet") {
            if open.is_some() {
                return Err(parse_error(
                    line,
                    format!("facet {facet} is not closed by `endfacet`"),
                ));
            }
            open = Some((facet, line));
            polygon.clear();
        } else if is(b"vertex") {
            if open.is_none() {
                return Err(parse_error(line, "`vertex` outside a facet".to_string()));
            }
            let mut xyz = [0.0; 3];
            for (axis, slot) in xyz.iter_mut().enumerate() {
                let token = tokens.next().ok_or_else(|| {
                    parse_error(
                        line,
                        format!("facet {facet}: expected 3 coordinates, found {axis}"),
                    )
                })?;
                *slot = text::parse_f64(token).ok_or_else(|| {
                    parse_error(
                        line,
                        format!("facet {facet}: {:?} is not a number", text::show(token)),
                    )
                })?;
            }
            polygon.push(positions.len() as u32);
            text::push_vertex(&mut positions, DVec3::from_array(xyz), path, Some(line))?;
        } else if is(b"endfacet") {
            if open.take().is_none() {
                return Err(parse_error(line, "`endfacet` without `facet`".to_string()));
            }
            if polygon.len() < 3 {
                return Err(text::short_polygon(path, line, facet, polygon.len()));
            }
            polygons_triangulated +=
                usize::from(text::push_face(&mut triangles, &mut face_offsets, &polygon));
            facet += 1;
        } else {
            return Err(parse_error(
                line,
                format!("unexpected {:?} in an ASCII STL", text::show(keyword)),
            ));
        }
    }
    if let Some((facet, line)) = open {
        return Err(MeshError::Truncated {
            path: path.to_path_buf(),
            message: format!("facet {facet} (from line {line}) has no `endfacet`"),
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
    use crate::io::testing::read;

    fn binary(header: &[u8], triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
        let mut bytes = header.to_vec();
        bytes.resize(80, b' ');
        bytes.extend((triangles.len() as u32).to_le_bytes());
        for t in triangles {
            bytes.extend([0u8; 12]);
            for c in t.iter().flatten() {
                bytes.extend(c.to_le_bytes());
            }
            bytes.extend([0u8; 2]);
        }
        bytes
    }

    const TWO: [[[f32; 3]; 3]; 2] = [
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]],
        [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.25]],
    ];

    #[test]
    fn reads_binary_as_a_soup_even_with_a_solid_header() {
        for header in [&b"solid binary really"[..], b"exported"] {
            let raw = read("b.stl", binary(header, &TWO)).unwrap();
            assert_eq!(raw.positions.len(), 6);
            assert_eq!(raw.positions[5], DVec3::new(0.0, 1.0, 0.25));
            assert_eq!(raw.triangles, vec![[0, 1, 2], [3, 4, 5]]);
        }
    }

    #[test]
    fn reports_truncated_binary() {
        let bytes = binary(b"exported", &TWO);
        let error = read("t.stl", &bytes[..bytes.len() - 1]).unwrap_err();
        assert!(matches!(error, MeshError::Truncated { .. }), "{error:?}");
        let error = read("t.stl", &bytes[..40]).unwrap_err();
        assert!(matches!(error, MeshError::Truncated { .. }), "{error:?}");
        // Many binary writers begin the header with `solid`: truncated, such a file is still
        // reported as a truncated binary STL, not as malformed ASCII.
        let solid = binary(b"solid part", &TWO);
        let error = read("t.stl", &solid[..solid.len() - 30]).unwrap_err();
        assert!(
            matches!(&error, MeshError::Truncated { message, .. } if message.contains("announces 2 facets")),
            "{error:?}"
        );
        let mut nan = bytes.clone();
        nan[84 + 50 + 12 + 4..84 + 50 + 12 + 8].copy_from_slice(&f32::NAN.to_le_bytes());
        let error = read("t.stl", &nan).unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::NonFinite {
                    vertex: 3,
                    line: None,
                    ..
                }
            ),
            "{error:?}"
        );
    }

    #[test]
    fn reads_ascii_case_insensitively_and_fans_polygons() {
        let text = "solid two\n  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n\
                    vertex 1 0 0\n vertex 1 1 0\n endloop\n endfacet\n\
                    FACET NORMAL 0 0 1\nOUTER LOOP\nVERTEX 0 0 0\nVERTEX 1 1 0\nVERTEX 0 1 0\n\
                    VERTEX -1 1 0\nENDLOOP\nENDFACET\nendsolid two\nsolid more\nendsolid\n";
        let raw = read("a.stl", text).unwrap();
        assert_eq!(raw.positions.len(), 7);
        assert_eq!(raw.triangles, vec![[0, 1, 2], [3, 4, 5], [3, 5, 6]]);
        assert_eq!(raw.polygons_triangulated, 1);
    }

    #[test]
    fn reports_malformed_and_truncated_ascii() {
        let head = "solid x\nfacet normal 0 0 1\nouter loop\n";
        let cases = [
            (format!("{head}vertex 0 0\n"), 4),
            (format!("{head}vertex 0 0 q\n"), 4),
            (
                format!("{head}vertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\n"),
                7,
            ),
            (format!("{head}vertex 0 0 0\nfacet normal 0 0 1\n"), 5),
            ("solid x\nvertex 0 0 0\n".to_string(), 2),
            ("solid x\nendfacet\n".to_string(), 2),
            ("solid x\nfoo\n".to_string(), 2),
        ];
        for (text, line) in cases {
            let error = read("p.stl", &text).unwrap_err();
            assert!(
                matches!(error, MeshError::Parse { line: l, .. } if l == line),
                "{text:?}: {error:?}"
            );
        }
        let error = read("p.stl", format!("{head}vertex 0 0 0\n")).unwrap_err();
        assert!(matches!(error, MeshError::Truncated { .. }), "{error:?}");
        let error = read("p.stl", format!("{head}vertex 0 nan 0\n")).unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::NonFinite {
                    vertex: 0,
                    line: Some(4),
                    ..
                }
            ),
            "{error:?}"
        );
    }
}
