//! An SVG figure rasterised to PNG (resvg), where a picture is wanted rather than a drawing: real type
//! at a readable size, the figure composed with the same SVG as every plot.
//!
//! Fonts: the one face is DejaVu Sans, embedded in the binary (the `dejavu` crate), and every family
//! (`sans-serif` included) resolves to it, so the pixels depend on the SVG alone, never on the fonts a
//! machine has. Rendering is resvg's (tiny-skia, CPU, deterministic); the PNG is [`write_png`]'s, RGB
//! or grey, over white.

use std::io::{self, Write};
use std::sync::Arc;

use resvg::usvg::{self, fontdb};

use super::png::{write_png, Channels};

/// The family every text of a rasterised figure is set in.
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// A raster drawn under a figure's vectors: its top-left pixel, each of its pixels a `zoom`-pixel
/// square (a node of a field stays a crisp block), RGB rows top to bottom. Pixels are pasted, not
/// resampled: a map shows its values, not an interpolation of them.
#[derive(Debug, Clone)]
pub struct Underlay {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
    pub zoom: u32,
    pub rgb: Vec<u8>,
}

/// Renders `svg` at `scale` pixels per SVG unit over `underlays` (on white) and writes it as a PNG of
/// `channels` into `w` (grey: the red samples, for a figure drawn in greys); returns the picture's
/// size in pixels.
pub fn write_svg_png<W: Write>(
    svg: &str,
    scale: f32,
    underlays: &[Underlay],
    channels: Channels,
    w: W,
) -> io::Result<(u32, u32)> {
    let (width, height, rgb) = rasterise(svg, scale, underlays)?;
    match channels {
        Channels::Rgb => write_png(w, width, height, channels, &rgb)?,
        Channels::Grey => write_png(w, width, height, channels, &rgb.iter().step_by(3).copied().collect::<Vec<u8>>())?,
    }
    Ok((width, height))
}

/// `svg` rendered at `scale` pixels per unit over `underlays` on white: width, height and RGB rows.
pub fn rasterise(svg: &str, scale: f32, underlays: &[Underlay]) -> io::Result<(u32, u32, Vec<u8>)> {
    let mut db = fontdb::Database::new();
    db.load_font_data(dejavu::sans::regular().to_vec());
    db.set_sans_serif_family(FONT_FAMILY);
    db.set_serif_family(FONT_FAMILY);
    db.set_monospace_family(FONT_FAMILY);
    let db = Arc::new(db);
    let fonts = usvg::FontdbResolver::new(move || db);
    let options = usvg::Options { font_family: FONT_FAMILY.to_string(), ..usvg::Options::default() };
    let resolvers = usvg::Resolvers { font: &fonts, ..usvg::Resolvers::default() };
    let tree = usvg::Tree::from_str(svg, &options, &resolvers).map_err(io::Error::other)?;
    let size = tree.size();
    let (width, height) = ((size.width() * scale).ceil() as u32, (size.height() * scale).ceil() as u32);
    let mut pixmap = resvg::tiny_skia::Pixmap::new(width, height)
        .ok_or_else(|| io::Error::other(format!("a {width}x{height} picture cannot be drawn")))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    let data = pixmap.data_mut();
    for u in underlays {
        if u.rgb.len() != (u.width * u.height * 3) as usize {
            return Err(io::Error::other(format!(
                "a {}x{} underlay needs {} bytes",
                u.width,
                u.height,
                u.width * u.height * 3
            )));
        }
        for py in 0..u.height * u.zoom {
            for px in 0..u.width * u.zoom {
                let (x, y) = (u.x + px, u.y + py);
                if x < width && y < height {
                    let src = (((py / u.zoom) * u.width + px / u.zoom) * 3) as usize;
                    let dst = ((y * width + x) * 4) as usize;
                    data[dst..dst + 3].copy_from_slice(&u.rgb[src..src + 3]);
                    data[dst + 3] = 255;
                }
            }
        }
    }
    resvg::render(&tree, resvg::tiny_skia::Transform::from_scale(scale, scale), &mut pixmap.as_mut());
    // Opaque throughout (white under everything): the premultiplied samples are the colours.
    let rgb = pixmap.data().chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    Ok((width, height, rgb))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A black square on white comes out where the SVG puts it, at the scale asked; a text draws dark
    /// pixels (the embedded face was found); an underlay's pixels are blocks of its zoom; an SVG that
    /// does not parse is an error.
    #[test]
    fn squares_and_text_land_where_the_svg_puts_them() {
        let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="40" height="20" viewBox="0 0 40 20"><rect x="10" y="5" width="10" height="10" fill="black"/><text x="22" y="15" font-family="sans-serif" font-size="12">Ag</text></svg>"#;
        let under = Underlay { x: 0, y: 30, width: 2, height: 1, zoom: 4, rgb: vec![255, 0, 0, 0, 0, 255] };
        let (w, h, rgb) = rasterise(svg, 2.0, &[under]).unwrap();
        assert_eq!((w, h), (80, 40));
        let px = |x: usize, y: usize| rgb[(y * w as usize + x) * 3];
        assert_eq!(px(30, 20), 0, "inside the square");
        assert_eq!(px(5, 5), 255, "outside it");
        let dark_in_text = (46..80).flat_map(|x| (0..40).map(move |y| (x, y))).filter(|&(x, y)| px(x, y) < 128).count();
        assert!(dark_in_text > 20, "the text drew {dark_in_text} dark pixels");
        // The underlay's two pixels as 4x4 blocks, under the vectors.
        let at = |x: usize, y: usize| &rgb[(y * w as usize + x) * 3..][..3];
        assert_eq!(
            (at(0, 30), at(3, 33), at(4, 30), at(7, 33)),
            (&[255, 0, 0][..], &[255, 0, 0][..], &[0, 0, 255][..], &[0, 0, 255][..])
        );
        assert_eq!(at(8, 30), &[255, 255, 255][..]);
        assert!(rasterise("<svg", 1.0, &[]).is_err());
    }
}
