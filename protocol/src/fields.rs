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

/// Parses an integer exactly as the firmware prints one: an optional `-`, then digits with no
/// leading zero (`0` alone is zero); no `+`, no spaces, no `-0`. A reply field in any other form
/// was changed on the line, so it is refused rather than read as a value.
pub(crate) fn parse_reply_int(text: &str) -> Option<i64> {
    let digits = text.strip_prefix('-').unwrap_or(text);
    let canonical = digits.bytes().all(|b| b.is_ascii_digit())
        && (digits == "0" && digits.len() == text.len()
            || !digits.starts_with('0') && !digits.is_empty());
    if canonical {
        parse_int(text)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reply_integers_are_in_the_firmware_s_form() {
        let cases: &[(&str, Option<i64>)] = &[
            ("0", Some(0)),
            ("-5", Some(-5)),
            ("1023", Some(1023)),
            ("-2147483648", Some(-2147483648)),
            ("+7", None),
            ("-0", None),
            ("007", None),
            ("-07", None),
            ("", None),
            ("-", None),
            (" 1", None),
            ("1 ", None),
            ("1O", None),
        ];
        for (text, want) in cases {
            assert_eq!(parse_reply_int(text), *want, "{text:?}");
        }
    }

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
