//! Excellon (NC drill) writer for the aperture sheet: one tool at the finished hole diameter, metric,
//! absolute coordinates with explicit decimal points (so zero-suppression settings cannot shift them),
//! holes in a serpentine order to keep the spindle's travel short.

use std::io::{self, Write};

use glam::DVec2;

use crate::num::shortest;

/// Write a drill file for `holes` (mm, lens-array frame) of one `diameter`. `comment` goes into the
/// header (Excellon `;` comment lines).
pub fn write_excellon(
    holes: &[DVec2],
    cols: usize,
    diameter: f64,
    comment: &str,
    w: &mut impl Write,
) -> io::Result<()> {
    let mut s = String::with_capacity(24 * holes.len() + 256);
    s.push_str("M48\n");
    for line in comment.lines() {
        s.push_str("; ");
        s.push_str(line);
        s.push('\n');
    }
    s.push_str("METRIC,TZ\n");
    s.push_str(&format!("T1C{}\n", shortest(diameter)));
    s.push_str("%\nG90\nG05\nT1\n");
    // Rows alternate direction (boustrophedon); `holes` is row-major with `cols` per row.
    for (j, row) in holes.chunks(cols.max(1)).enumerate() {
        let ordered: Box<dyn Iterator<Item = &DVec2>> =
            if j % 2 == 0 { Box::new(row.iter()) } else { Box::new(row.iter().rev()) };
        for p in ordered {
            s.push_str(&format!("X{}Y{}\n", shortest(p.x), shortest(p.y)));
        }
    }
    s.push_str("T0\nM30\n");
    w.write_all(s.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serpentine_order_and_header() {
        let holes: Vec<DVec2> = (0..2).flat_map(|j| (0..3).map(move |i| DVec2::new(i as f64, j as f64))).collect();
        let mut buf = Vec::new();
        write_excellon(&holes, 3, 0.5, "test", &mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert!(text.starts_with("M48\n; test\nMETRIC,TZ\nT1C0.5\n%\n"));
        let xy: Vec<&str> = text.lines().filter(|l| l.starts_with('X')).collect();
        assert_eq!(xy, ["X0.0Y0.0", "X1.0Y0.0", "X2.0Y0.0", "X2.0Y1.0", "X1.0Y1.0", "X0.0Y1.0"]);
        assert!(text.ends_with("T0\nM30\n"));
    }
}
