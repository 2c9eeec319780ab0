//! Pictures, plots and EXR maps of every stage, for people who would rather look than read.
//!
//! Plain functions over the stages' data: a surface is rasterised orthographically from one of seven
//! [`View`]s into a per-pixel facet buffer, which the EXR maps, the PNG pictures and the plots read.
//! Nothing here prints or touches the file system except through the writers the caller passes.

pub mod canvas;
pub mod exr_maps;
pub mod font;
pub mod maps;
pub mod pictures;
pub mod plot;
pub mod raster;
pub mod view;

pub use canvas::{Canvas, Rgb};
pub use view::{Camera, View};
