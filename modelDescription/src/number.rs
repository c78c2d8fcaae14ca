//! Number formatting for `modelDescription.xml`: the shortest decimal text that parses
//! back to the same `f64` (Rust's `{:?}`, e.g. `0.1`, `1e-7`, `2.5e20`), which is a valid
//! `xs:double` lexical form. Non-finite values have no such text here: FMI tools disagree
//! on `INF`/`NaN`, so the writer omits them and [`crate::validate`] rejects them.

/// `x` as an `xs:double` literal, or `None` if `x` is not finite.
pub fn real(x: f64) -> Option<String> {
    x.is_finite().then(|| format!("{x:?}"))
}

/// Parse an `xs:double` literal (also accepts `INF`, `-INF`, `NaN` so that a reader can
/// report them as such instead of failing).
pub fn parse_real(s: &str) -> Option<f64> {
    match s.trim() {
        "INF" | "+INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        t => {
            // Rust accepts "inf", "infinity" and "nan" which xs:double does not.
            if t.chars()
                .any(|c| c.is_ascii_alphabetic() && c != 'e' && c != 'E')
            {
                None
            } else {
                t.parse().ok()
            }
        }
    }
}

/// Parse an `xs:boolean` literal.
pub fn parse_bool(s: &str) -> Option<bool> {
    match s.trim() {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shortest_round_trip_text() {
        for x in [
            0.0,
            -0.0,
            0.1,
            1.0 / 3.0,
            1e-7,
            6.02214076e23,
            -1.7976931348623157e308,
            5e-324,
            std::f64::consts::PI,
            180.0 / std::f64::consts::PI,
        ] {
            let s = real(x).unwrap();
            assert_eq!(parse_real(&s).unwrap().to_bits(), x.to_bits(), "{s}");
            // xs:double lexical space: no "inf"/"nan", digits, '.', sign, exponent.
            assert!(
                s.chars()
                    .all(|c| c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e')),
                "{s}"
            );
        }
        assert_eq!(real(0.1).unwrap(), "0.1");
        assert_eq!(real(1e-7).unwrap(), "1e-7");
        assert_eq!(real(f64::INFINITY), None);
        assert_eq!(real(f64::NAN), None);
        assert_eq!(parse_real("inf"), None);
        assert_eq!(parse_real("INF"), Some(f64::INFINITY));
        assert!(parse_real("NaN").unwrap().is_nan());
        assert_eq!(parse_real("1E3"), Some(1000.0));
        assert_eq!(parse_real("abc"), None);
    }
}
