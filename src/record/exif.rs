//! The EXIF block of a photo, so that any photo tool knows what it is: when it was taken
//! (DateTimeOriginal in UTC, with OffsetTimeOriginal `+00:00`), what took it (Make
//! `skyframe`, Model the link), Software (the version), ImageDescription (style,
//! strategy and E), and GPS where the link has a position fix. Written with little_exif
//! into the encoded JPEG, before the photo store's durable write.

use crate::drone::GeoFix;
use little_exif::exif_tag::ExifTag;
use little_exif::filetype::FileExtension;
use little_exif::metadata::Metadata;
use little_exif::rational::uR64;

/// What a photo's EXIF says.
#[derive(Debug, Clone, PartialEq)]
pub struct PhotoExif {
    /// When it was taken, ms since the Unix epoch.
    pub taken_ms: i64,
    /// The link that took it (`sim:portrait`, `tello 127.0.0.1`).
    pub link: String,
    /// Style, strategy and score, in a line.
    pub description: String,
    /// Where it was taken, when known.
    pub gps: Option<GeoFix>,
}

/// `YYYY:MM:DD HH:MM:SS`, EXIF's own date format, in UTC.
pub(crate) fn exif_date(ms: i64) -> String {
    let (days, ms) = (ms.div_euclid(86_400_000), ms.rem_euclid(86_400_000));
    let (y, m, d) = crate::drone::clock::civil(days);
    let s = ms / 1000;
    format!(
        "{y:04}:{m:02}:{d:02} {:02}:{:02}:{:02}",
        s / 3600,
        s / 60 % 60,
        s % 60
    )
}

/// Degrees as EXIF's degrees, minutes and seconds (to 1/1000 s, about 3 cm).
fn dms(deg: f64) -> Vec<uR64> {
    let deg = deg.abs();
    let whole = deg.floor();
    let minutes = ((deg - whole) * 60.0).floor();
    let millis = (((deg - whole) * 60.0 - minutes) * 60_000.0).round();
    vec![
        uR64 {
            nominator: whole as u32,
            denominator: 1,
        },
        uR64 {
            nominator: minutes as u32,
            denominator: 1,
        },
        uR64 {
            nominator: millis as u32,
            denominator: 1000,
        },
    ]
}

/// The EXIF metadata for `e`.
pub fn metadata(e: &PhotoExif) -> Metadata {
    let mut m = Metadata::new();
    m.set_tag(ExifTag::Make("skyframe".into()));
    m.set_tag(ExifTag::Model(e.link.clone()));
    m.set_tag(ExifTag::Software(format!(
        "skyframe {}",
        env!("CARGO_PKG_VERSION")
    )));
    m.set_tag(ExifTag::ImageDescription(e.description.clone()));
    m.set_tag(ExifTag::DateTimeOriginal(exif_date(e.taken_ms)));
    m.set_tag(ExifTag::OffsetTimeOriginal("+00:00".into()));
    if let Some(g) = e
        .gps
        .filter(|g| g.lat_deg.is_finite() && g.lon_deg.is_finite())
    {
        m.set_tag(ExifTag::GPSVersionID(vec![2, 3, 0, 0]));
        let ns = if g.lat_deg >= 0.0 { "N" } else { "S" };
        let ew = if g.lon_deg >= 0.0 { "E" } else { "W" };
        m.set_tag(ExifTag::GPSLatitudeRef(ns.into()));
        m.set_tag(ExifTag::GPSLatitude(dms(g.lat_deg)));
        m.set_tag(ExifTag::GPSLongitudeRef(ew.into()));
        m.set_tag(ExifTag::GPSLongitude(dms(g.lon_deg)));
        if g.alt_m.is_finite() {
            m.set_tag(ExifTag::GPSAltitudeRef(vec![u8::from(g.alt_m < 0.0)]));
            m.set_tag(ExifTag::GPSAltitude(vec![uR64 {
                nominator: (g.alt_m.abs() * 100.0).round() as u32,
                denominator: 100,
            }]));
        }
    }
    m
}

/// Writes `e` into the JPEG in `jpeg`.
pub(crate) fn embed(jpeg: &mut Vec<u8>, e: &PhotoExif) -> std::io::Result<()> {
    metadata(e).write_to_vec(jpeg, FileExtension::JPEG)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exif_dates_and_degrees() {
        // 2026-12-16 07:35:09 UTC.
        assert_eq!(exif_date(1_797_406_509_000), "2026:12:16 07:35:09");
        let d = dms(47.397_742);
        assert_eq!((d[0].nominator, d[1].nominator), (47, 23));
        let secs = d[2].nominator as f64 / d[2].denominator as f64;
        assert!((secs - 51.871).abs() < 0.002, "{secs}");
    }
}
