//! DXF R2000 (AC1015) writer for a [`Drawing`]: millimetres (`$INSUNITS = 4`, `$MEASUREMENT = 1`),
//! one layer per drawing layer, true CIRCLE / ARC entities, LWPOLYLINE with bulges (exact arcs),
//! LINE, SOLID (arrow heads) and TEXT in model space.
//!
//! Written by hand rather than with the `dxf` crate (0.6): it stamps `$TDCREATE`/`$TDUPDATE` from
//! `DateTime<Local>` — even with a fixed instant the Julian date it writes depends on the machine's
//! time zone — and `$FINGERPRINTGUID`/`$VERSIONGUID` from random v4 UUIDs, and it pulls in chrono,
//! uuid and image for ~250 header variables we do not need. The subset here is the structure ezdxf
//! itself writes for a new R2000 drawing (tables, block records, layouts, the plot-style dictionary),
//! trimmed to what these drawings use; ezdxf's `audit()` is the test's judge. Handles are assigned
//! in writing order, so the same drawing always gives the same bytes.

use std::fmt::Write as _;
use std::io::{self, Write};

use glam::DVec2;

use super::drawing::{Align, Drawing, LineType, Shape};
use crate::num::shortest;

/// Encode text for a DXF R2000 string value: ASCII as is, AutoCAD's `%%c` (Ø), `%%p` (±) and `%%d`
/// (°) codes, `\U+XXXX` for anything else; control characters dropped.
fn text_value(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            'Ø' | 'ø' | '⌀' => out.push_str("%%c"),
            '±' => out.push_str("%%p"),
            '°' => out.push_str("%%d"),
            c if c.is_ascii() && !c.is_ascii_control() => out.push(c),
            c if c.is_control() => {}
            c => {
                let _ = write!(out, "\\U+{:04X}", c as u32);
            }
        }
    }
    out
}

struct Out {
    s: String,
    next_handle: u32,
}

impl Out {
    fn pair(&mut self, code: u16, value: impl std::fmt::Display) {
        let _ = write!(self.s, "{code:>3}\n{value}\n");
    }
    fn real(&mut self, code: u16, v: f64) {
        self.pair(code, shortest(v));
    }
    fn point(&mut self, code: u16, p: DVec2) {
        self.real(code, p.x);
        self.real(code + 10, p.y);
        self.real(code + 20, 0.0);
    }
    fn handle(&mut self) -> u32 {
        let h = self.next_handle;
        self.next_handle += 1;
        h
    }
    /// Start a table record or object: type, handle (group 5, or 105 for DIMSTYLE), owner.
    fn start(&mut self, kind: &str, owner: u32) -> u32 {
        let h = self.handle();
        self.pair(0, kind);
        self.pair(if kind == "DIMSTYLE" { 105 } else { 5 }, format!("{h:X}"));
        self.pair(330, format!("{owner:X}"));
        h
    }
}

/// Handles fixed before writing, so tables can point at objects written later.
struct Handles {
    block_record_table: u32,
    model_record: u32,
    paper_record: u32,
    root_dict: u32,
    group_dict: u32,
    layout_dict: u32,
    mlinestyle_dict: u32,
    plotstyle_dict: u32,
    plotstyle_normal: u32,
    layout_model: u32,
    layout_paper: u32,
    mlinestyle_standard: u32,
}

/// Write `drawing` as a complete DXF R2000 file.
pub fn write_dxf(drawing: &Drawing, w: &mut impl Write) -> io::Result<()> {
    // Well-known handles below 0x20 (as AutoCAD and ezdxf do), the rest in writing order from 0x20.
    let hd = Handles {
        block_record_table: 0x1,
        model_record: 0x2,
        paper_record: 0x3,
        root_dict: 0xA,
        group_dict: 0xB,
        layout_dict: 0xC,
        mlinestyle_dict: 0xD,
        plotstyle_dict: 0xE,
        plotstyle_normal: 0xF,
        layout_model: 0x10,
        layout_paper: 0x11,
        mlinestyle_standard: 0x12,
    };
    let (lo, hi) = drawing.bounds().unwrap_or((DVec2::ZERO, DVec2::ONE));
    let mut b = Out { s: String::with_capacity(256 * drawing.entities.len() + 16 * 1024), next_handle: 0x20 };
    tables(&mut b, drawing, &hd, lo, hi);
    blocks(&mut b, &hd);
    entities(&mut b, drawing, &hd);
    objects(&mut b, &hd);

    let mut o = Out { s: String::with_capacity(4096), next_handle: 0 };
    // The header comes first but is written last: $HANDSEED is the next free handle.
    for line in std::iter::once(drawing.title.as_str()).chain(drawing.notes.iter().map(String::as_str)) {
        // 999 comments: AutoCAD's OPEN ignores them; one note per line.
        o.pair(999, text_value(line));
    }
    o.pair(0, "SECTION");
    o.pair(2, "HEADER");
    let var = |o: &mut Out, name: &str| o.pair(9, name);
    var(&mut o, "$ACADVER");
    o.pair(1, "AC1015");
    var(&mut o, "$ACADMAINTVER");
    o.pair(70, 6);
    var(&mut o, "$DWGCODEPAGE");
    o.pair(3, "ANSI_1252");
    var(&mut o, "$INSBASE");
    o.point(10, DVec2::ZERO);
    var(&mut o, "$EXTMIN");
    o.point(10, lo);
    var(&mut o, "$EXTMAX");
    o.point(10, hi);
    var(&mut o, "$LIMMIN");
    o.real(10, lo.x);
    o.real(20, lo.y);
    var(&mut o, "$LIMMAX");
    o.real(10, hi.x);
    o.real(20, hi.y);
    var(&mut o, "$LTSCALE");
    o.real(40, 1.0);
    var(&mut o, "$TEXTSTYLE");
    o.pair(7, "Standard");
    var(&mut o, "$CLAYER");
    o.pair(8, "0");
    var(&mut o, "$CELTYPE");
    o.pair(6, "ByLayer");
    var(&mut o, "$LUNITS");
    o.pair(70, 2);
    var(&mut o, "$LUPREC");
    o.pair(70, 4);
    var(&mut o, "$INSUNITS");
    o.pair(70, 4);
    var(&mut o, "$MEASUREMENT");
    o.pair(70, 1);
    var(&mut o, "$HANDSEED");
    o.pair(5, format!("{:X}", b.next_handle));
    o.pair(0, "ENDSEC");
    // R2000 objects that are not built in must be declared as classes.
    o.pair(0, "SECTION");
    o.pair(2, "CLASSES");
    for (name, cpp) in [
        ("ACDBDICTIONARYWDFLT", "AcDbDictionaryWithDefault"),
        ("ACDBPLACEHOLDER", "AcDbPlaceHolder"),
        ("LAYOUT", "AcDbLayout"),
    ] {
        o.pair(0, "CLASS");
        o.pair(1, name);
        o.pair(2, cpp);
        o.pair(3, "ObjectDBX Classes");
        o.pair(90, 0);
        o.pair(280, 0);
        o.pair(281, 0);
    }
    o.pair(0, "ENDSEC");
    w.write_all(o.s.as_bytes())?;
    w.write_all(b.s.as_bytes())?;
    w.write_all(b"  0\nEOF\n")
}

fn table_start(o: &mut Out, name: &str, entries: usize) -> u32 {
    let h = o.handle();
    o.pair(0, "TABLE");
    o.pair(2, name);
    o.pair(5, format!("{h:X}"));
    o.pair(330, 0);
    o.pair(100, "AcDbSymbolTable");
    o.pair(70, entries);
    if name == "DIMSTYLE" {
        o.pair(100, "AcDbDimStyleTable");
    }
    h
}

fn record(o: &mut Out, kind: &str, owner: u32, subclass: &str, name: &str) -> u32 {
    let h = o.start(kind, owner);
    o.pair(100, "AcDbSymbolTableRecord");
    o.pair(100, subclass);
    o.pair(2, name);
    o.pair(70, 0);
    h
}

fn tables(o: &mut Out, d: &Drawing, hd: &Handles, lo: DVec2, hi: DVec2) {
    o.pair(0, "SECTION");
    o.pair(2, "TABLES");

    // The active viewport frames the drawing's extents.
    let t = table_start(o, "VPORT", 1);
    record(o, "VPORT", t, "AcDbViewportTableRecord", "*Active");
    let centre = 0.5 * (lo + hi);
    let size = (hi - lo).max(DVec2::splat(1.0));
    o.real(10, 0.0);
    o.real(20, 0.0);
    o.real(11, 1.0);
    o.real(21, 1.0);
    o.real(12, centre.x);
    o.real(22, centre.y);
    o.real(13, 0.0);
    o.real(23, 0.0);
    o.real(14, 1.0);
    o.real(24, 1.0);
    o.real(15, 10.0);
    o.real(25, 10.0);
    o.real(16, 0.0);
    o.real(26, 0.0);
    o.real(36, 1.0);
    o.real(17, 0.0);
    o.real(27, 0.0);
    o.real(37, 0.0);
    o.real(40, 1.1 * size.y.max(size.x / 1.5));
    o.real(41, 1.5);
    o.real(42, 50.0);
    for code in [43, 44, 50, 51] {
        o.real(code, 0.0);
    }
    for (code, v) in [(71, 0), (72, 1000), (73, 1), (74, 3), (75, 0), (76, 0), (77, 0), (78, 0)] {
        o.pair(code, v);
    }
    o.pair(0, "ENDTAB");

    let used: Vec<LineType> = {
        let mut v = vec![];
        for l in &d.layers {
            if l.linetype != LineType::Continuous && !v.contains(&l.linetype) {
                v.push(l.linetype);
            }
        }
        v
    };
    let t = table_start(o, "LTYPE", 3 + used.len());
    for (name, desc, pattern) in
        [("ByBlock", "", &[][..]), ("ByLayer", "", &[][..]), ("Continuous", "Solid line", &[][..])]
            .into_iter()
            .chain(used.iter().map(|lt| lt.pattern()))
    {
        record(o, "LTYPE", t, "AcDbLinetypeTableRecord", name);
        o.pair(3, desc);
        o.pair(72, 65);
        o.pair(73, pattern.len());
        o.real(40, pattern.iter().map(|v: &f64| v.abs()).sum());
        for &dash in pattern {
            o.real(49, dash);
            o.pair(74, 0);
        }
    }
    o.pair(0, "ENDTAB");

    let t = table_start(o, "LAYER", 1 + d.layers.len());
    let layer0 = std::iter::once(("0", 7u8, "Continuous", -3i32));
    let ours = d.layers.iter().map(|l| (l.name.as_str(), l.color, l.linetype.pattern().0, i32::from(l.lineweight)));
    for (name, color, ltype, weight) in layer0.chain(ours) {
        record(o, "LAYER", t, "AcDbLayerTableRecord", name);
        o.pair(62, color);
        o.pair(6, ltype);
        o.pair(370, weight);
        o.pair(390, format!("{:X}", hd.plotstyle_normal));
    }
    o.pair(0, "ENDTAB");

    let t = table_start(o, "STYLE", 1);
    record(o, "STYLE", t, "AcDbTextStyleTableRecord", "Standard");
    o.real(40, 0.0);
    o.real(41, 1.0);
    o.real(50, 0.0);
    o.pair(71, 0);
    o.real(42, 2.5);
    o.pair(3, "txt");
    o.pair(4, "");
    o.pair(0, "ENDTAB");

    for name in ["VIEW", "UCS"] {
        table_start(o, name, 0);
        o.pair(0, "ENDTAB");
    }

    let t = table_start(o, "APPID", 1);
    record(o, "APPID", t, "AcDbRegAppTableRecord", "ACAD");
    o.pair(0, "ENDTAB");

    let t = table_start(o, "DIMSTYLE", 1);
    record(o, "DIMSTYLE", t, "AcDbDimStyleTableRecord", "Standard");
    o.pair(0, "ENDTAB");

    // BLOCK_RECORD: fixed handles, so layouts and blocks can point at them.
    o.pair(0, "TABLE");
    o.pair(2, "BLOCK_RECORD");
    o.pair(5, format!("{:X}", hd.block_record_table));
    o.pair(330, 0);
    o.pair(100, "AcDbSymbolTable");
    o.pair(70, 2);
    for (h, name, layout) in
        [(hd.model_record, "*Model_Space", hd.layout_model), (hd.paper_record, "*Paper_Space", hd.layout_paper)]
    {
        o.pair(0, "BLOCK_RECORD");
        o.pair(5, format!("{h:X}"));
        o.pair(330, format!("{:X}", hd.block_record_table));
        o.pair(100, "AcDbSymbolTableRecord");
        o.pair(100, "AcDbBlockTableRecord");
        o.pair(2, name);
        o.pair(340, format!("{layout:X}"));
    }
    o.pair(0, "ENDTAB");
    o.pair(0, "ENDSEC");
}

fn blocks(o: &mut Out, hd: &Handles) {
    o.pair(0, "SECTION");
    o.pair(2, "BLOCKS");
    for (owner, name) in [(hd.model_record, "*Model_Space"), (hd.paper_record, "*Paper_Space")] {
        o.start("BLOCK", owner);
        o.pair(100, "AcDbEntity");
        o.pair(8, "0");
        o.pair(100, "AcDbBlockBegin");
        o.pair(2, name);
        o.pair(70, 0);
        o.point(10, DVec2::ZERO);
        o.pair(3, name);
        o.pair(1, "");
        o.start("ENDBLK", owner);
        o.pair(100, "AcDbEntity");
        o.pair(8, "0");
        o.pair(100, "AcDbBlockEnd");
    }
    o.pair(0, "ENDSEC");
}

fn entities(o: &mut Out, d: &Drawing, hd: &Handles) {
    o.pair(0, "SECTION");
    o.pair(2, "ENTITIES");
    for e in &d.entities {
        let layer = d.layers[e.layer].name.as_str();
        let head = |o: &mut Out, kind: &str, subclass: &str| {
            o.start(kind, hd.model_record);
            o.pair(100, "AcDbEntity");
            o.pair(8, layer);
            o.pair(100, subclass);
        };
        match &e.shape {
            Shape::Line { a, b } => {
                head(o, "LINE", "AcDbLine");
                o.point(10, *a);
                o.point(11, *b);
            }
            Shape::Circle { centre, radius } => {
                head(o, "CIRCLE", "AcDbCircle");
                o.point(10, *centre);
                o.real(40, *radius);
            }
            Shape::Arc { centre, radius, start, end } => {
                head(o, "ARC", "AcDbCircle");
                o.point(10, *centre);
                o.real(40, *radius);
                o.pair(100, "AcDbArc");
                o.real(50, start.to_degrees());
                o.real(51, end.to_degrees());
            }
            Shape::Polyline { vertices, closed } => {
                head(o, "LWPOLYLINE", "AcDbPolyline");
                o.pair(90, vertices.len());
                o.pair(70, u8::from(*closed));
                for v in vertices {
                    o.real(10, v.p.x);
                    o.real(20, v.p.y);
                    if v.bulge != 0.0 {
                        o.real(42, v.bulge);
                    }
                }
            }
            Shape::Triangle([a, b, c]) => {
                // SOLID corners run 1-2-4-3; a triangle repeats its last corner.
                head(o, "SOLID", "AcDbTrace");
                o.point(10, *a);
                o.point(11, *b);
                o.point(12, *c);
                o.point(13, *c);
            }
            Shape::Text { at, height, text, align, angle } => {
                head(o, "TEXT", "AcDbText");
                o.point(10, *at);
                o.real(40, *height);
                o.pair(1, text_value(text));
                if *angle != 0.0 {
                    o.real(50, angle.to_degrees());
                }
                let h = match align {
                    Align::Left => 0,
                    Align::Centre => 1,
                    Align::Right => 2,
                };
                if h != 0 {
                    o.pair(72, h);
                    o.point(11, *at);
                }
                o.pair(100, "AcDbText");
            }
        }
    }
    o.pair(0, "ENDSEC");
}

fn objects(o: &mut Out, hd: &Handles) {
    let hex = |h: u32| format!("{h:X}");
    o.pair(0, "SECTION");
    o.pair(2, "OBJECTS");
    let dict = |o: &mut Out, h: u32, owner: u32, entries: &[(&str, u32)]| {
        o.pair(0, "DICTIONARY");
        o.pair(5, hex(h));
        o.pair(330, hex(owner));
        o.pair(100, "AcDbDictionary");
        o.pair(281, 1);
        for (name, target) in entries {
            o.pair(3, name);
            o.pair(350, hex(*target));
        }
    };
    dict(
        o,
        hd.root_dict,
        0,
        &[
            ("ACAD_GROUP", hd.group_dict),
            ("ACAD_LAYOUT", hd.layout_dict),
            ("ACAD_MLINESTYLE", hd.mlinestyle_dict),
            ("ACAD_PLOTSTYLENAME", hd.plotstyle_dict),
        ],
    );
    dict(o, hd.group_dict, hd.root_dict, &[]);
    dict(o, hd.layout_dict, hd.root_dict, &[("Model", hd.layout_model), ("Layout1", hd.layout_paper)]);
    dict(o, hd.mlinestyle_dict, hd.root_dict, &[("Standard", hd.mlinestyle_standard)]);
    // The plot-style dictionary every layer's group 390 points into.
    o.pair(0, "ACDBDICTIONARYWDFLT");
    o.pair(5, hex(hd.plotstyle_dict));
    o.pair(330, hex(hd.root_dict));
    o.pair(100, "AcDbDictionary");
    o.pair(281, 1);
    o.pair(3, "Normal");
    o.pair(350, hex(hd.plotstyle_normal));
    o.pair(100, "AcDbDictionaryWithDefault");
    o.pair(340, hex(hd.plotstyle_normal));
    o.pair(0, "ACDBPLACEHOLDER");
    o.pair(5, hex(hd.plotstyle_normal));
    o.pair(330, hex(hd.plotstyle_dict));
    for (h, name, record, tab) in
        [(hd.layout_model, "Model", hd.model_record, 0), (hd.layout_paper, "Layout1", hd.paper_record, 1)]
    {
        o.pair(0, "LAYOUT");
        o.pair(5, hex(h));
        o.pair(330, hex(hd.layout_dict));
        o.pair(100, "AcDbPlotSettings");
        o.pair(1, "");
        o.pair(4, "A3");
        o.pair(6, "");
        for (code, v) in [
            (40, 7.5),
            (41, 20.0),
            (42, 7.5),
            (43, 20.0),
            (44, 420.0),
            (45, 297.0),
            (46, 0.0),
            (47, 0.0),
            (48, 0.0),
            (49, 0.0),
            (140, 0.0),
            (141, 0.0),
            (142, 1.0),
            (143, 1.0),
        ] {
            o.real(code, v);
        }
        o.pair(70, if tab == 0 { 1024 } else { 0 });
        o.pair(72, 1);
        o.pair(73, 0);
        o.pair(74, 5);
        o.pair(7, "");
        o.pair(75, 16);
        o.pair(76, 0);
        o.pair(77, 2);
        o.pair(78, 300);
        o.real(147, 1.0);
        o.real(148, 0.0);
        o.real(149, 0.0);
        o.pair(100, "AcDbLayout");
        o.pair(1, name);
        o.pair(70, 1);
        o.pair(71, tab);
        o.real(10, 0.0);
        o.real(20, 0.0);
        o.real(11, 420.0);
        o.real(21, 297.0);
        o.point(12, DVec2::ZERO);
        // Empty extents, as a fresh layout has.
        for (code, v) in [(14, 1e20), (24, 1e20), (34, 1e20), (15, -1e20), (25, -1e20), (35, -1e20)] {
            o.pair(code, if v > 0.0 { "1e+20" } else { "-1e+20" });
        }
        o.real(146, 0.0);
        o.point(13, DVec2::ZERO);
        o.point(16, DVec2::X);
        o.point(17, DVec2::Y);
        o.pair(76, 1);
        o.pair(330, hex(record));
    }
    o.pair(0, "MLINESTYLE");
    o.pair(5, hex(hd.mlinestyle_standard));
    o.pair(330, hex(hd.mlinestyle_dict));
    o.pair(100, "AcDbMlineStyle");
    o.pair(2, "Standard");
    o.pair(70, 0);
    o.pair(3, "");
    o.pair(62, 256);
    o.real(51, 90.0);
    o.real(52, 90.0);
    o.pair(71, 2);
    for offset in [0.5, -0.5] {
        o.real(49, offset);
        o.pair(62, 256);
        o.pair(6, "BYLAYER");
    }
    o.pair(0, "ENDSEC");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_uses_autocad_codes_and_unicode_escapes() {
        assert_eq!(text_value("Ø0.5 ±0.05 90° ⌓"), "%%c0.5 %%p0.05 90%%d \\U+2313");
    }
}
