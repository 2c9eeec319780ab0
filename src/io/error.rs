//! The typed errors of mesh intake and output.

use std::path::{Path, PathBuf};

/// Everything that can go wrong reading, repairing or writing a mesh file.
///
/// Every variant names the file; text-format errors also name the 1-based line, binary-format errors
/// the byte offset. Vertex and facet numbers are 0-based positions in the file's own order (facets
/// counted as the file's faces, before triangulation); an out-of-range `index` is shown as written in
/// the file (so 1-based or negative for OBJ).
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file does not exist.
    #[error("{}: file not found", .path.display())]
    NotFound { path: PathBuf },

    /// The file exists but could not be read.
    #[error("{}: cannot read: {source}", .path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },

    /// The extension names no supported format.
    #[error(
        "{}: unknown mesh format {extension:?} (expected .obj, .off, .ply or .stl)",
        .path.display()
    )]
    UnknownFormat { path: PathBuf, extension: String },

    /// Malformed text (in a text format or a PLY header).
    #[error("{}:{line}: {message}", .path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },

    /// Malformed binary data.
    #[error("{}: byte {offset}: {message}", .path.display())]
    Malformed {
        path: PathBuf,
        offset: usize,
        message: String,
    },

    /// The file ends before the data it announces.
    #[error("{}: file ends early: {message}", .path.display())]
    Truncated { path: PathBuf, message: String },

    /// A NaN or infinite coordinate.
    #[error("{}: vertex {vertex} has a non-finite coordinate", at(.path, .line))]
    NonFinite {
        path: PathBuf,
        vertex: usize,
        line: Option<usize>,
    },

    /// A facet names a vertex the file does not have.
    #[error(
        "{}: facet {facet}: vertex index {index} out of range (the file has {vertices} vertices)",
        at(.path, .line)
    )]
    IndexOutOfRange {
        path: PathBuf,
        facet: usize,
        index: i64,
        vertices: usize,
        line: Option<usize>,
    },

    /// No vertices, no facets, or nothing left after repair.
    #[error("{}: empty mesh: {reason}", .path.display())]
    Empty { path: PathBuf, reason: String },

    /// More vertices or facets than `u32` ids can address.
    #[error("{}: too large: {message}", .path.display())]
    TooLarge { path: PathBuf, message: String },

    /// The mesh handed to a writer cannot be written (e.g. a polygon with fewer than 3 vertices).
    #[error("{}: cannot write: {message}", .path.display())]
    InvalidMesh { path: PathBuf, message: String },

    /// Writing the output file failed.
    #[error("{}: cannot write: {source}", .path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// `path:line` or just `path`.
fn at(path: &Path, line: &Option<usize>) -> String {
    match line {
        Some(line) => format!("{}:{line}", path.display()),
        None => path.display().to_string(),
    }
}
