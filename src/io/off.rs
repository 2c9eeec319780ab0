//! Object File Format (OFF), ASCII and binary.
//!
//! ASCII: an optional header keyword (`OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF`, ...; 4-D and `nOFF`
//! variants are refused), the counts `nv nf [ne]` on the header line or the next one, then one vertex
//! per line (`x y z` and whatever per-vertex data follows, ignored) and one face per line
//! (`n i0 .. i(n-1)` and optional colour values, ignored). `#` comments and blank lines may appear
//! anywhere. Parsing is line-based because the number of per-vertex extras is not fixed.
//!
//! Binary (`OFF BINARY`): after the header line, int32 counts, float32 `x y z` per vertex, and per
//! face int32 `n`, `n` int32 indices, int32 colour count and that many float32. The spec says big-endian;
//! some writers (pmp-library) use little-endian, so when the big-endian counts cannot fit in the file
//! but little-endian ones can, little-endian is used.

use std::path::Path;

use glam::DVec3;

use super::text::{self, Lines};
use super::{MeshError, RawMesh};

pub(crate) fn parse(bytes: &[u8], path: &Path) -> Result<RawMesh, MeshError> {
    let parse_error = |line: usize, message: String| MeshError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let truncated = |message: String| MeshError::Truncated {
        path: path.to_path_buf(),
        message,
    };

    let mut lines = Lines::new(bytes);
    let (header_line, header) = next_meaningful(&mut lines)
        .ok_or_else(|| truncated("expected an OFF header".to_string()))?;
    let mut header_tokens = text::tokens(header).peekable();
    let first = header_tokens.peek().copied().unwrap_or_default();
    if text::parse_usize(first).is_none() {
        let Some(prefix) = first.strip_suffix(b"OFF") else {
            return Err(parse_error(
                header_line,
                format!("expected an OFF header, found {:?}", text::show(first)),
            ));
        };
        let rest = prefix.strip_prefix(b"ST").unwrap_or(prefix);
        let rest = rest.strip_prefix(b"C").unwrap_or(rest);
        let rest = rest.strip_prefix(b"N").unwrap_or(rest);
        if !rest.is_empty() {
            return Err(parse_error(
                header_line,
                format!(
                    "unsupported OFF variant {:?} (only 3-D OFF is read)",
                    text::show(first)
                ),
            ));
        }
        header_tokens.next();
        if header_tokens
            .peek()
            .is_some_and(|t| t.eq_ignore_ascii_case(b"BINARY"))
        {
            let normals = match prefix {
                b"" => false,
                b"N" => true,
                _ => {
                    return Err(parse_error(
                        header_line,
                        format!(
                            "binary {:?} is not supported (only OFF and NOFF)",
                            text::show(first)
                        ),
                    ));
                }
            };
            // The binary part starts right after the header line.
            return parse_binary(bytes, lines.offset(), normals, path);
        }
    }

    // Counts: the rest of the header line, or the next meaningful line.
    let (counts_line, counts): (usize, Vec<&[u8]>) = if header_tokens.peek().is_some() {
        (header_line, header_tokens.collect())
    } else {
        let (n, l) = next_meaningful(&mut lines)
            .ok_or_else(|| truncated("expected the counts line `nv nf ne`".to_string()))?;
        (n, text::tokens(l).collect())
    };
    let count = |i: usize, what: &str| {
        let token = counts.get(i).ok_or_else(|| {
            parse_error(
                counts_line,
                format!("expected the counts `nv nf ne`, the {what} is missing"),
            )
        })?;
        text::parse_usize(token).ok_or_else(|| {
            parse_error(
                counts_line,
                format!("{what} {:?} is not a count", text::show(token)),
            )
        })
    };
    let nv = count(0, "vertex count")?;
    let nf = count(1, "facet count")?;

    let mut positions = Vec::with_capacity(text::capped(nv, bytes.len(), 6));
    for vertex in 0..nv {
        let (line, content) = next_meaningful(&mut lines)
            .ok_or_else(|| truncated(format!("expected {nv} vertices, found {vertex}")))?;
        let mut xyz = [0.0; 3];
        let mut tokens = text::tokens(content);
        for (axis, slot) in xyz.iter_mut().enumerate() {
            let token = tokens.next().ok_or_else(|| {
                parse_error(
                    line,
                    format!("vertex {vertex}: expected 3 coordinates, found {axis}"),
                )
            })?;
            *slot = text::parse_f64(token).ok_or_else(|| {
                parse_error(
                    line,
                    format!("vertex {vertex}: {:?} is not a number", text::show(token)),
                )
            })?;
        }
        text::push_vertex(&mut positions, DVec3::from_array(xyz), path, Some(line))?;
    }

    let mut triangles = Vec::with_capacity(text::capped(nf, bytes.len(), 8));
    let mut polygons_triangulated = 0;
    let mut face_offsets = Vec::with_capacity(triangles.capacity());
    let mut polygon = Vec::new();
    for facet in 0..nf {
        let (line, content) = next_meaningful(&mut lines)
            .ok_or_else(|| truncated(format!("expected {nf} facets, found {facet}")))?;
        let mut tokens = text::tokens(content);
        let size_token = tokens.next().unwrap_or_default();
        let n = text::parse_usize(size_token).ok_or_else(|| {
            parse_error(
                line,
                format!(
                    "facet {facet}: {:?} is not a vertex count",
                    text::show(size_token)
                ),
            )
        })?;
        if n < 3 {
            return Err(text::short_polygon(path, line, facet, n));
        }
        polygon.clear();
        for k in 0..n {
            let token = tokens.next().ok_or_else(|| {
                parse_error(
                    line,
                    format!("facet {facet}: expected {n} vertex indices, found {k}"),
                )
            })?;
            let index = text::parse_i64(token).ok_or_else(|| {
                parse_error(
                    line,
                    format!(
                        "facet {facet}: {:?} is not a vertex index",
                        text::show(token)
                    ),
                )
            })?;
            polygon.push(checked_index(index, nv, facet, Some(line), path)?);
        }
        polygons_triangulated +=
            usize::from(text::push_face(&mut triangles, &mut face_offsets, &polygon));
    }
    Ok(RawMesh {
        positions,
        triangles,
        polygons_triangulated,
        face_offsets,
        path: path.to_path_buf(),
    })
}

/// The next line that is not blank once its `#` comment is removed, without the comment.
fn next_meaningful<'a>(lines: &mut Lines<'a>) -> Option<(usize, &'a [u8])> {
    lines
        .map(|(n, l)| (n, text::strip_comment(l)))
        .find(|(_, l)| l.iter().any(|b| !b.is_ascii_whitespace()))
}

/// `index` as a vertex id, or `IndexOutOfRange`.
fn checked_index(
    index: i64,
    vertices: usize,
    facet: usize,
    line: Option<usize>,
    path: &Path,
) -> Result<u32, MeshError> {
    match usize::try_from(index) {
        Ok(i) if i < vertices => Ok(i as u32),
        _ => Err(MeshError::IndexOutOfRange {
            path: path.to_path_buf(),
            facet,
            index,
            vertices,
            line,
        }),
    }
}

/// A bounds-checked reader of 4-byte words with a fixed byte order.
struct Words<'a> {
    bytes: &'a [u8],
    pos: usize,
    big_endian: bool,
    path: &'a Path,
}

impl Words<'_> {
    fn word(&mut self, what: &dyn Fn() -> String) -> Result<[u8; 4], MeshError> {
        let word = self
            .bytes
            .get(self.pos..self.pos + 4)
            .and_then(|w| <[u8; 4]>::try_from(w).ok())
            .ok_or_else(|| MeshError::Truncated {
                path: self.path.to_path_buf(),
                message: format!(
                    "expected {} at byte {}, the file has {} bytes",
                    what(),
                    self.pos,
                    self.bytes.len()
                ),
            })?;
        self.pos += 4;
        Ok(word)
    }

    fn int(&mut self, what: &dyn Fn() -> String) -> Result<i32, MeshError> {
        let w = self.word(what)?;
        Ok(if self.big_endian {
            i32::from_be_bytes(w)
        } else {
            i32::from_le_bytes(w)
        })
    }

    fn float(&mut self, what: &dyn Fn() -> String) -> Result<f32, MeshError> {
        let w = self.word(what)?;
        Ok(if self.big_endian {
            f32::from_be_bytes(w)
        } else {
            f32::from_le_bytes(w)
        })
    }

    fn count(&mut self, what: &dyn Fn() -> String) -> Result<usize, MeshError> {
        let offset = self.pos;
        let value = self.int(what)?;
        usize::try_from(value).map_err(|_| MeshError::Malformed {
            path: self.path.to_path_buf(),
            offset,
            message: format!("{} is negative ({value})", what()),
        })
    }
}

fn parse_binary(
    bytes: &[u8],
    start: usize,
    normals: bool,
    path: &Path,
) -> Result<RawMesh, MeshError> {
    let per_vertex = if normals { 24 } else { 12 };
    let plausible = |big_endian: bool| {
        let read = |at: usize| {
            let w = bytes.get(start + at..start + at + 4)?;
            let w = <[u8; 4]>::try_from(w).ok()?;
            usize::try_from(if big_endian {
                i32::from_be_bytes(w)
            } else {
                i32::from_le_bytes(w)
            })
            .ok()
        };
        let (nv, nf) = (read(0)?, read(4)?);
        let needed = 12 + nv.checked_mul(per_vertex)? + nf.checked_mul(16)?;
        (needed <= bytes.len() - start).then_some(())
    };
    let big_endian = plausible(true).is_some() || plausible(false).is_none();
    let mut words = Words {
        bytes,
        pos: start,
        big_endian,
        path,
    };

    let nv = words.count(&|| "the vertex count".to_string())?;
    let nf = words.count(&|| "the facet count".to_string())?;
    words.int(&|| "the edge count".to_string())?;

    let remaining = bytes.len().saturating_sub(words.pos);
    let mut positions = Vec::with_capacity(text::capped(nv, remaining, per_vertex));
    for vertex in 0..nv {
        let what = || format!("vertex {vertex} of {nv}");
        let mut xyz = [0.0; 3];
        for slot in &mut xyz {
            *slot = f64::from(words.float(&what)?);
        }
        if normals {
            for _ in 0..3 {
                words.float(&what)?;
            }
        }
        text::push_vertex(&mut positions, DVec3::from_array(xyz), path, None)?;
    }

    let remaining = bytes.len().saturating_sub(words.pos);
    let mut triangles = Vec::with_capacity(text::capped(nf, remaining, 16));
    let mut polygons_triangulated = 0;
    let mut face_offsets = Vec::with_capacity(triangles.capacity());
    let mut polygon = Vec::new();
    for facet in 0..nf {
        let what = || format!("facet {facet} of {nf}");
        let offset = words.pos;
        let n = words.count(&what)?;
        if n < 3 {
            return Err(MeshError::Malformed {
                path: path.to_path_buf(),
                offset,
                message: format!("facet {facet} has {n} vertices; at least 3 are needed"),
            });
        }
        polygon.clear();
        for _ in 0..n {
            let index = words.int(&what)?;
            polygon.push(checked_index(i64::from(index), nv, facet, None, path)?);
        }
        let colours = words.count(&what)?;
        for _ in 0..colours {
            words.float(&what)?;
        }
        polygons_triangulated +=
            usize::from(text::push_face(&mut triangles, &mut face_offsets, &polygon));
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

    const SQUARE: &str = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n";

    #[test]
    fn reads_header_variants_comments_blank_lines_and_colours() {
        let plain = read("a.off", format!("OFF\n4 2 0\n\n{SQUARE}3 0 1 2\n3 0 2 3\n")).unwrap();
        assert_eq!(plain.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(plain.positions[2], DVec3::new(1.0, 1.0, 0.0));

        let variants = [
            format!("OFF 4 1 0\n{SQUARE}4 0 1 2 3\n"),
            format!("# made by hand\nOFF\n# counts\n4 1\n\n{SQUARE}\n\n4 0 1 2 3 # quad\n"),
            "COFF\n4 1 0\n0 0 0 255 0 0 255\n1 0 0 255 0 0 255\n1 1 0 0 0 0 255\n0 1 0 1 1 1 1\n\
             4 0 1 2 3 0.5 0.5 0.5\n"
                .to_string(),
            "NOFF\n4 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n4 0 1 2 3\n"
                .to_string(),
            "CNOFF\r\n4 1 0\r\n0 0 0 0 0 1 1 1 1\r\n1 0 0 0 0 1 1 1 1\r\n1 1 0 0 0 1 1 1 1\r\n\
             0 1 0 0 0 1 1 1 1\r\n4 0 1 2 3 255 0 0\r\n"
                .to_string(),
            format!("4 1 0\n{SQUARE}4 0 1 2 3\n"),
        ];
        for text in variants {
            let raw = read("b.off", &text).unwrap();
            assert_eq!(raw.positions, plain.positions, "{text}");
            assert_eq!(raw.triangles, plain.triangles, "{text}");
            assert_eq!(raw.polygons_triangulated, 1, "{text}");
        }
    }

    #[test]
    fn keeps_all_significant_digits() {
        let raw = read(
            "d.off",
            "OFF\n3 1 0\n0.12345678901234567 -1e-300 3\n1 0 0\n0 1 0\n3 0 1 2\n",
        )
        .unwrap();
        assert_eq!(
            raw.positions[0],
            DVec3::new(0.12345678901234567, -1e-300, 3.0)
        );
    }

    #[test]
    fn reports_truncation_with_counts() {
        let error = read("t.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n").unwrap_err();
        assert!(matches!(error, MeshError::Truncated { .. }), "{error:?}");
        assert_eq!(
            message(&error, "t.off"),
            "t.off: file ends early: expected 4 vertices, found 2"
        );

        let error = read("t.off", format!("OFF\n4 2 0\n{SQUARE}3 0 1 2\n")).unwrap_err();
        assert_eq!(
            message(&error, "t.off"),
            "t.off: file ends early: expected 2 facets, found 1"
        );

        let error = read("t.off", "").unwrap_err();
        assert!(matches!(error, MeshError::Truncated { .. }), "{error:?}");
        let error = read("t.off", "OFF\n").unwrap_err();
        assert!(matches!(error, MeshError::Truncated { .. }), "{error:?}");
    }

    #[test]
    fn reports_malformed_lines() {
        let cases = [
            ("SPOOF\n", 1),
            ("4OFF\n1 1 0\n", 1),
            ("OFF\nfour 1 0\n", 2),
            ("OFF\n4\n", 2),
            ("OFF\n4 1 0\n0 0 0\n1 0\n", 4),
            ("OFF\n4 1 0\n0 0 0\n1 0 zero\n", 4),
            ("OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2\n", 7),
            ("OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 1\n", 7),
            ("OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 x\n", 7),
        ];
        for (text, line) in cases {
            let error = read("p.off", text).unwrap_err();
            assert!(
                matches!(error, MeshError::Parse { line: l, .. } if l == line),
                "{text:?}: {error:?}"
            );
        }
    }

    #[test]
    fn reports_indices_out_of_range_and_non_finite() {
        let error = read("r.off", format!("OFF\n4 2 0\n{SQUARE}3 0 1 2\n3 0 2 -1\n")).unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::IndexOutOfRange {
                    facet: 1,
                    index: -1,
                    vertices: 4,
                    line: Some(8),
                    ..
                }
            ),
            "{error:?}"
        );
        let error = read("r.off", format!("OFF\n4 1 0\n{SQUARE}3 0 1 4\n")).unwrap_err();
        assert_eq!(
            message(&error, "r.off"),
            "r.off:7: facet 0: vertex index 4 out of range (the file has 4 vertices)"
        );
        let error = read("n.off", "OFF\n3 1 0\n0 0 0\n1 NaN 0\n0 1 0\n3 0 1 2\n").unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::NonFinite {
                    vertex: 1,
                    line: Some(4),
                    ..
                }
            ),
            "{error:?}"
        );
    }

    /// A binary OFF of a unit square as two triangles (the second with a colour).
    fn binary(big_endian: bool) -> Vec<u8> {
        let mut bytes = b"OFF BINARY\n".to_vec();
        let int = |bytes: &mut Vec<u8>, v: i32| {
            bytes.extend(if big_endian {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            })
        };
        let float = |bytes: &mut Vec<u8>, v: f32| {
            bytes.extend(if big_endian {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            })
        };
        for v in [4, 2, 0] {
            int(&mut bytes, v);
        }
        for c in [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.5] {
            float(&mut bytes, c);
        }
        for v in [3, 0, 1, 2, 0, 3, 0, 2, 3, 1] {
            int(&mut bytes, v);
        }
        float(&mut bytes, 0.25);
        bytes
    }

    #[test]
    fn reads_binary_off_in_either_byte_order() {
        for big_endian in [true, false] {
            let raw = read("b.off", binary(big_endian)).unwrap();
            assert_eq!(raw.triangles, vec![[0, 1, 2], [0, 2, 3]]);
            assert_eq!(raw.positions[3], DVec3::new(0.0, 1.0, 0.5));
        }
        let bytes = binary(true);
        let error = read("b.off", &bytes[..bytes.len() - 6]).unwrap_err();
        assert!(matches!(error, MeshError::Truncated { .. }), "{error:?}");
        let mut bad = bytes.clone();
        let index_at = bad.len() - 12;
        bad[index_at..index_at + 4].copy_from_slice(&7i32.to_be_bytes());
        let error = read("b.off", &bad).unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::IndexOutOfRange {
                    facet: 1,
                    index: 7,
                    line: None,
                    ..
                }
            ),
            "{error:?}"
        );
    }
}
