//! A folder for a unit test's files, removed when the guard is dropped — also when the test
//! fails, so that the suite leaves nothing in the system's temporary folder.

use std::path::{Path, PathBuf};

pub struct ScratchDir(PathBuf);

impl ScratchDir {
    /// An empty folder `swarf-TAG-PID` in the system's temporary folder (one left by an
    /// earlier, killed run is emptied first).
    pub fn new(tag: &str) -> Self {
        let d = std::env::temp_dir().join(format!("swarf-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d)
            .unwrap_or_else(|e| panic!("{}: cannot create a test folder: {e}", d.display()));
        Self(d)
    }
}

impl std::ops::Deref for ScratchDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_folder_exists_while_held_and_is_gone_after_a_panic() {
        let kept = std::panic::catch_unwind(|| {
            let d = ScratchDir::new("scratch-self-test");
            std::fs::write(d.join("f.txt"), "x").unwrap();
            assert!(d.join("f.txt").exists());
            let p = d.to_path_buf();
            std::panic::panic_any(p);
        })
        .unwrap_err();
        let p = kept.downcast::<PathBuf>().unwrap();
        assert!(!p.exists(), "{} is left behind", p.display());
    }
}
