//! Field splitting and integer parsing shared by the command and reply parsers.

/// Splits comma-separated fields, trimming spaces around each.
pub(crate) fn split_fields(text: &str) -> Vec<&str> {
    text.split(',').map(|f| f.trim_matches(' ')).collect()
}

/// Parses a decimal integer with an optional sign; `None` for anything else (or overflow).
pub(crate) fn parse_int(text: &str) -> Option<i64> {
    let digits = text.strip_prefix(['-', '+']).unwrap_or(text);
    if digits.is_empty() || digits.len() > 18 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    text.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integers() {
        let cases: &[(&str, Option<i64>)] = &[
            ("0", Some(0)),
            ("-5", Some(-5)),
            ("+7", Some(7)),
            ("2147483647", Some(2147483647)),
            ("", None),
            ("-", None),
            ("1.5", None),
            ("0x10", None),
            (" 1", None),
            ("9999999999999999999999", None),
        ];
        for (text, want) in cases {
            assert_eq!(parse_int(text), *want, "{text:?}");
        }
    }
}
