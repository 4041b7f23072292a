//! RS-274 / ISO 6983 programs, one per tool: a pure writer of a [`Program`] into `impl Write`.
//!
//! `G21 G90 G17`, work offset `G54` at the mold datum of `mold.step`, `Tn M6` with the tool length
//! offset `G43 Hn` (tool length measured to the tip: the programmed point is the tip, for the ball
//! mills too), spindle `S… M3`, flood coolant `M8`, arcs as `G2`/`G3` with `I J K` offsets in the plane
//! `G17`/`G18`/`G19` they lie in (`G2` clockwise about the plane's positive normal axis, as RS-274
//! defines it), words modal (an axis or feed is written only when it changes). One number formatter
//! ([`num`]: 4 decimals, 0.1 µm, trailing zeros trimmed), so the bytes depend only on the program.

use std::io::{self, Write};

use glam::DVec3;

use crate::fabrication::cam::{Motion, Plane, Program, ToolKind};

/// A coordinate or feed: 4 decimals, trailing zeros and a trailing point trimmed, no `-0`.
pub fn num(v: f64) -> String {
    let mut s = format!("{v:.4}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" {
        s = "0".to_string();
    }
    s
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
        num(t.diameter),
        t.flutes
    )?;
    writeln!(w, "(G54 at the mold datum of mold.step: x = y = 0 at the pocket corner, z = 0 at the block bottom)")?;
    writeln!(w, "G21 G90 G17 G40 G49 G80 G94")?;
    writeln!(w, "G54")?;
    writeln!(w, "T{} M6", t.number)?;
    writeln!(w, "G43 H{}", t.number)?;
    writeln!(w, "S{} M3", num(t.spindle_rpm))?;
    writeln!(w, "M8")?;
    let mut state = State { at: [None; 3], feed: None, plane: Plane::Xy };
    writeln!(w, "G0 Z{}", num(p.start.z))?;
    state.at[2] = Some(p.start.z);
    writeln!(w, "G0{}", state.axes(p.start))?;
    let mut from = p.start;
    for m in &p.motions {
        match *m {
            Motion::Rapid(to) => {
                let axes = state.axes(to);
                if !axes.is_empty() {
                    writeln!(w, "G0{axes}")?;
                }
            }
            Motion::Line { to, feed } => {
                let axes = state.axes(to);
                if !axes.is_empty() {
                    let f = state.feed(feed);
                    writeln!(w, "G1{axes}{f}")?;
                }
            }
            Motion::Arc { to, centre, plane, ccw, feed } => {
                if plane != state.plane {
                    writeln!(
                        w,
                        "{}",
                        match plane {
                            Plane::Xy => "G17",
                            Plane::Xz => "G18",
                            Plane::Yz => "G19",
                        }
                    )?;
                    state.plane = plane;
                }
                let off = centre - from;
                let offsets = match plane {
                    Plane::Xy => format!(" I{} J{}", num(off.x), num(off.y)),
                    Plane::Xz => format!(" I{} K{}", num(off.x), num(off.z)),
                    Plane::Yz => format!(" J{} K{}", num(off.y), num(off.z)),
                };
                // Every arc states all its axes: an end point equal to the start is a full circle.
                state.at = [None; 3];
                let axes = state.axes(to);
                let f = state.feed(feed);
                writeln!(w, "{}{axes}{offsets}{f}", if ccw { "G3" } else { "G2" })?;
            }
        }
        from = m.end();
    }
    if state.plane != Plane::Xy {
        writeln!(w, "G17")?;
    }
    writeln!(w, "G0 Z{}", num(header.safe_z.max(from.z)))?;
    writeln!(w, "M9")?;
    writeln!(w, "M5")?;
    writeln!(w, "M30")?;
    writeln!(w, "%")?;
    Ok(())
}

/// Modal state of the writer: the last written axis values, feed and plane.
struct State {
    at: [Option<f64>; 3],
    feed: Option<f64>,
    plane: Plane,
}

impl State {
    /// The axis words of `to` that differ (as written) from the last ones.
    fn axes(&mut self, to: DVec3) -> String {
        let mut s = String::new();
        for (k, (name, v)) in [('X', to.x), ('Y', to.y), ('Z', to.z)].into_iter().enumerate() {
            let text = num(v);
            if self.at[k].map(num).as_deref() != Some(text.as_str()) {
                s.push(' ');
                s.push(name);
                s.push_str(&text);
                self.at[k] = Some(v);
            }
        }
        s
    }

    fn feed(&mut self, f: f64) -> String {
        if self.feed.map(num) == Some(num(f)) {
            return String::new();
        }
        self.feed = Some(f);
        format!(" F{}", num(f))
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

    #[test]
    fn numbers_are_trimmed_and_signed_zero_free() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(-0.00001), "0");
        assert_eq!(num(12.34567), "12.3457");
        assert_eq!(num(-3.5), "-3.5");
    }
}
