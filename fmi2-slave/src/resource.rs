//! `fmuResourceLocation` (an URI, FMI 2.0 §2.1.6) to a local directory.

use std::path::{Path, PathBuf};

/// The directory named by `fmuResourceLocation`.
///
/// Accepted: `file:///abs/path`, `file://localhost/abs/path`, `file:/abs/path`, with or
/// without a trailing slash, percent-encoded; also a plain absolute path, which some
/// tools pass. Other schemes (`http:` …) and relative paths are errors.
pub fn resource_dir(location: &str) -> Result<PathBuf, String> {
    let rest = if let Some(r) = strip_prefix_ignore_case(location, "file://") {
        // authority: empty or localhost
        if let Some(r) = strip_prefix_ignore_case(r, "localhost/") {
            format!("/{r}")
        } else if r.starts_with('/') {
            r.to_string()
        } else {
            return Err(format!(
                "fmuResourceLocation '{location}': only local file URIs are supported (host part found)"
            ));
        }
    } else if let Some(r) = strip_prefix_ignore_case(location, "file:") {
        if !r.starts_with('/') {
            return Err(format!(
                "fmuResourceLocation '{location}': the file URI path must be absolute"
            ));
        }
        r.to_string()
    } else if location.starts_with('/') {
        location.to_string()
    } else {
        return Err(format!(
            "fmuResourceLocation '{location}' is not a file URI (expected file:///path/to/resources)"
        ));
    };
    let decoded = percent_decode(&rest)
        .ok_or_else(|| format!("fmuResourceLocation '{location}': invalid percent-encoding"))?;
    // Collapse the leading slashes of `file:////x` forms to one.
    let trimmed = decoded.trim_start_matches('/');
    let mut path = PathBuf::from(format!("/{trimmed}"));
    if path.as_os_str().len() > 1 && decoded.ends_with('/') {
        // PathBuf ignores a trailing slash already; keep the path as is.
        path = PathBuf::from(path.to_string_lossy().trim_end_matches('/').to_string());
    }
    Ok(path)
}

/// The file `name` inside the resources directory `dir`, for a file an FMU reads on the
/// user's say-so (a parameter such as a model file name). `name` must be a plain file
/// name: no path separators, no `..`, not absolute, no NUL, not empty; and after
/// resolving symbolic links the file must still lie inside `dir`. The error never quotes
/// anything but `name` itself.
pub fn resource_file(dir: &Path, name: &str) -> Result<PathBuf, String> {
    if name.is_empty() {
        return Err("an empty file name".into());
    }
    if name.contains(['/', '\\', '\0']) || name == ".." || name == "." || name.contains(':') {
        return Err(format!(
            "'{name}' is not a plain file name in the FMU's resources/ (no folders, no '..', no drive or absolute paths)"
        ));
    }
    let root = dir
        .canonicalize()
        .map_err(|e| format!("the resources folder cannot be resolved: {e}"))?;
    let path = root.join(name);
    let real = path
        .canonicalize()
        .map_err(|e| format!("'{name}' is not in the FMU's resources/: {e}"))?;
    if !real.starts_with(&root) {
        return Err(format!(
            "'{name}' leads out of the FMU's resources/ (a symbolic link); refused"
        ));
    }
    Ok(real)
}

fn strip_prefix_ignore_case<'a>(s: &'a str, prefix: &str) -> Option<&'a str> {
    if s.len() >= prefix.len()
        && s.as_bytes()[..prefix.len()].eq_ignore_ascii_case(prefix.as_bytes())
    {
        Some(&s[prefix.len()..])
    } else {
        None
    }
}

fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3)?;
            let hex = std::str::from_utf8(hex).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_files_stay_inside() {
        let d = std::env::temp_dir().join(format!("fmi2-slave-res-{}", std::process::id()));
        let res = d.join("resources");
        std::fs::create_dir_all(&res).unwrap();
        std::fs::write(res.join("model.toml"), "x").unwrap();
        std::fs::write(d.join("secret.toml"), "root:x:0:0").unwrap();
        assert_eq!(
            resource_file(&res, "model.toml").unwrap(),
            res.join("model.toml").canonicalize().unwrap()
        );
        for bad in [
            "../secret.toml",
            "/etc/passwd",
            "a/b.toml",
            "..",
            "",
            "C:x",
            "a\\b",
        ] {
            let e = resource_file(&res, bad).unwrap_err();
            assert!(!e.contains("root:x"), "{e}");
        }
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(d.join("secret.toml"), res.join("link.toml")).unwrap();
            let e = resource_file(&res, "link.toml").unwrap_err();
            assert!(e.contains("leads out"), "{e}");
        }
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn accepts_the_usual_forms() {
        let want = PathBuf::from("/tmp/fmu x/resources");
        for loc in [
            "file:///tmp/fmu%20x/resources",
            "file:///tmp/fmu%20x/resources/",
            "file:/tmp/fmu%20x/resources/",
            "file:/tmp/fmu x/resources",
            "file://localhost/tmp/fmu%20x/resources",
            "FILE:///tmp/fmu%20x/resources",
            "/tmp/fmu x/resources/",
        ] {
            assert_eq!(resource_dir(loc).unwrap(), want, "{loc}");
        }
        assert_eq!(resource_dir("file:///").unwrap(), PathBuf::from("/"));
    }

    #[test]
    fn rejects_what_it_cannot_use() {
        assert!(
            resource_dir("http://example.com/r")
                .unwrap_err()
                .contains("not a file URI")
        );
        assert!(
            resource_dir("file://server/share")
                .unwrap_err()
                .contains("host")
        );
        assert!(
            resource_dir("file:relative")
                .unwrap_err()
                .contains("absolute")
        );
        assert!(
            resource_dir("file:///a%zz")
                .unwrap_err()
                .contains("percent")
        );
        assert!(resource_dir("relative/dir").is_err());
    }
}
