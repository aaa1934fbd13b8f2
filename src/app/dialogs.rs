//! File dialogs on their own thread, so the frame never waits for one; the chosen path comes
//! back to `finish_dialogs`. The native dialog (rfd, through the XDG desktop portal on Linux)
//! is tried first, then zenity or kdialog where installed; where none answers, and whenever the
//! user prefers, the path is typed into a small window ([`Dialogs::typed`]).

use std::path::PathBuf;
use std::sync::mpsc::{channel, Receiver};
use std::time::{Duration, Instant};

/// What a file dialog came back with.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Answer {
    Chosen(PathBuf),
    /// The user closed the dialog without a file.
    Cancelled,
    /// No dialog could be shown (no desktop portal, zenity or kdialog).
    Unavailable,
}

/// A dialog that returns nothing faster than this never showed a window.
const NO_WINDOW: Duration = Duration::from_millis(700);

/// The path being typed in place of a dialog.
#[derive(Debug, Clone)]
pub struct Typed {
    pub purpose: Purpose,
    pub text: String,
    /// Why it is typed (no dialog service), shown above the field.
    pub why: Option<String>,
}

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
    pub fn title(self) -> &'static str {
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

    pub fn saves(self) -> bool {
        matches!(
            self,
            Purpose::SaveScenario | Purpose::ExportScreenshot | Purpose::ExportVtk
        )
    }
}

#[derive(bevy::prelude::Resource, Default)]
pub struct Dialogs {
    pending: Option<(Purpose, std::sync::Mutex<Receiver<Answer>>)>,
    /// The typed-path window, while it is open.
    pub typed: Option<Typed>,
    /// Type every path instead of opening a dialog (the panel's choice).
    pub prefer_typed: bool,
}

/// The native dialog, then zenity, then kdialog: the first that shows a window answers.
fn show_dialog(purpose: Purpose) -> Answer {
    let (name, ext) = purpose.filter();
    let start = Instant::now();
    let d = rfd::FileDialog::new()
        .set_title(purpose.title())
        .add_filter(name, ext);
    let path = if purpose.saves() {
        d.set_file_name(format!("swarf.{}", ext[0])).save_file()
    } else {
        d.pick_file()
    };
    if let Some(p) = path {
        return Answer::Chosen(p);
    }
    if start.elapsed() > NO_WINDOW {
        return Answer::Cancelled;
    }
    let patterns: Vec<String> = ext.iter().map(|e| format!("*.{e}")).collect();
    let zenity = {
        let mut a = vec![
            "--file-selection".to_string(),
            format!("--title={}", purpose.title()),
            format!("--file-filter={name} | {}", patterns.join(" ")),
        ];
        if purpose.saves() {
            a.extend(["--save".into(), "--confirm-overwrite".into()]);
            a.push(format!("--filename=swarf.{}", ext[0]));
        }
        a
    };
    let kdialog = vec![
        if purpose.saves() {
            "--getsavefilename"
        } else {
            "--getopenfilename"
        }
        .to_string(),
        if purpose.saves() {
            format!("swarf.{}", ext[0])
        } else {
            ".".into()
        },
        format!("{} ({name})", patterns.join(" ")),
    ];
    for (program, args) in [("zenity", zenity), ("kdialog", kdialog)] {
        let Ok(o) = std::process::Command::new(program).args(&args).output() else {
            continue;
        };
        let text = String::from_utf8_lossy(&o.stdout).trim().to_string();
        return if o.status.success() && !text.is_empty() {
            Answer::Chosen(PathBuf::from(text))
        } else {
            Answer::Cancelled
        };
    }
    Answer::Unavailable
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
        if self.prefer_typed {
            self.type_path(purpose, None);
            return;
        }
        let (tx, rx) = channel();
        std::thread::spawn(move || {
            let _ = tx.send(show_dialog(purpose));
        });
        self.pending = Some((purpose, std::sync::Mutex::new(rx)));
    }

    /// Type the path for `purpose` instead of choosing it in a dialog.
    pub fn type_path(&mut self, purpose: Purpose, why: Option<String>) {
        let text = self
            .typed
            .as_ref()
            .filter(|t| t.purpose == purpose)
            .map(|t| t.text.clone())
            .unwrap_or_default();
        self.typed = Some(Typed { purpose, text, why });
    }

    /// The dialog's answer once it is closed. A dialog that could not be shown opens the
    /// typed-path window instead and answers nothing yet; a cancel answers `None`.
    pub fn poll(&mut self) -> Option<(Purpose, Option<PathBuf>)> {
        let (purpose, rx) = self.pending.as_ref()?;
        let purpose = *purpose;
        let got = rx.lock().ok()?.try_recv();
        let answer = match got {
            Ok(a) => a,
            Err(std::sync::mpsc::TryRecvError::Empty) => return None,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => Answer::Unavailable,
        };
        self.pending = None;
        self.answer(purpose, answer)
    }

    fn answer(&mut self, purpose: Purpose, a: Answer) -> Option<(Purpose, Option<PathBuf>)> {
        match a {
            Answer::Chosen(p) => Some((purpose, Some(p))),
            Answer::Cancelled => Some((purpose, None)),
            Answer::Unavailable => {
                self.type_path(
                    purpose,
                    Some(
                        "No file dialog could be shown (no XDG desktop portal, zenity or kdialog on this desktop): type the path."
                            .into(),
                    ),
                );
                None
            }
        }
    }

    /// The typed path, when the user confirms it (relative paths are taken from the working
    /// directory); an empty field answers nothing.
    pub fn submit_typed(&mut self) -> Option<(Purpose, PathBuf)> {
        let t = self.typed.as_ref()?;
        let text = t.text.trim();
        if text.is_empty() {
            return None;
        }
        let p = expand_home(text);
        let purpose = t.purpose;
        self.typed = None;
        Some((purpose, p))
    }
}

/// `~/x` as the home directory's `x`.
fn expand_home(text: &str) -> PathBuf {
    match (text.strip_prefix("~/"), std::env::var_os("HOME")) {
        (Some(rest), Some(home)) => PathBuf::from(home).join(rest),
        _ => PathBuf::from(text),
    }
}

/// The typed-path window: the purpose, why it is open, a path field, Open/Save and Cancel.
/// Returns the confirmed path.
pub fn typed_path_window(
    ctx: &bevy_egui::egui::Context,
    d: &mut Dialogs,
) -> Option<(Purpose, PathBuf)> {
    use bevy_egui::egui;
    let t = d.typed.as_mut()?;
    let (mut ok, mut cancel) = (false, false);
    let (name, ext) = t.purpose.filter();
    egui::Window::new(t.purpose.title())
        .id(egui::Id::new("swarf-typed-path"))
        .collapsible(false)
        .resizable(false)
        .show(ctx, |ui| {
            if let Some(why) = &t.why {
                ui.colored_label(egui::Color32::from_rgb(240, 190, 90), why);
            }
            ui.label(format!(
                "Path of the {name} ({}):",
                ext.iter()
                    .map(|e| format!(".{e}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            let r = ui.add(
                egui::TextEdit::singleline(&mut t.text)
                    .desired_width(360.0)
                    .hint_text(format!("e.g. out/swarf.{}", ext[0])),
            );
            if r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
                ok = true;
            }
            ui.horizontal(|ui| {
                let verb = if t.purpose.saves() { "Save" } else { "Open" };
                ok |= ui.button(verb).clicked();
                cancel = ui.button("Cancel").clicked();
            });
        });
    if cancel {
        d.typed = None;
        return None;
    }
    if ok {
        d.submit_typed()
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_dialog_service_opens_the_typed_path_and_it_answers() {
        let mut d = Dialogs::default();
        // A chosen file answers at once; a cancel answers nothing chosen.
        let p = PathBuf::from("a.toml");
        assert_eq!(
            d.answer(Purpose::OpenScenario, Answer::Chosen(p.clone())),
            Some((Purpose::OpenScenario, Some(p)))
        );
        assert_eq!(
            d.answer(Purpose::OpenScenario, Answer::Cancelled),
            Some((Purpose::OpenScenario, None))
        );
        assert!(d.typed.is_none(), "a cancel is not a failure");
        // No service: no answer yet, the typed-path window opens and says why.
        assert_eq!(d.answer(Purpose::ExportVtk, Answer::Unavailable), None);
        let t = d.typed.as_ref().expect("the typed-path window is open");
        assert_eq!(t.purpose, Purpose::ExportVtk);
        assert!(t.why.as_deref().unwrap().contains("type the path"));
        // An empty field answers nothing and keeps the window; a path answers and closes it.
        assert_eq!(d.submit_typed(), None);
        d.typed.as_mut().unwrap().text = "  out/frame.vtu ".into();
        assert_eq!(
            d.submit_typed(),
            Some((Purpose::ExportVtk, PathBuf::from("out/frame.vtu")))
        );
        assert!(d.typed.is_none());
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
