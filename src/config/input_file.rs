//! Files a user hands us, read with limits. A path that is not a regular file (a FIFO,
//! a device such as /dev/zero, a folder) is refused before it is opened, so nothing
//! hangs on a pipe or reads forever; a file over its size limit is refused before it
//! is read; and a file that grows while it is read is read no further than its limit.
//! The errors say why in words and leave the path to the caller's message.

use std::io::Read;
use std::path::Path;

/// Profiles, styles, themes, scenes (TOML): a few kilobytes each.
pub const CONFIG_MAX: u64 = 1 << 20;
/// A layout (JSON) or a labels file.
pub const DATA_MAX: u64 = 16 << 20;
/// A key file.
pub const KEY_MAX: u64 = 4 << 10;
/// One photo or recorded frame.
pub const IMAGE_MAX: u64 = 256 << 20;
/// A recording's line file (an hour of flight is tens of megabytes).
pub const LINES_MAX: u64 = 1 << 30;

fn refused(why: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidInput, why)
}

/// Readable size in words.
fn size(bytes: u64) -> String {
    match bytes {
        b if b >= 1 << 30 => format!("{:.1} GiB", b as f64 / (1u64 << 30) as f64),
        b if b >= 1 << 20 => format!("{:.1} MiB", b as f64 / (1u64 << 20) as f64),
        b if b >= 1 << 10 => format!("{:.1} KiB", b as f64 / 1024.0),
        b => format!("{b} bytes"),
    }
}

/// The size of `path` if it is a regular file of at most `max` bytes.
pub fn regular(path: &Path, max: u64) -> std::io::Result<u64> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(refused(
            "it is not a regular file (a FIFO, a device or a folder); give the path of a file"
                .into(),
        ));
    }
    if meta.len() > max {
        return Err(refused(format!(
            "it is {}, more than the {} such a file may be",
            size(meta.len()),
            size(max)
        )));
    }
    Ok(meta.len())
}

/// The bytes of `path`, a regular file of at most `max` bytes.
pub fn read(path: &Path, max: u64) -> std::io::Result<Vec<u8>> {
    let len = regular(path, max)?;
    let mut bytes = Vec::with_capacity(len as usize);
    std::fs::File::open(path)?
        .take(max + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max {
        return Err(refused(format!(
            "it grew past the {} such a file may be while it was read",
            size(max)
        )));
    }
    Ok(bytes)
}

/// The text of `path`, a regular UTF-8 file of at most `max` bytes.
pub fn read_text(path: &Path, max: u64) -> std::io::Result<String> {
    String::from_utf8(read(path, max)?).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "it is not text (UTF-8); give a text file",
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pipes_devices_folders_and_big_files_are_refused_before_they_are_read() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("fifo");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a NUL-terminated path; mkfifo only creates the node.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let t0 = std::time::Instant::now();
        let e = read(&fifo, CONFIG_MAX).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        assert!(t0.elapsed().as_secs() < 1, "a FIFO is never opened");
        let e = read(Path::new("/dev/zero"), CONFIG_MAX).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let e = read(dir.path(), CONFIG_MAX).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let big = dir.path().join("big.toml");
        std::fs::write(&big, vec![b'#'; 2 << 20]).unwrap();
        let e = read_text(&big, CONFIG_MAX).unwrap_err();
        assert!(
            e.to_string().contains("2.0 MiB, more than the 1.0 MiB"),
            "{e}"
        );
        let ok = dir.path().join("ok.toml");
        std::fs::write(&ok, "a = 1\n").unwrap();
        assert_eq!(read_text(&ok, CONFIG_MAX).unwrap(), "a = 1\n");
        std::fs::write(&ok, [0xff, 0xfe]).unwrap();
        assert!(read_text(&ok, CONFIG_MAX)
            .unwrap_err()
            .to_string()
            .contains("not text"));
    }
}
