//! Number formatting, the crate's one home for it (imports nothing of the crate): [`shortest`], the
//! exact decimal of a real (DXF, SVG, Excellon and the spec's messages), [`trimmed`], a real to at
//! most a number of decimals (G-code, plot ticks, report figures), and [`fmt_dim`], a length's text.

/// The shortest decimal that reads back as the same f64 (Rust's `Display`, which never uses an
/// exponent), always with a decimal point, `-0` folded to `0`: `7.0`, `0.25`, `0.000000000001`.
/// Exact, so a bulge or a radius survives a round trip bit for bit.
pub fn shortest(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    let mut s = format!("{v}");
    if !s.contains('.') && v.is_finite() {
        s.push_str(".0");
    }
    s
}

/// `v` rounded to `decimals` decimals (the standard library's exact decimal rounding), trailing zeros
/// and a trailing point trimmed, `-0` folded to `0`: `trimmed(12.34567, 4)` is `12.3457`,
/// `trimmed(-0.00001, 4)` is `0`.
pub fn trimmed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.') } else { &s };
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// A length in mm for a drawing's or a note's text: to the µm (at most 3 decimals), trailing zeros trimmed.
pub fn fmt_dim(v: f64) -> String {
    trimmed(v, 3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shortest_round_trips_without_exponents() {
        assert_eq!(shortest(7.0), "7.0");
        assert_eq!(shortest(-0.0), "0.0");
        assert_eq!(shortest(0.25), "0.25");
        assert_eq!(shortest(1e-12), "0.000000000001");
        for v in [1.0 / 3.0, 24.499999999999996, -7.142857142857143, 1e20] {
            assert_eq!(shortest(v).parse::<f64>().unwrap(), v);
            assert!(!shortest(v).contains('e'));
        }
    }

    #[test]
    fn trimmed_drops_zeros_and_signed_zero() {
        assert_eq!(trimmed(1.0, 4), "1");
        assert_eq!(trimmed(-0.00001, 4), "0");
        assert_eq!(trimmed(12.34567, 4), "12.3457");
        assert_eq!(trimmed(-3.5, 4), "-3.5");
        assert_eq!(trimmed(-0.00015, 4), "-0.0001");
        assert_eq!(trimmed(100.05, 4), "100.05");
        assert_eq!(trimmed(2.5, 3), "2.5");
        assert_eq!(trimmed(-0.0004, 3), "0");
        assert_eq!(trimmed(1.000004, 5), "1");
        assert_eq!(trimmed(120.0, 0), "120");
        assert_eq!(trimmed(f64::INFINITY, 3), "inf");
    }

    #[test]
    fn dimension_text_is_trimmed() {
        assert_eq!(fmt_dim(7.0), "7");
        assert_eq!(fmt_dim(7.5), "7.5");
        assert_eq!(fmt_dim(0.86698), "0.867");
        assert_eq!(fmt_dim(-0.0001), "0");
    }
}
