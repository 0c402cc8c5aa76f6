//! Credentials kept off the command line: a password from the environment
//! ([`PASSWORD_ENV`]) or from a file only its owner can read, as ssh
//! requires of private keys. A password given as a command-line argument
//! is visible to every local user in the process list.

use std::path::Path;

use crate::Error;

/// The environment variable a node reads its password from.
pub const PASSWORD_ENV: &str = "SHRI_PASSWORD";

/// The largest password or dictionary file read (bytes): a secret file is
/// small, and a wrong path (a log, a device) must not be read whole.
pub const MAX_SECRET_FILE: u64 = 64 * 1024;

fn err(path: &Path, message: impl Into<String>) -> Error {
    Error::Config(shri_core::ConfigError::new(
        path.display().to_string(),
        message.into(),
    ))
}

/// Checks that `path` is a regular file that only its owner may read or
/// write (no group or other permission bits, e.g. mode 0600 or 0400) and
/// not larger than [`MAX_SECRET_FILE`].
///
/// # Errors
/// [`Error::Config`] naming the file: missing, not a regular file, too
/// large, or readable by others (with the mode and the fix).
pub fn check_private(path: &Path) -> Result<(), Error> {
    let meta = std::fs::metadata(path).map_err(|e| err(path, e.to_string()))?;
    if !meta.is_file() {
        return Err(err(path, "not a regular file"));
    }
    if meta.len() > MAX_SECRET_FILE {
        return Err(err(
            path,
            format!(
                "{} bytes, more than a secret file holds ({MAX_SECRET_FILE})",
                meta.len()
            ),
        ));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = meta.permissions().mode() & 0o777;
        if mode & 0o077 != 0 {
            return Err(err(
                path,
                format!(
                    "mode {mode:04o} lets other users read or write it; make it \
                     private (chmod 600 {})",
                    path.display()
                ),
            ));
        }
    }
    Ok(())
}

/// The password in `path`: its first line, without the line ending, after
/// [`check_private`].
///
/// # Errors
/// As [`check_private`], an unreadable file, an empty first line.
pub fn read_password_file(path: &Path) -> Result<String, Error> {
    check_private(path)?;
    let text = std::fs::read_to_string(path).map_err(|e| err(path, e.to_string()))?;
    let line = text.lines().next().unwrap_or("");
    if line.is_empty() {
        return Err(err(path, "the first line (the password) is empty"));
    }
    Ok(line.to_string())
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn private_files_only() {
        let dir = std::env::temp_dir().join(format!("shri-secret-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("pw");
        std::fs::write(&f, "s3cret\nignored\n").unwrap();
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o644)).unwrap();
        let e = read_password_file(&f).unwrap_err().to_string();
        assert!(e.contains("0644") && e.contains("chmod 600"), "{e}");
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o600)).unwrap();
        assert_eq!(read_password_file(&f).unwrap(), "s3cret");
        std::fs::write(&f, "\n").unwrap();
        assert!(
            read_password_file(&f)
                .unwrap_err()
                .to_string()
                .contains("empty")
        );
        assert!(check_private(&dir).is_err(), "a directory");
        assert!(check_private(&dir.join("missing")).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
