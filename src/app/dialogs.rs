//! Native file dialogs (rfd, through the XDG desktop portal on Linux) on their own thread, so
//! the frame never waits for one; the chosen path comes back to `finish_dialogs`.

use std::path::PathBuf;
use std::sync::mpsc::{channel, Receiver};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    OpenScenario,
    SaveScenario,
    ImportTool,
    ImportRecording,
    OpenRecordingSet,
    OpenDiagnosis,
    ExportScreenshot,
    ExportVtk,
}

impl Purpose {
    fn title(self) -> &'static str {
        match self {
            Purpose::OpenScenario => "Open a scenario",
            Purpose::SaveScenario => "Save the scenario",
            Purpose::ImportTool => "Import a tool mesh or grain",
            Purpose::ImportRecording => "Import a force recording",
            Purpose::OpenRecordingSet => "Open a recording set (manifest)",
            Purpose::OpenDiagnosis => "Open a diagnosis (verdict.json)",
            Purpose::ExportScreenshot => "Export a screenshot",
            Purpose::ExportVtk => "Export the frame as VTK",
        }
    }

    fn filter(self) -> (&'static str, &'static [&'static str]) {
        match self {
            Purpose::OpenScenario | Purpose::SaveScenario => ("scenario", &["toml"]),
            Purpose::ImportTool => (
                "tool mesh or grain measurement",
                &["stl", "al3d", "xyz", "txt", "csv", "ply"],
            ),
            Purpose::ImportRecording => ("recording", &["csv"]),
            Purpose::OpenRecordingSet => ("recording set manifest", &["toml"]),
            Purpose::OpenDiagnosis => ("diagnosis verdict", &["json"]),
            Purpose::ExportScreenshot => ("PNG image", &["png"]),
            Purpose::ExportVtk => ("VTK unstructured grid", &["vtu"]),
        }
    }

    fn saves(self) -> bool {
        matches!(
            self,
            Purpose::SaveScenario | Purpose::ExportScreenshot | Purpose::ExportVtk
        )
    }
}

#[derive(bevy::prelude::Resource, Default)]
pub struct Dialogs {
    pending: Option<(Purpose, std::sync::Mutex<Receiver<Option<PathBuf>>>)>,
}

impl Dialogs {
    pub fn busy(&self) -> bool {
        self.pending.is_some()
    }

    /// Open a dialog for `purpose` (one at a time).
    pub fn ask(&mut self, purpose: Purpose) {
        if self.pending.is_some() {
            return;
        }
        let (tx, rx) = channel();
        std::thread::spawn(move || {
            let (name, ext) = purpose.filter();
            let d = rfd::FileDialog::new()
                .set_title(purpose.title())
                .add_filter(name, ext);
            let path = if purpose.saves() {
                d.set_file_name(format!("swarf.{}", ext[0])).save_file()
            } else {
                d.pick_file()
            };
            let _ = tx.send(path);
        });
        self.pending = Some((purpose, std::sync::Mutex::new(rx)));
    }

    /// The dialog's answer once it is closed: the purpose and the path (None: cancelled, or
    /// no dialog service on this desktop).
    pub fn poll(&mut self) -> Option<(Purpose, Option<PathBuf>)> {
        let (purpose, rx) = self.pending.as_ref()?;
        let got = rx.lock().ok()?.try_recv();
        match got {
            Ok(path) => {
                let p = *purpose;
                self.pending = None;
                Some((p, path))
            }
            Err(std::sync::mpsc::TryRecvError::Empty) => None,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                let p = *purpose;
                self.pending = None;
                Some((p, None))
            }
        }
    }
}

/// A force recording read on a thread of its own, so that a large file never stalls a frame:
/// what comes back is the recording thinned for the plot and its full sample count.
#[derive(bevy::prelude::Resource, Default)]
pub struct RecordingLoad {
    pending: Option<(String, std::sync::Mutex<Receiver<RecordingLoaded>>)>,
}

pub type RecordingLoaded = Result<(crate::recording::Recording, usize), String>;

/// Points per channel a recording keeps for the plot.
pub const RECORDING_PLOT_POINTS: usize = 4000;

impl RecordingLoad {
    pub fn start(&mut self, path: PathBuf) {
        let (tx, rx) = channel();
        let shown = path.display().to_string();
        std::thread::spawn(move || {
            let r = crate::recording::Recording::read(&path)
                .map(|r| (r.for_display(RECORDING_PLOT_POINTS), r.time.len()));
            let _ = tx.send(r);
        });
        self.pending = Some((shown, std::sync::Mutex::new(rx)));
    }

    /// The file being read, while it is.
    pub fn busy(&self) -> Option<&str> {
        self.pending.as_ref().map(|p| p.0.as_str())
    }

    /// The result once the thread is done: (file, recording or message).
    pub fn poll(&mut self) -> Option<(String, RecordingLoaded)> {
        let (shown, rx) = self.pending.as_ref()?;
        let got = rx.lock().ok()?.try_recv();
        let r = match got {
            Ok(r) => r,
            Err(std::sync::mpsc::TryRecvError::Empty) => return None,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                Err(format!("{shown}: the reader stopped without an answer"))
            }
        };
        let shown = shown.clone();
        self.pending = None;
        Some((shown, r))
    }
}
