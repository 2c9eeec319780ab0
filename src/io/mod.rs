//! Mesh intake and output: reading OBJ, OFF, PLY and STL files, validating and repairing them into a
//! clean [`TriMesh`], and writing polygon or triangle meshes back out atomically.
//!
//! # Why our own parsers
//! The formats are small, and a hand-written byte-level parser gives what the crates available
//! (`tobj`, `stl_io`, `ply-rs`) do not: 1-based line numbers (or byte offsets) in every error, typed
//! errors, allocation capped by what the file size can hold, and no extra dependencies to build. Each
//! parser reads the whole file into memory once and walks it with slice iterators; numbers are parsed
//! with `str::parse` on borrowed slices, so there is no per-token allocation.
//!
//! # Contract
//! - [`read_raw`] only parses: positions and triangles exactly as the file has them (polygons
//!   fan-triangulated, STL triangles as a soup of three fresh vertices each), and where each face's
//!   fan starts. Every returned index is in range and every coordinate finite, or an error says
//!   where not.
//! - [`load_polygon_mesh`] parses without triangulating or repairing: the file's faces as polygons.
//! - [`repair`] turns a [`RawMesh`] into a [`TriMesh`] that satisfies the invariants documented on it:
//!   no repeated or zero-area facets, every undirected edge in at most two facets, manifold vertices,
//!   consistent orientation per component and outward normals for closed components, no unused vertex.
//! - [`load`] is both, plus an [`IntakeReport`].
//! - No input makes any of them panic or allocate beyond a small multiple of the file size.

mod error;
mod obj;
mod off;
mod ply;
mod polygons;
mod repair;
mod stl;
#[cfg(test)]
mod testing;
mod text;
mod write;

use std::path::{Path, PathBuf};

use glam::DVec3;
use serde::Serialize;

use crate::mesh::TriMesh;

pub use error::MeshError;
pub use polygons::load_polygon_mesh;
pub use repair::{Repairs, repair};
pub use write::{check_writable, write_atomically, write_polygon_mesh, write_tri_mesh};

/// A mesh as parsed, before any repair.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawMesh {
    /// Vertex positions in file order (for STL, three per triangle).
    pub positions: Vec<DVec3>,
    /// Triangles in file order, polygons fan-triangulated in place.
    pub triangles: Vec<[u32; 3]>,
    /// How many faces of more than three vertices were fan-triangulated.
    pub polygons_triangulated: usize,
    /// `face_offsets[i]` is the index in `triangles` of face `i`'s first fan triangle, in file
    /// order: face `i` owns `triangles[face_offsets[i] .. face_offsets[i + 1]]` (the last face up to
    /// `triangles.len()`), one triangle per face for STL facets. Its loop is rebuilt from the fan
    /// (v₀, v₁, v₂), (v₀, v₂, v₃), … as v₀ v₁ v₂ v₃ … ([`load_polygon_mesh`] does).
    pub face_offsets: Vec<u32>,
    /// The file it came from (named in errors).
    pub path: PathBuf,
}

/// A loaded, repaired mesh.
#[derive(Clone, Debug)]
pub struct LoadedMesh {
    /// The repaired mesh.
    pub mesh: TriMesh,
    /// `facet_origin[i]` is the index of facet `i` of `mesh` in the file's triangulated face order;
    /// strictly increasing, with gaps where repair dropped facets.
    pub facet_origin: Vec<u32>,
    /// What the file held and what repair did.
    pub report: IntakeReport,
}

/// What the file held and what repair did to it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct IntakeReport {
    /// `obj`, `off`, `ply` or `stl`.
    pub format: String,
    /// Facets after triangulation, before repair.
    pub facets_in_file: usize,
    /// Vertices as stored (for STL, three per triangle).
    pub vertices_in_file: usize,
    /// Faces of more than three vertices that were fan-triangulated.
    pub polygons_triangulated: usize,
    /// What repair changed.
    pub repairs: Repairs,
}

/// A supported file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// Wavefront OBJ.
    Obj,
    /// Object File Format, ASCII or binary.
    Off,
    /// Stanford PLY, ASCII or binary.
    Ply,
    /// STL, ASCII or binary.
    Stl,
}

impl Format {
    /// The format named by the path's extension (case-insensitive).
    pub fn from_path(path: &Path) -> Result<Self, MeshError> {
        let extension = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match extension.as_deref() {
            Some("obj") => Ok(Self::Obj),
            Some("off") => Ok(Self::Off),
            Some("ply") => Ok(Self::Ply),
            Some("stl") => Ok(Self::Stl),
            other => Err(MeshError::UnknownFormat {
                path: path.to_path_buf(),
                extension: other.unwrap_or_default().to_string(),
            }),
        }
    }

    /// The lower-case extension, as used in [`IntakeReport::format`].
    pub fn name(self) -> &'static str {
        match self {
            Self::Obj => "obj",
            Self::Off => "off",
            Self::Ply => "ply",
            Self::Stl => "stl",
        }
    }
}

/// Reads, validates and repairs a mesh file.
pub fn load(path: &Path) -> Result<LoadedMesh, MeshError> {
    let format = Format::from_path(path)?;
    let raw = read_raw(path)?;
    let report_base = (
        raw.triangles.len(),
        raw.positions.len(),
        raw.polygons_triangulated,
    );
    let (mesh, facet_origin, repairs) = repair(raw)?;
    let (facets_in_file, vertices_in_file, polygons_triangulated) = report_base;
    Ok(LoadedMesh {
        mesh,
        facet_origin,
        report: IntakeReport {
            format: format.name().to_string(),
            facets_in_file,
            vertices_in_file,
            polygons_triangulated,
            repairs,
        },
    })
}

/// Parses a mesh file, the format chosen by its extension (case-insensitive).
pub fn read_raw(path: &Path) -> Result<RawMesh, MeshError> {
    let format = Format::from_path(path)?;
    let bytes = std::fs::read(path).map_err(|source| match source.kind() {
        std::io::ErrorKind::NotFound => MeshError::NotFound {
            path: path.to_path_buf(),
        },
        _ => MeshError::Io {
            path: path.to_path_buf(),
            source,
        },
    })?;
    parse(&bytes, format, path)
}

/// Parses the bytes of a mesh file held in memory; `path` is only used to name it in errors.
pub fn parse(bytes: &[u8], format: Format, path: &Path) -> Result<RawMesh, MeshError> {
    match format {
        Format::Obj => obj::parse(bytes, path),
        Format::Off => off::parse(bytes, path),
        Format::Ply => ply::parse(bytes, path),
        Format::Stl => stl::parse(bytes, path),
    }
}
