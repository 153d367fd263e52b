//! [`FirmwareVersion`]: a version number in the firmware's `d.dd` form, as `B` reports it
//! (`b,6.01,6.00`; kMatlab's `kBios` reads it with `sscanf('b,%f,%f')`, spec 7).

use std::fmt;
use std::str::FromStr;

/// A firmware or protocol version: `<major>.<hundredths>`, e.g. `6.01`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FirmwareVersion {
    /// The part before the point (0..=99).
    pub major: u8,
    /// The two digits after the point (0..=99).
    pub minor: u8,
}

/// A text that is not a `d.dd` version.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{text:?} is not a firmware version of the form d.dd (one or two digits, a point, two digits)"
)]
pub struct VersionError {
    /// The text, shortened to 32 characters.
    pub text: String,
}

impl FirmwareVersion {
    /// The Khepera II BIOS of the manual's banner (`Rev. 6.01`).
    pub const KHEPERA_II_BIOS: FirmwareVersion = FirmwareVersion::new(6, 1);
    /// The protocol version the emulator reports by default.
    pub const KHEPERA_II_PROTOCOL: FirmwareVersion = FirmwareVersion::new(6, 0);

    /// `major.minor` (`minor` as two digits); values above 99 are clamped to 99.
    pub const fn new(major: u8, minor: u8) -> FirmwareVersion {
        FirmwareVersion {
            major: if major > 99 { 99 } else { major },
            minor: if minor > 99 { 99 } else { minor },
        }
    }
}

impl fmt::Display for FirmwareVersion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{:02}", self.major, self.minor)
    }
}

impl FromStr for FirmwareVersion {
    type Err = VersionError;

    fn from_str(text: &str) -> Result<FirmwareVersion, VersionError> {
        let bad = || VersionError {
            text: text.chars().take(32).collect(),
        };
        let (major, minor) = text.split_once('.').ok_or_else(bad)?;
        let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
        if !digits(major) || major.len() > 2 || !digits(minor) || minor.len() != 2 {
            return Err(bad());
        }
        Ok(FirmwareVersion {
            major: major.parse().map_err(|_| bad())?,
            minor: minor.parse().map_err(|_| bad())?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_firmware_form_parses_and_it_round_trips() {
        let cases: &[(&str, Option<(u8, u8)>)] = &[
            ("6.01", Some((6, 1))),
            ("5.00", Some((5, 0))),
            ("10.99", Some((10, 99))),
            ("0.1.0", None),
            ("6.1", None),
            ("6.001", None),
            ("O.01", None),
            ("6.0U", None),
            (".01", None),
            ("6.", None),
            ("100.01", None),
            ("+6.01", None),
            ("", None),
        ];
        for &(text, want) in cases {
            let got = text
                .parse::<FirmwareVersion>()
                .ok()
                .map(|v| (v.major, v.minor));
            assert_eq!(got, want, "{text:?}");
            if want.is_some() {
                assert_eq!(text.parse::<FirmwareVersion>().unwrap().to_string(), text);
            }
        }
    }
}
