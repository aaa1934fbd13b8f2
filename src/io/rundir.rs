//! A run directory whose files carry a `.partial` suffix until the run ends.
//!
//! A run that completes renames every file to its final name and writes
//! `status.toml` with `state = "complete"`. A run stopped by a numerical fault renames
//! them with an `-incomplete` suffix before the extension and records the fault.
//! A killed run leaves the `.partial` names behind, so nothing looks complete that is not.

use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunStatus {
    Complete,
    Failed,
}

pub struct RunDir {
    pub root: PathBuf,
    files: Vec<String>,
}

impl RunDir {
    pub fn create(root: &Path) -> std::io::Result<Self> {
        std::fs::create_dir_all(root)?;
        // A status file from an earlier run in the same directory would vouch for this one.
        let _ = std::fs::remove_file(root.join("status.toml"));
        Ok(RunDir {
            root: root.to_path_buf(),
            files: Vec::new(),
        })
    }

    /// Path to write `name` to while the run is going (`name.partial`).
    pub fn partial(&mut self, name: &str) -> PathBuf {
        if !self.files.iter().any(|f| f == name) {
            self.files.push(name.to_string());
        }
        self.root.join(format!("{name}.partial"))
    }

    /// Final name of a file for a given outcome.
    pub fn final_name(name: &str, status: RunStatus) -> String {
        match status {
            RunStatus::Complete => name.to_string(),
            RunStatus::Failed => match name.rsplit_once('.') {
                Some((stem, ext)) => format!("{stem}-incomplete.{ext}"),
                None => format!("{name}-incomplete"),
            },
        }
    }

    /// Write a small file atomically (temporary name, then rename).
    pub fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
        let tmp = path.with_extension("tmp-write");
        std::fs::write(&tmp, contents)?;
        std::fs::rename(&tmp, path)
    }

    /// Rename every partial file for the outcome and write `status.toml`.
    pub fn finish(&self, status: RunStatus, detail: &str) -> std::io::Result<Vec<PathBuf>> {
        let mut out = Vec::new();
        for name in &self.files {
            let from = self.root.join(format!("{name}.partial"));
            if from.exists() {
                let to = self.root.join(Self::final_name(name, status));
                std::fs::rename(&from, &to)?;
                out.push(to);
            }
        }
        let state = match status {
            RunStatus::Complete => "complete",
            RunStatus::Failed => "failed",
        };
        let text = format!(
            "state = \"{state}\"\ndetail = {}\nfiles = [{}]\n",
            toml::Value::String(detail.to_string()),
            out.iter()
                .map(|p| format!("\"{}\"", p.file_name().unwrap().to_string_lossy()))
                .collect::<Vec<_>>()
                .join(", ")
        );
        Self::write_atomic(&self.root.join("status.toml"), text.as_bytes())?;
        Ok(out)
    }
}
