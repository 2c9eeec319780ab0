//! Stage 3: meshing (paper §5).
//!
//! [`partition`] floods the surface from the placed generators (an anisotropic discrete Voronoi
//! partition) and repairs regions into topological disks; [`extract`] builds the polygon mesh
//! induced by the partition and its meta-vertices; [`collapse`] removes short edges in the local
//! metric; [`quality`] measures any polygon mesh against a reference surface.
pub mod quality;
