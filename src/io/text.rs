//! Byte-level helpers shared by the parsers: line and token iteration without allocation, number
//! parsing on slices, and shared construction of the triangle list.

use std::path::Path;

use glam::DVec3;

use super::MeshError;

/// Lines of a byte buffer as `(1-based line number, content)`, the terminator (`\n` or `\r\n`) removed.
#[derive(Debug, Clone)]
pub(crate) struct Lines<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Self {
            bytes,
            pos: 0,
            line: 0,
        }
    }

    /// Byte offset just past the last line returned.
    pub(crate) fn offset(&self) -> usize {
        self.pos
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a [u8]);

    fn next(&mut self) -> Option<Self::Item> {
        let rest = self.bytes.get(self.pos..).filter(|r| !r.is_empty())?;
        let (content, advance) = match rest.iter().position(|&b| b == b'\n') {
            Some(end) => (&rest[..end], end + 1),
            None => (rest, rest.len()),
        };
        self.pos += advance;
        self.line += 1;
        Some((self.line, content.strip_suffix(b"\r").unwrap_or(content)))
    }
}

/// The whitespace-separated tokens of a line.
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

/// `line` up to a `#` comment.
pub(crate) fn strip_comment(line: &[u8]) -> &[u8] {
    match line.iter().position(|&b| b == b'#') {
        Some(hash) => &line[..hash],
        None => line,
    }
}

/// The text of a token for messages (lossy, shortened).
pub(crate) fn show(token: &[u8]) -> String {
    let text = String::from_utf8_lossy(token);
    if text.chars().count() > 40 {
        format!("{}...", text.chars().take(40).collect::<String>())
    } else {
        text.into_owned()
    }
}

pub(crate) fn parse_f64(token: &[u8]) -> Option<f64> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

pub(crate) fn parse_i64(token: &[u8]) -> Option<i64> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

pub(crate) fn parse_usize(token: &[u8]) -> Option<usize> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

/// A capacity for `announced` items that the remaining `bytes` could hold at `min_item_bytes` each,
/// so a lying header cannot force a huge allocation.
pub(crate) fn capped(announced: usize, bytes: usize, min_item_bytes: usize) -> usize {
    announced.min(bytes / min_item_bytes.max(1))
}

/// Appends a vertex, checking that it is finite and that `u32` ids still suffice.
pub(crate) fn push_vertex(
    positions: &mut Vec<DVec3>,
    p: DVec3,
    path: &Path,
    line: Option<usize>,
) -> Result<(), MeshError> {
    if !p.is_finite() {
        return Err(MeshError::NonFinite {
            path: path.to_path_buf(),
            vertex: positions.len(),
            line,
        });
    }
    if positions.len() >= u32::MAX as usize {
        return Err(MeshError::TooLarge {
            path: path.to_path_buf(),
            message: format!("more than {} vertices", u32::MAX),
        });
    }
    positions.push(p);
    Ok(())
}

/// Fan-triangulates a polygon of already validated vertex ids onto `triangles`.
///
/// Returns whether the polygon had more than three vertices (and so counts as triangulated). The caller
/// guarantees `polygon.len() >= 3`.
pub(crate) fn push_polygon(triangles: &mut Vec<[u32; 3]>, polygon: &[u32]) -> bool {
    if let Some((&first, rest)) = polygon.split_first() {
        triangles.extend(rest.windows(2).map(|w| [first, w[0], w[1]]));
    }
    polygon.len() > 3
}

/// Records where face `polygon`'s fan starts in `face_offsets`, then fan-triangulates it onto
/// `triangles` (see [`push_polygon`], whose result it returns).
pub(crate) fn push_face(
    triangles: &mut Vec<[u32; 3]>,
    face_offsets: &mut Vec<u32>,
    polygon: &[u32],
) -> bool {
    // More than u32::MAX triangles is refused as too large by every consumer; saturate meanwhile.
    face_offsets.push(u32::try_from(triangles.len()).unwrap_or(u32::MAX));
    push_polygon(triangles, polygon)
}

/// The error for a polygon with fewer than three vertices, as a text-format `Parse` error.
pub(crate) fn short_polygon(path: &Path, line: usize, facet: usize, n: usize) -> MeshError {
    MeshError::Parse {
        path: path.to_path_buf(),
        line,
        message: format!("facet {facet} has {n} vertices; at least 3 are needed"),
    }
}
