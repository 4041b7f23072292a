//! PNG writer: 8-bit grey or RGB, no ancillary chunks but `sRGB` (the samples are sRGB-encoded), so
//! the bytes depend only on the pixels. Encoding is the `png` crate's (deflate at its default level).

use std::io::{self, Write};

/// Samples per pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channels {
    Grey,
    Rgb,
}

impl Channels {
    pub fn count(self) -> usize {
        match self {
            Channels::Grey => 1,
            Channels::Rgb => 3,
        }
    }
}

/// Write `data` (`width · height · channels` bytes, rows top to bottom) as an 8-bit PNG into `w`.
pub fn write_png<W: Write>(w: W, width: u32, height: u32, channels: Channels, data: &[u8]) -> io::Result<()> {
    let want = width as usize * height as usize * channels.count();
    if data.len() != want {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{width}x{height} {channels:?} needs {want} bytes, got {}", data.len()),
        ));
    }
    let mut enc = png::Encoder::new(w, width, height);
    enc.set_color(match channels {
        Channels::Grey => png::ColorType::Grayscale,
        Channels::Rgb => png::ColorType::Rgb,
    });
    enc.set_depth(png::BitDepth::Eight);
    enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    let mut writer = enc.write_header().map_err(io::Error::other)?;
    writer.write_image_data(data).map_err(io::Error::other)?;
    writer.finish().map_err(io::Error::other)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_through_the_png_decoder() {
        let data: Vec<u8> = (0..4 * 3 * 3).map(|i| (i * 7) as u8).collect();
        let mut bytes = Vec::new();
        write_png(&mut bytes, 4, 3, Channels::Rgb, &data).unwrap();
        let mut reader = png::Decoder::new(std::io::Cursor::new(&bytes)).read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height, info.color_type), (4, 3, png::ColorType::Rgb));
        assert_eq!(&buf[..info.buffer_size()], &data[..]);
        assert!(write_png(&mut Vec::new(), 4, 3, Channels::Grey, &data).is_err());
    }
}
