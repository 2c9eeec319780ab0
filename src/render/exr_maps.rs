//! The coverage maps as one multi-part OpenEXR file: one part per view, named by [`View::name`],
//! holding every channel of [`super::maps::CHANNELS`] under its plain name (id channels as 32-bit
//! unsigned integers, the others as 32-bit floats), losslessly compressed. `docs/exr.md` describes
//! the file for its readers.
//!
//! [`View::name`]: super::view::View::name

use super::maps::{ChannelData, ViewMaps};
use exr::prelude::*;
use std::io::Cursor;

/// Writes `maps` to `out` as one EXR part per view. The display window is the largest view raster;
/// each part's data window is its own raster at the origin. Nothing is written for an empty `maps`
/// (an EXR file needs at least one part) — an `InvalidInput` error is returned instead.
///
/// The maps are consumed: their channel buffers move into the EXR image without a copy, so the
/// peak memory is one set of maps plus the compressed file.
pub fn write_exr(maps: Vec<ViewMaps>, out: &mut dyn std::io::Write) -> std::io::Result<()> {
    if maps.is_empty() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "an EXR file needs at least one view",
        ));
    }
    let display = (
        maps.iter().map(|m| m.width).max().unwrap_or(1).max(1),
        maps.iter().map(|m| m.height).max().unwrap_or(1).max(1),
    );
    let layers: Vec<Layer<AnyChannels<FlatSamples>>> = maps
        .into_iter()
        .map(|m| {
            let channels = m
                .channels
                .into_iter()
                .map(|c| {
                    let samples = match c.data {
                        ChannelData::U32(v) => FlatSamples::U32(v),
                        ChannelData::F32(v) => FlatSamples::F32(v),
                    };
                    AnyChannel::new(c.name, samples)
                })
                .collect();
            Layer::new(
                (m.width, m.height),
                LayerAttributes::named(m.view.name()),
                Encoding::SMALL_LOSSLESS,
                AnyChannels::sort(channels),
            )
        })
        .collect();
    let image = Image::from_layers(
        ImageAttributes::new(IntegerBounds::from_dimensions(display)),
        layers,
    );
    let mut buffer = Cursor::new(Vec::new());
    image
        .write()
        .to_buffered(&mut buffer)
        .map_err(std::io::Error::other)?;
    out.write_all(buffer.get_ref())
}
