//! # rectmesh
//!
//! Anisotropic polygonal surface remeshing after Pellenard, Morvan and Alliez, *Anisotropic Rectangular
//! Metric for Polygonal Surface Remeshing*. This crate holds the data model and the kernels: mesh intake
//! and repair, built-in shapes, the anisotropic rectangular metric (paper §3) and its L∞ geometry.
//! Kernels are plain functions over slices and dense ids; the engine that schedules them is the
//! `rectmesh-systems` crate.
//!
//! Conventions: angles are degrees at the interface (`Params`, command line, report) and radians
//! inside; geometry is `f64` (`glam::DVec3`); facets and vertices are dense `u32` ids.
//! The library never prints and keeps no global state.

pub mod components;
pub mod decomposition;
pub mod epoch;
pub mod io;
pub mod mesh;
pub mod meshing;
pub mod metric;
pub mod polymesh;
pub mod render;
pub mod rng;
pub mod shapes;
pub mod smoothing;
pub mod topology;

pub use mesh::TriMesh;
pub use polymesh::PolyMesh;
