//! PNG images (the residual height map of the cutting simulation): a pure writer into `impl Write`
//! through the `png` crate, 8 bits per channel, no time stamp or other ancillary chunk, so the bytes
//! depend only on the pixels.

use std::io::{self, Write};

/// Pixel layout of [`write_png`]'s `data`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channels {
    /// One byte per pixel.
    Grey,
    /// Three bytes per pixel, red, green, blue.
    Rgb,
}

/// Writes a `width × height` image whose rows (top first) are packed in `data`.
pub fn write_png<W: Write>(w: W, width: u32, height: u32, channels: Channels, data: &[u8]) -> io::Result<()> {
    let per = match channels {
        Channels::Grey => 1,
        Channels::Rgb => 3,
    };
    if data.len() != width as usize * height as usize * per {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} bytes for a {width}x{height} image with {per} channels", data.len()),
        ));
    }
    let mut enc = png::Encoder::new(w, width, height);
    enc.set_color(match channels {
        Channels::Grey => png::ColorType::Grayscale,
        Channels::Rgb => png::ColorType::Rgb,
    });
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(io::Error::other)?;
    writer.write_image_data(data).map_err(io::Error::other)?;
    writer.finish().map_err(io::Error::other)
}
