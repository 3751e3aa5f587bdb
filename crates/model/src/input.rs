//! Reading input files (URDF, scenes) defensively: what is not a regular file, or is larger
//! than a text input can sensibly be, is refused before a byte is read, so that
//! `/dev/zero`, a FIFO or a huge file gives an error instead of exhausting memory.

use std::io::Read;
use std::path::Path;

/// Reads the text file at `path`, refusing anything but a regular file of at most `limit`
/// bytes; the error says why (for a message `cannot read …: <why>`).
pub fn read_text_input(path: &Path, limit: u64) -> Result<String, String> {
    let metadata = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if metadata.is_dir() {
        return Err("it is a directory, not a file".to_string());
    }
    if !metadata.is_file() {
        return Err("it is not a regular file (a device, pipe or socket)".to_string());
    }
    let too_large =
        |bytes: u64| format!("it is {bytes} bytes, more than the {limit} an input file may have");
    if metadata.len() > limit {
        return Err(too_large(metadata.len()));
    }
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|file| file.take(limit + 1).read_to_string(&mut text))
        .map_err(|e| e.to_string())?;
    if text.len() as u64 > limit {
        return Err(too_large(text.len() as u64));
    }
    Ok(text)
}

/// The largest magnitude of a length, mass or inertia in a robot description (a thousand
/// kilometres, a thousand tonnes): beyond it arithmetic overflows far from the input.
pub(crate) const MAX_MAGNITUDE: f64 = 1e6;

/// A number as input messages show it: in exponent form when it is very large or very
/// small, so that 1e300 is not written out in 301 digits.
pub fn shown_number(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_shown_short() {
        assert_eq!(shown_number(1e300), "1e300");
        assert_eq!(shown_number(-2.5e-300), "-2.5e-300");
        assert_eq!(shown_number(0.25), "0.25");
        assert_eq!(shown_number(f64::NAN), "NaN");
    }

    #[test]
    fn devices_directories_and_large_files_are_refused_before_reading() {
        let dir = std::env::temp_dir().join(format!("workcell-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let error = read_text_input(&dir, 1 << 20).unwrap_err();
        assert!(error.contains("a directory"), "{error}");
        if Path::new("/dev/zero").exists() {
            let error = read_text_input(Path::new("/dev/zero"), 1 << 20).unwrap_err();
            assert!(error.contains("not a regular file"), "{error}");
        }
        let big = dir.join("big.txt");
        std::fs::write(&big, "x".repeat(2048)).unwrap();
        let error = read_text_input(&big, 1024).unwrap_err();
        assert!(
            error.contains("2048 bytes") && error.contains("1024"),
            "{error}"
        );
        let error = read_text_input(&dir.join("absent.txt"), 1024).unwrap_err();
        assert!(error.contains("No such file"), "{error}");
        assert_eq!(read_text_input(&big, 4096).unwrap().len(), 2048);
        std::fs::remove_dir_all(&dir).ok();
    }
}
