//! The text helpers of the check's documents: a Markdown table, HTML escaping, and the numbers as
//! the report writes them (about 4 significant digits, signed margins, percentages, distances).

use crate::num::trimmed;
use crate::report::check::SensitivityRow;

/// A GitHub-flavoured Markdown table; `|` in a cell is escaped.
pub(super) fn table(head: &[&str], rows: Vec<Vec<String>>) -> String {
    let line = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
    let mut t = line(head.iter().map(|h| h.to_string()).collect());
    t += &line(head.iter().map(|_| "---".to_string()).collect());
    for row in rows {
        t += &line(row.into_iter().map(|c| c.replace('|', "\\|")).collect());
    }
    t
}

pub(super) fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

pub(super) fn list_or(items: &[String], none: &str) -> String {
    if items.is_empty() {
        none.into()
    } else {
        items.join(", ")
    }
}

pub(super) fn at(v: &[f64], i: usize, f: fn(f64) -> String) -> String {
    v.get(i).map_or("–".into(), |&x| f(x))
}

pub(super) fn first(v: &[f64]) -> f64 {
    v.first().copied().unwrap_or(f64::NAN)
}

pub(super) fn last(v: &[f64]) -> f64 {
    v.last().copied().unwrap_or(f64::NAN)
}

/// A number to about 4 significant digits, trailing zeros dropped; `∞`, `−∞`, `–` (NaN).
pub(super) fn g(v: f64) -> String {
    if v.is_nan() {
        return "–".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "∞" } else { "−∞" }.into();
    }
    let a = v.abs();
    let digits = if a >= 1000.0 {
        0
    } else if a >= 100.0 {
        1
    } else if a >= 10.0 {
        2
    } else if a >= 0.01 || a == 0.0 {
        3
    } else {
        // Small numbers (a relative tolerance, a mesh bound): 3 significant digits.
        (2 - a.log10().floor() as i32).clamp(3, 12) as usize
    };
    // The typographic minus, as in the signed margins.
    trimmed(v, digits).replace('-', "−")
}

/// A signed number with `digits` decimals (`+1.2`, `−0.4`).
pub(super) fn signed(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return g(v);
    }
    format!("{v:+.digits$}").replace('-', "−")
}

/// A margin (fraction of FOV_des) as a signed percentage of FOV_des, `+2.10 %`.
pub(super) fn pct(m: f64) -> String {
    if m.is_finite() {
        format!("{} %", signed(100.0 * m, 2))
    } else {
        g(m)
    }
}

/// A fraction (a yield) as a percentage with one decimal, `96.2 %`.
pub(super) fn pct0(y: f64) -> String {
    if y.is_finite() {
        format!("{:.1} %", 100.0 * y)
    } else {
        g(y)
    }
}

/// A scene distance: mm, or infinity.
pub(super) fn distance(mm: Option<f64>) -> String {
    match mm {
        Some(d) if d.is_finite() => format!("{} mm", g(d)),
        _ => "infinity".into(),
    }
}

/// A deviation's bound with its unit, e.g. `±0.05 mm`.
pub(super) fn bound(s: &SensitivityRow) -> String {
    let unit = if s.unit.is_empty() { String::new() } else { format!(" {}", s.unit) };
    format!("±{}{unit}", g(s.bound))
}
