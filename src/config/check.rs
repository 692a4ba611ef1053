//! The one checker of configuration values, for styles, themes and profiles alike: a
//! value out of bounds is an error that names the file, the key, the value and what is
//! allowed, and a value in bounds is stored.

use super::error::ConfigError;
use ratatui::style::Color;
use std::str::FromStr;

/// Checks the values of one file.
#[derive(Debug, Clone, Copy)]
pub struct Check<'a> {
    file: &'a str,
}

impl<'a> Check<'a> {
    /// A checker for the file shown as `file`.
    pub fn new(file: &'a str) -> Check<'a> {
        Check { file }
    }

    /// The file, as errors show it.
    pub fn file(&self) -> &'a str {
        self.file
    }

    /// The error for `key` set to `value`, with what is allowed.
    pub fn err(&self, key: &str, value: impl std::fmt::Display, allowed: &str) -> ConfigError {
        ConfigError::Value {
            file: self.file.to_string(),
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }

    /// A number from `lo` to `hi` (greater than `lo` when `open_low`), stored in `into`.
    pub fn num(
        &self,
        key: &str,
        v: Option<f64>,
        lo: f64,
        hi: f64,
        open_low: bool,
        into: &mut f64,
    ) -> Result<(), ConfigError> {
        if let Some(v) = v {
            let ok = v.is_finite() && v <= hi && if open_low { v > lo } else { v >= lo };
            if !ok {
                let allowed = if open_low {
                    format!("a number greater than {lo} and at most {hi}")
                } else {
                    format!("a number from {lo} to {hi}")
                };
                return Err(self.err(key, v, &allowed));
            }
            *into = v;
        }
        Ok(())
    }

    /// An angle in `range`, degrees, stored in `into`.
    pub fn degrees(
        &self,
        key: &str,
        v: Option<f64>,
        range: std::ops::RangeInclusive<f64>,
        into: &mut f64,
    ) -> Result<(), ConfigError> {
        if let Some(v) = v {
            if !(v.is_finite() && range.contains(&v)) {
                let allowed = format!("degrees from {} to {}", range.start(), range.end());
                return Err(self.err(key, v, &allowed));
            }
            *into = v;
        }
        Ok(())
    }

    /// A colour as ratatui reads one, stored in `into`.
    pub fn color(
        &self,
        key: &str,
        v: &Option<String>,
        into: &mut Color,
    ) -> Result<(), ConfigError> {
        if let Some(text) = v {
            *into = Color::from_str(text.trim()).map_err(|_| {
                self.err(
                    key,
                    format!("{text:?}"),
                    "a colour: \"#rrggbb\", a name such as \"lightblue\" or \"darkgray\", \
                     an index from 0 to 255, or \"reset\"",
                )
            })?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_in_bounds_are_stored_and_others_named_with_the_file_and_key() {
        let c = Check::new("profiles/x.toml");
        let mut v = 1.0;
        c.num("a.b", Some(2.5), 0.0, 3.0, true, &mut v).unwrap();
        assert_eq!(v, 2.5);
        c.num("a.b", None, 0.0, 3.0, true, &mut v).unwrap();
        assert_eq!(v, 2.5, "an absent key keeps the value below");
        let e = c.num("a.b", Some(0.0), 0.0, 3.0, true, &mut v).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("profiles/x.toml") && text.contains("a.b"),
            "{text}"
        );
        assert!(text.contains("greater than 0 and at most 3"), "{text}");
        assert!(c
            .num("a.b", Some(f64::NAN), 0.0, 3.0, false, &mut v)
            .is_err());
        assert!(c.degrees("d", Some(46.0), 0.0..=45.0, &mut v).is_err());
        let mut col = Color::Reset;
        c.color("colors.text", &Some("#102030".into()), &mut col)
            .unwrap();
        assert_eq!(col, Color::Rgb(0x10, 0x20, 0x30));
        assert!(c
            .color("colors.text", &Some("ultraviolet".into()), &mut col)
            .is_err());
    }
}
