//! Stanford PLY: `ascii`, `binary_little_endian` and `binary_big_endian`.
//!
//! The `vertex` element supplies `x y z` (any scalar type); its other properties are skipped. The
//! `face` element supplies a list property named `vertex_indices` or `vertex_index` (any integer count
//! and index types); its other properties are skipped. Every other element is skipped property by
//! property, lists included, so elements may come in any order. Face indices are checked against the
//! header's vertex count.

use std::path::Path;

use glam::DVec3;

use super::text::{self, Lines};
use super::{MeshError, RawMesh};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_name(name: &[u8]) -> Option<Self> {
        Some(match name {
            b"char" | b"int8" => Self::I8,
            b"uchar" | b"uint8" => Self::U8,
            b"short" | b"int16" => Self::I16,
            b"ushort" | b"uint16" => Self::U16,
            b"int" | b"int32" => Self::I32,
            b"uint" | b"uint32" => Self::U32,
            b"float" | b"float32" => Self::F32,
            b"double" | b"float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Self::F32 | Self::F64)
    }
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

/// What a property feeds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Skip,
    Coordinate(usize),
    Indices,
}

#[derive(Debug)]
struct Property {
    kind: Kind,
    role: Role,
}

#[derive(Debug)]
struct Element {
    name: Vec<u8>,
    count: usize,
    line: usize,
    properties: Vec<Property>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Binary { big_endian: bool },
}

pub(crate) fn parse(bytes: &[u8], path: &Path) -> Result<RawMesh, MeshError> {
    let (encoding, elements, data_start, header_lines) = parse_header(bytes, path)?;
    let parse_error = |line: usize, message: String| MeshError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    for element in &elements {
        let has = |role| element.properties.iter().any(|p| p.role == role);
        let missing = match element.name.as_slice() {
            b"vertex" => (0..3)
                .find(|&axis| !has(Role::Coordinate(axis)))
                .map(|axis| {
                    format!(
                        "the vertex element has no scalar property {:?}",
                        ["x", "y", "z"][axis]
                    )
                }),
            b"face" if !has(Role::Indices) => {
                Some("the face element has no integer list property `vertex_indices`".to_string())
            }
            _ => None,
        };
        if let Some(message) = missing {
            return Err(parse_error(element.line, message));
        }
    }
    let vertices = elements
        .iter()
        .find(|e| e.name == b"vertex")
        .map_or(0, |e| e.count);
    let mut sink = Sink {
        positions: Vec::new(),
        triangles: Vec::new(),
        polygons_triangulated: 0,
        face_offsets: Vec::new(),
        polygon: Vec::new(),
        vertices,
        path,
    };
    let data = bytes.get(data_start..).unwrap_or_default();
    match encoding {
        Encoding::Ascii => read_ascii(data, header_lines, &elements, &mut sink)?,
        Encoding::Binary { big_endian } => {
            read_binary(data, data_start, big_endian, &elements, &mut sink)?;
        }
    }
    Ok(RawMesh {
        positions: sink.positions,
        triangles: sink.triangles,
        polygons_triangulated: sink.polygons_triangulated,
        face_offsets: sink.face_offsets,
        path: path.to_path_buf(),
    })
}

/// Returns the encoding, the elements, the byte offset of the data and the header's line count.
fn parse_header(
    bytes: &[u8],
    path: &Path,
) -> Result<(Encoding, Vec<Element>, usize, usize), MeshError> {
    let parse_error = |line: usize, message: String| MeshError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut lines = Lines::new(bytes);
    match lines.next().map(|(n, l)| (n, l.trim_ascii())) {
        Some((_, b"ply")) => {}
        Some((line, _)) => {
            return Err(parse_error(
                line,
                "expected `ply` on the first line".to_string(),
            ));
        }
        None => {
            return Err(MeshError::Truncated {
                path: path.to_path_buf(),
                message: "expected a PLY header".to_string(),
            });
        }
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    for (line, content) in lines.by_ref() {
        let mut tokens = text::tokens(content);
        let keyword = tokens.next().unwrap_or_default();
        match keyword {
            b"" | b"comment" | b"obj_info" => {}
            b"format" => {
                encoding = Some(match tokens.next().unwrap_or_default() {
                    b"ascii" => Encoding::Ascii,
                    b"binary_little_endian" => Encoding::Binary { big_endian: false },
                    b"binary_big_endian" => Encoding::Binary { big_endian: true },
                    other => {
                        return Err(parse_error(
                            line,
                            format!("unknown PLY format {:?}", text::show(other)),
                        ));
                    }
                });
            }
            b"element" => {
                let name = tokens.next().unwrap_or_default().to_vec();
                let count_token = tokens.next().unwrap_or_default();
                let count = text::parse_usize(count_token).ok_or_else(|| {
                    parse_error(
                        line,
                        format!("element count {:?} is not a count", text::show(count_token)),
                    )
                })?;
                elements.push(Element {
                    name,
                    count,
                    line,
                    properties: Vec::new(),
                });
            }
            b"property" => {
                let element = elements.last_mut().ok_or_else(|| {
                    parse_error(line, "a property before any element".to_string())
                })?;
                let type_error = |t: &[u8]| {
                    parse_error(line, format!("unknown property type {:?}", text::show(t)))
                };
                let first = tokens.next().unwrap_or_default();
                let kind = if first == b"list" {
                    let count_name = tokens.next().unwrap_or_default();
                    let item_name = tokens.next().unwrap_or_default();
                    let count =
                        Scalar::from_name(count_name).ok_or_else(|| type_error(count_name))?;
                    let item = Scalar::from_name(item_name).ok_or_else(|| type_error(item_name))?;
                    if !count.is_integer() {
                        return Err(parse_error(
                            line,
                            "a list count type must be an integer".to_string(),
                        ));
                    }
                    Kind::List { count, item }
                } else {
                    Kind::Scalar(Scalar::from_name(first).ok_or_else(|| type_error(first))?)
                };
                let name = tokens
                    .next()
                    .ok_or_else(|| parse_error(line, "the property has no name".to_string()))?;
                let role = match (element.name.as_slice(), name, kind) {
                    (b"vertex", b"x", Kind::Scalar(_)) => Role::Coordinate(0),
                    (b"vertex", b"y", Kind::Scalar(_)) => Role::Coordinate(1),
                    (b"vertex", b"z", Kind::Scalar(_)) => Role::Coordinate(2),
                    (b"face", b"vertex_indices" | b"vertex_index", Kind::List { item, .. })
                        if item.is_integer() =>
                    {
                        Role::Indices
                    }
                    _ => Role::Skip,
                };
                if role != Role::Skip && element.properties.iter().any(|p| p.role == role) {
                    return Err(parse_error(
                        line,
                        format!("property {:?} given twice", text::show(name)),
                    ));
                }
                element.properties.push(Property { kind, role });
            }
            b"end_header" => {
                let encoding = encoding.ok_or_else(|| {
                    parse_error(line, "the header has no `format` line".to_string())
                })?;
                return Ok((encoding, elements, lines.offset(), line));
            }
            other => {
                return Err(parse_error(
                    line,
                    format!("unknown PLY header keyword {:?}", text::show(other)),
                ));
            }
        }
    }
    Err(MeshError::Truncated {
        path: path.to_path_buf(),
        message: "the PLY header has no `end_header` line".to_string(),
    })
}

/// Collects vertices and faces as they are read.
struct Sink<'a> {
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    polygons_triangulated: usize,
    face_offsets: Vec<u32>,
    polygon: Vec<u32>,
    /// The header's vertex count, against which indices are checked.
    vertices: usize,
    path: &'a Path,
}

impl Sink<'_> {
    fn index(&mut self, index: i64, facet: usize, line: Option<usize>) -> Result<(), MeshError> {
        match usize::try_from(index) {
            Ok(i) if i < self.vertices => {
                self.polygon.push(i as u32);
                Ok(())
            }
            _ => Err(MeshError::IndexOutOfRange {
                path: self.path.to_path_buf(),
                facet,
                index,
                vertices: self.vertices,
                line,
            }),
        }
    }

    /// Ends a face; `Err(n)` when it has fewer than three vertices.
    fn end_face(&mut self) -> Result<(), usize> {
        if self.polygon.len() < 3 {
            return Err(self.polygon.len());
        }
        self.polygons_triangulated += usize::from(text::push_face(
            &mut self.triangles,
            &mut self.face_offsets,
            &self.polygon,
        ));
        self.polygon.clear();
        Ok(())
    }
}

/// The tokens of the data section with their line numbers.
struct Tokens<'a> {
    lines: Lines<'a>,
    /// What is left of the current line.
    rest: &'a [u8],
    line: usize,
    /// Lines before the data section.
    header_lines: usize,
}

impl<'a> Tokens<'a> {
    fn next(&mut self) -> Option<(&'a [u8], usize)> {
        loop {
            if let Some(start) = self.rest.iter().position(|b| !b.is_ascii_whitespace()) {
                let rest = &self.rest[start..];
                let end = rest
                    .iter()
                    .position(|b| b.is_ascii_whitespace())
                    .unwrap_or(rest.len());
                self.rest = &rest[end..];
                return Some((&rest[..end], self.line));
            }
            let (n, content) = self.lines.next()?;
            self.line = self.header_lines + n;
            self.rest = content;
        }
    }
}

fn read_ascii(
    data: &[u8],
    header_lines: usize,
    elements: &[Element],
    sink: &mut Sink,
) -> Result<(), MeshError> {
    let path = sink.path;
    let mut tokens = Tokens {
        lines: Lines::new(data),
        rest: &[],
        line: header_lines,
        header_lines,
    };
    for element in elements {
        if element.properties.is_empty() {
            continue;
        }
        let name = String::from_utf8_lossy(&element.name);
        reserve(element, data.len(), 2, sink);
        for item in 0..element.count {
            let mut xyz = [0.0; 3];
            let mut item_line = tokens.line;
            for property in &element.properties {
                let mut next = |what: &dyn std::fmt::Display| {
                    tokens.next().ok_or_else(|| MeshError::Truncated {
                        path: path.to_path_buf(),
                        message: format!(
                            "expected {} {name} elements, the file ends in {name} {item} ({what})",
                            element.count
                        ),
                    })
                };
                match property.kind {
                    Kind::Scalar(_) => {
                        let (token, line) = next(&"a value")?;
                        item_line = line;
                        if let Role::Coordinate(axis) = property.role {
                            xyz[axis] = text::parse_f64(token).ok_or_else(|| MeshError::Parse {
                                path: path.to_path_buf(),
                                line,
                                message: format!(
                                    "{name} {item}: {:?} is not a number",
                                    text::show(token)
                                ),
                            })?;
                        }
                    }
                    Kind::List { .. } => {
                        let (token, line) = next(&"a list count")?;
                        item_line = line;
                        let count = text::parse_usize(token).ok_or_else(|| MeshError::Parse {
                            path: path.to_path_buf(),
                            line,
                            message: format!(
                                "{name} {item}: {:?} is not a list count",
                                text::show(token)
                            ),
                        })?;
                        for i in 0..count {
                            let (token, line) =
                                next(&format_args!("item {} of a list of {count}", i + 1))?;
                            if property.role == Role::Indices {
                                let index =
                                    text::parse_i64(token).ok_or_else(|| MeshError::Parse {
                                        path: path.to_path_buf(),
                                        line,
                                        message: format!(
                                            "face {item}: {:?} is not a vertex index",
                                            text::show(token)
                                        ),
                                    })?;
                                sink.index(index, item, Some(line))?;
                            }
                        }
                        if property.role == Role::Indices {
                            sink.end_face()
                                .map_err(|n| text::short_polygon(path, line, item, n))?;
                        }
                    }
                }
            }
            if element.name == b"vertex" {
                text::push_vertex(
                    &mut sink.positions,
                    DVec3::from_array(xyz),
                    path,
                    Some(item_line),
                )?;
            }
        }
    }
    Ok(())
}

/// Reserves room for the vertex or face element, capped by what `bytes` could hold.
fn reserve(element: &Element, bytes: usize, min_item_bytes: usize, sink: &mut Sink) {
    let capacity = text::capped(
        element.count,
        bytes,
        min_item_bytes * element.properties.len(),
    );
    match element.name.as_slice() {
        b"vertex" => sink.positions.reserve(capacity),
        b"face" => {
            sink.triangles.reserve(capacity);
            sink.face_offsets.reserve(capacity);
        }
        _ => {}
    }
}

/// A bounds-checked reader of binary scalars.
struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    /// Offset of `data` in the file, for messages.
    base: usize,
    big_endian: bool,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let mut word: [u8; N] = self.data.get(self.pos..self.pos + N)?.try_into().ok()?;
        if self.big_endian {
            word.reverse();
        }
        self.pos += N;
        Some(word)
    }

    fn skip(&mut self, n: usize) -> Option<()> {
        (self.data.len() - self.pos >= n).then(|| self.pos += n)
    }

    fn float(&mut self, ty: Scalar) -> Option<f64> {
        Some(match ty {
            Scalar::F32 => f64::from(f32::from_le_bytes(self.take()?)),
            Scalar::F64 => f64::from_le_bytes(self.take()?),
            _ => self.int(ty)? as f64,
        })
    }

    fn int(&mut self, ty: Scalar) -> Option<i64> {
        Some(match ty {
            Scalar::I8 => i64::from(i8::from_le_bytes(self.take()?)),
            Scalar::U8 => i64::from(u8::from_le_bytes(self.take()?)),
            Scalar::I16 => i64::from(i16::from_le_bytes(self.take()?)),
            Scalar::U16 => i64::from(u16::from_le_bytes(self.take()?)),
            Scalar::I32 => i64::from(i32::from_le_bytes(self.take()?)),
            Scalar::U32 => i64::from(u32::from_le_bytes(self.take()?)),
            // Float list items or indices are refused by the header; a float read as an integer
            // here is one being skipped.
            Scalar::F32 => f32::from_le_bytes(self.take()?) as i64,
            Scalar::F64 => f64::from_le_bytes(self.take()?) as i64,
        })
    }
}

fn read_binary(
    data: &[u8],
    base: usize,
    big_endian: bool,
    elements: &[Element],
    sink: &mut Sink,
) -> Result<(), MeshError> {
    let path = sink.path;
    let mut reader = Reader {
        data,
        pos: 0,
        base,
        big_endian,
    };
    for element in elements {
        if element.properties.is_empty() {
            continue;
        }
        let name = String::from_utf8_lossy(&element.name);
        reserve(element, data.len(), 1, sink);
        for item in 0..element.count {
            let mut xyz = [0.0; 3];
            let truncated = |reader: &Reader| MeshError::Truncated {
                path: path.to_path_buf(),
                message: format!(
                    "expected {} {name} elements, the data of {name} {item} stops at byte {} (the file has {} bytes)",
                    element.count,
                    reader.base + reader.pos,
                    reader.base + reader.data.len()
                ),
            };
            for property in &element.properties {
                match (property.kind, property.role) {
                    (Kind::Scalar(ty), Role::Coordinate(axis)) => {
                        xyz[axis] = reader.float(ty).ok_or_else(|| truncated(&reader))?;
                    }
                    (Kind::Scalar(ty), _) => {
                        reader.skip(ty.size()).ok_or_else(|| truncated(&reader))?;
                    }
                    (
                        Kind::List {
                            count,
                            item: item_ty,
                        },
                        role,
                    ) => {
                        let offset = reader.base + reader.pos;
                        let n = reader.int(count).ok_or_else(|| truncated(&reader))?;
                        let n = usize::try_from(n).map_err(|_| MeshError::Malformed {
                            path: path.to_path_buf(),
                            offset,
                            message: format!("{name} {item}: negative list count {n}"),
                        })?;
                        if role == Role::Indices {
                            for _ in 0..n {
                                let index =
                                    reader.int(item_ty).ok_or_else(|| truncated(&reader))?;
                                sink.index(index, item, None)?;
                            }
                            sink.end_face().map_err(|n| MeshError::Malformed {
                                path: path.to_path_buf(),
                                offset,
                                message: format!(
                                    "face {item} has {n} vertices; at least 3 are needed"
                                ),
                            })?;
                        } else {
                            let bytes = n.saturating_mul(item_ty.size());
                            reader.skip(bytes).ok_or_else(|| truncated(&reader))?;
                        }
                    }
                }
            }
            if element.name == b"vertex" {
                text::push_vertex(&mut sink.positions, DVec3::from_array(xyz), path, None)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use crate::io::MeshError;
    use crate::io::testing::read;

    const SQUARE: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.5],
    ];

    #[test]
    fn reads_ascii_skipping_other_properties_and_elements() {
        let text = "ply\nformat ascii 1.0\ncomment hand made\nobj_info none\n\
                    element vertex 4\nproperty float x\nproperty uchar red\nproperty double y\n\
                    property list uchar float extra\nproperty int16 z\n\
                    element face 2\nproperty uchar flags\nproperty list uchar int vertex_indices\n\
                    property list int float texcoord\n\
                    element edge 1\nproperty list uchar int pair\nproperty int crease\n\
                    end_header\n\
                    0 9 0 0 0\n1 9 0 2 0.5 0.5 0\n1 9 1 0 0\n0 9 1 1 7 1\n\
                    1 3 0 1 2 0\n1 4 0 1 2 3 2 0.5 0.5\n\
                    2 0 1 5\n";
        let raw = read("a.ply", text).unwrap();
        assert_eq!(raw.positions.len(), 4);
        assert_eq!(raw.positions[3], DVec3::new(0.0, 1.0, 1.0));
        assert_eq!(raw.triangles, vec![[0, 1, 2], [0, 1, 2], [0, 2, 3]]);
        assert_eq!(raw.polygons_triangulated, 1);
    }

    /// A binary PLY of the square with the face element first, x y z as short / double / float.
    fn binary(big_endian: bool) -> Vec<u8> {
        let order = if big_endian {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        };
        let mut bytes = format!(
            "ply\r\nformat {order} 1.0\r\nelement face 2\r\nproperty list uint16 uint32 vertex_index\r\n\
             property list uchar double normal\r\nelement vertex 4\r\nproperty int16 x\r\n\
             property float64 y\r\nproperty float z\r\nproperty list int char flags\r\nend_header\r\n"
        )
        .into_bytes();
        let mut put = |word: &[u8]| {
            let mut word = word.to_vec();
            if big_endian {
                word.reverse();
            }
            bytes.extend(word);
        };
        for face in [&[0u32, 1, 2][..], &[0, 2, 3]] {
            put(&(face.len() as u16).to_le_bytes());
            for v in face {
                put(&v.to_le_bytes());
            }
            put(&[1]);
            put(&1.5f64.to_le_bytes());
        }
        for [x, y, z] in SQUARE {
            put(&(x as i16).to_le_bytes());
            put(&y.to_le_bytes());
            put(&(z as f32).to_le_bytes());
            put(&2i32.to_le_bytes());
            put(&[7, 7]);
        }
        bytes
    }

    #[test]
    fn reads_binary_in_either_byte_order_with_elements_in_any_order() {
        for big_endian in [false, true] {
            let raw = read("b.ply", binary(big_endian)).unwrap();
            assert_eq!(raw.positions, SQUARE.map(DVec3::from_array).to_vec());
            assert_eq!(raw.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        }
    }

    #[test]
    fn reports_truncated_binary_data_and_headers() {
        let bytes = binary(false);
        for cut in [bytes.len() - 1, bytes.len() - 20, 250] {
            let error = read("t.ply", &bytes[..cut]).unwrap_err();
            assert!(
                matches!(error, MeshError::Truncated { .. }),
                "{cut}: {error:?}"
            );
        }
        let error = read("t.ply", "ply\nformat ascii 1.0\nelement vertex 1\n").unwrap_err();
        assert!(matches!(error, MeshError::Truncated { .. }), "{error:?}");
        let error = read(
            "t.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nend_header\n0 0 0\n1 0\n",
        )
        .unwrap_err();
        assert!(matches!(error, MeshError::Truncated { .. }), "{error:?}");
        // A list count beyond the data: the message says which item of how long a list is missing.
        let error = read(
            "t.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nelement face 1\nproperty list uint int vertex_indices\n\
             end_header\n0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n",
        )
        .unwrap_err();
        assert!(
            matches!(&error, MeshError::Truncated { message, .. }
                if message.contains("face 0 (item 4 of a list of 4000000000)")),
            "{error:?}"
        );
    }

    #[test]
    fn reports_malformed_headers_and_data_with_lines() {
        let header =
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n";
        let cases = [
            ("plyx\n".to_string(), 1),
            ("ply\nformat utf8 1.0\n".to_string(), 2),
            ("ply\nproperty float x\n".to_string(), 2),
            (
                "ply\nformat ascii 1.0\nelement vertex many\n".to_string(),
                3,
            ),
            (format!("{header}property real z\nend_header\n"), 6),
            (format!("{header}end_header\n"), 3),
            (
                format!("{header}property float z\nelement face 1\nproperty int n\nend_header\n"),
                7,
            ),
            (format!("{header}property float z\nbogus\n"), 7),
            ("ply\nelement vertex 0\nend_header\n".to_string(), 3),
            (
                format!("{header}property float z\nend_header\n0 0 0\n1 zero 0\n0 1 0\n"),
                9,
            ),
            (
                format!(
                    "{header}property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                     end_header\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n"
                ),
                13,
            ),
        ];
        for (text, line) in cases {
            let error = read("p.ply", &text).unwrap_err();
            assert!(
                matches!(error, MeshError::Parse { line: l, .. } if l == line),
                "{text:?}: {error:?}"
            );
        }
    }

    #[test]
    fn reports_indices_out_of_range_non_finite_and_negative_counts() {
        let header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                      property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n";
        let error = read(
            "r.ply",
            format!("{header}0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 -3\n"),
        )
        .unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::IndexOutOfRange {
                    facet: 1,
                    index: -3,
                    vertices: 3,
                    line: Some(14),
                    ..
                }
            ),
            "{error:?}"
        );
        let error = read(
            "r.ply",
            format!("{header}0 0 0\n1 0 0\n0 inf 0\n3 0 1 2\n3 0 1 2\n"),
        )
        .unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::NonFinite {
                    vertex: 2,
                    line: Some(12),
                    ..
                }
            ),
            "{error:?}"
        );

        let mut bytes = binary(false);
        let data = bytes.len() - (2 * (2 + 12 + 1 + 8) + 4 * (2 + 8 + 4 + 4 + 2));
        bytes[data + 6..data + 10].copy_from_slice(&4u32.to_le_bytes());
        let error = read("r.ply", &bytes).unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::IndexOutOfRange {
                    facet: 0,
                    index: 4,
                    vertices: 4,
                    line: None,
                    ..
                }
            ),
            "{error:?}"
        );
        let mut bytes = binary(false);
        let flags = bytes.len() - 6;
        bytes[flags..flags + 4].copy_from_slice(&(-1i32).to_le_bytes());
        let error = read("r.ply", &bytes).unwrap_err();
        assert!(
            matches!(error, MeshError::Malformed { offset, .. } if offset == flags),
            "{error:?}"
        );
    }
}
