//! RS-274 / ISO 6983 programs, one per tool: a pure writer of a [`Program`] into `impl Write`.
//!
//! `G21 G90 G17`, work offset `G54` at the mold datum of `mold.step`, `Tn M6` with the tool length
//! offset `G43 Hn` (tool length measured to the tip: the programmed point is the tip, for the ball
//! mills too), spindle `S… M3`, flood coolant `M8`, arcs as `G2`/`G3` with `I J K` offsets in the plane
//! `G17`/`G18`/`G19` they lie in (`G2` clockwise about the plane's positive normal axis, as RS-274
//! defines it), words modal (an axis or feed is written only when it changes). One number formatter
//! ([`trimmed`]`(v, 4)`: 4 decimals, 0.1 µm, trailing zeros trimmed), so the bytes depend only on the program.

use std::io::{self, Write};

use glam::DVec3;

use super::{Motion, Plane, Program, ToolKind};
use crate::num::trimmed;

/// `v` in units of the last written decimal (0.1 µm) as [`trimmed`]`(v, 4)` writes it: the text is a function of
/// this integer alone, so the modal words compare integers instead of formatting twice. `v·10⁴` is
/// within 1e-9 of exact for any coordinate of a mold, so rounding it agrees with the standard
/// library's exact decimal rounding except within that of a tie; there (and for huge values) the
/// standard formatter decides.
fn quantize(v: f64) -> i64 {
    let t = v * 1e4;
    if t.abs() < 1e12 && ((t - t.floor()) - 0.5).abs() > 1e-6 {
        return t.round() as i64;
    }
    let s = format!("{v:.4}");
    s.replace('.', "").parse().unwrap_or(0)
}

/// Appends the text of a quantized value: `-`, the integer part, and the decimals less trailing zeros.
fn push_num(out: &mut Vec<u8>, q: i64) {
    if q < 0 {
        out.push(b'-');
    }
    let a = q.unsigned_abs();
    push_digits(out, a / 10_000, 1);
    let mut frac = a % 10_000;
    if frac != 0 {
        out.push(b'.');
        let mut width = 4;
        while frac.is_multiple_of(10) {
            frac /= 10;
            width -= 1;
        }
        push_digits(out, frac, width);
    }
}

/// Appends the decimal digits of `n`, zero-padded to at least `width`.
fn push_digits(out: &mut Vec<u8>, mut n: u64, width: usize) {
    let mut buf = [b'0'; 20];
    let mut k = buf.len();
    while n > 0 || buf.len() - k < width {
        k -= 1;
        buf[k] = b'0' + (n % 10) as u8;
        n /= 10;
    }
    out.extend_from_slice(&buf[k..]);
}

/// The program header comment lines: what the program is, for which mold, how it is set up.
pub struct Header<'a> {
    pub title: &'a str,
    /// Safe height for the final retract (mm, mold frame).
    pub safe_z: f64,
}

/// Writes `p` as one RS-274 program.
pub fn write_gcode<W: Write>(p: &Program, header: &Header, mut w: W) -> io::Result<()> {
    let t = &p.tool;
    writeln!(w, "%")?;
    writeln!(w, "({})", comment(header.title))?;
    writeln!(w, "({})", comment(&p.summary))?;
    let kind = match t.kind {
        ToolKind::Flat => "flat end mill",
        ToolKind::Ball => "ball-end mill",
    };
    writeln!(
        w,
        "(T{} {kind} D{} mm, {} flutes, tool length measured to the tip)",
        t.number,
        trimmed(t.diameter, 4),
        t.flutes
    )?;
    writeln!(w, "(G54 at the mold datum of mold.step: x = y = 0 at the pocket corner, z = 0 at the block bottom)")?;
    writeln!(w, "G21 G90 G17 G40 G49 G80 G94")?;
    writeln!(w, "G54")?;
    writeln!(w, "T{} M6", t.number)?;
    writeln!(w, "G43 H{}", t.number)?;
    writeln!(w, "S{} M3", trimmed(t.spindle_rpm, 4))?;
    writeln!(w, "M8")?;
    let mut state = State { at: [None; 3], feed: None, plane: Plane::Xy };
    writeln!(w, "G0 Z{}", trimmed(p.start.z, 4))?;
    state.at[2] = Some(quantize(p.start.z));
    // One line buffer for the whole program: a finishing raster has a million lines.
    let mut line = Vec::with_capacity(96);
    line.extend_from_slice(b"G0");
    state.axes(&mut line, p.start);
    line.push(b'\n');
    w.write_all(&line)?;
    let mut from = p.start;
    for m in &p.motions {
        line.clear();
        match *m {
            Motion::Rapid(to) => {
                line.extend_from_slice(b"G0");
                if state.axes(&mut line, to) {
                    line.push(b'\n');
                    w.write_all(&line)?;
                }
            }
            Motion::Line { to, feed } => {
                line.extend_from_slice(b"G1");
                if state.axes(&mut line, to) {
                    state.feed(&mut line, feed);
                    line.push(b'\n');
                    w.write_all(&line)?;
                }
            }
            Motion::Arc { to, centre, plane, ccw, feed } => {
                if plane != state.plane {
                    w.write_all(match plane {
                        Plane::Xy => b"G17\n",
                        Plane::Xz => b"G18\n",
                        Plane::Yz => b"G19\n",
                    })?;
                    state.plane = plane;
                }
                let off = centre - from;
                line.extend_from_slice(if ccw { b"G3" } else { b"G2" });
                // Every arc states all its axes: an end point equal to the start is a full circle.
                state.at = [None; 3];
                state.axes(&mut line, to);
                let (words, offsets) = match plane {
                    Plane::Xy => ([b'I', b'J'], [off.x, off.y]),
                    Plane::Xz => ([b'I', b'K'], [off.x, off.z]),
                    Plane::Yz => ([b'J', b'K'], [off.y, off.z]),
                };
                for (word, v) in words.into_iter().zip(offsets) {
                    line.extend_from_slice(&[b' ', word]);
                    push_num(&mut line, quantize(v));
                }
                state.feed(&mut line, feed);
                line.push(b'\n');
                w.write_all(&line)?;
            }
        }
        from = m.end();
    }
    if state.plane != Plane::Xy {
        writeln!(w, "G17")?;
    }
    writeln!(w, "G0 Z{}", trimmed(header.safe_z.max(from.z), 4))?;
    writeln!(w, "M9")?;
    writeln!(w, "M5")?;
    writeln!(w, "M30")?;
    writeln!(w, "%")?;
    Ok(())
}

/// Modal state of the writer: the last written axis values and feed (quantized, [`quantize`]) and
/// the plane.
struct State {
    at: [Option<i64>; 3],
    feed: Option<i64>,
    plane: Plane,
}

impl State {
    /// Appends the axis words of `to` that differ (as written) from the last ones; whether any did.
    fn axes(&mut self, out: &mut Vec<u8>, to: DVec3) -> bool {
        let mut any = false;
        for (k, (name, v)) in [(b'X', to.x), (b'Y', to.y), (b'Z', to.z)].into_iter().enumerate() {
            let q = quantize(v);
            if self.at[k] != Some(q) {
                out.extend_from_slice(&[b' ', name]);
                push_num(out, q);
                self.at[k] = Some(q);
                any = true;
            }
        }
        any
    }

    /// Appends the feed word when the feed changed (as written).
    fn feed(&mut self, out: &mut Vec<u8>, f: f64) {
        let q = quantize(f);
        if self.feed != Some(q) {
            out.extend_from_slice(b" F");
            push_num(out, q);
            self.feed = Some(q);
        }
    }
}

/// A comment body: RS-274 comments end at `)` and cannot nest, so parentheses become brackets.
fn comment(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '(' => '[',
            ')' => ']',
            c if c.is_ascii() && !c.is_ascii_control() => c,
            _ => '?',
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fast path (quantize, then write the integer) agrees with the crate's formatter,
    /// [`trimmed`]`(v, 4)`, over a deterministic scatter of mold-sized values, ties and near-ties included.
    #[test]
    fn numbers_match_the_standard_formatter() {
        let fast = |v: f64| {
            let mut s = Vec::new();
            push_num(&mut s, quantize(v));
            String::from_utf8(s).expect("digits are ASCII")
        };
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        for k in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let u = (x >> 11) as f64 / (1u64 << 53) as f64;
            let v = match k % 4 {
                0 => (u - 0.5) * 600.0,
                1 => (u - 0.5) * 2e-3,
                // Ties and near-ties of the fourth decimal.
                2 => ((u * 2e6).floor() + 0.5) / 1e4,
                _ => ((u * 2e6).floor() + 0.5) / 1e4 + (u - 0.5) * 1e-12,
            };
            assert_eq!(fast(v), trimmed(v, 4), "{v:e}");
        }
    }
}
