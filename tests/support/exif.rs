//! A photo's EXIF read back with kamadak-exif, a different crate from the one that
//! wrote it (little_exif), so a tag only one of them understands would show.

use exif::{In, Reader, Tag, Value};
use std::path::Path;

/// The EXIF of the JPEG at `path`.
pub fn read(path: &Path) -> exif::Exif {
    let f = std::fs::File::open(path).unwrap();
    Reader::new()
        .read_from_container(&mut std::io::BufReader::new(f))
        .unwrap_or_else(|e| panic!("{}: no readable EXIF: {e}", path.display()))
}

/// A text tag's value, without quotes.
pub fn text(e: &exif::Exif, tag: Tag) -> Option<String> {
    let f = e.get_field(tag, In::PRIMARY)?;
    match &f.value {
        Value::Ascii(v) => Some(
            v.iter()
                .map(|b| String::from_utf8_lossy(b).into_owned())
                .collect::<Vec<_>>()
                .join(""),
        ),
        _ => Some(f.display_value().to_string()),
    }
}

/// A GPS coordinate in signed degrees, from its D/M/S rationals and its N/S or E/W ref.
pub fn degrees(e: &exif::Exif, tag: Tag, reference: Tag) -> Option<f64> {
    let f = e.get_field(tag, In::PRIMARY)?;
    let Value::Rational(r) = &f.value else {
        return None;
    };
    let v: Vec<f64> = r.iter().map(|x| x.to_f64()).collect();
    let deg = v[0] + v[1] / 60.0 + v[2] / 3600.0;
    let negative = matches!(text(e, reference).as_deref(), Some("S") | Some("W"));
    Some(if negative { -deg } else { deg })
}
