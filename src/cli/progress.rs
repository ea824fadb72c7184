//! Progress on stderr for work that takes a while: a spinner naming the phase and the time
//! so far, drawn on a terminal once the command has run for [`DELAY`], and cleared before
//! the command ends. `--progress` shows
//! it from the start, as plain lines (one per phase) where stderr is not a terminal, such
//! as a CI log; `--quiet` never shows it.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// How long a command runs before the spinner appears (unless forced).
pub(crate) const DELAY: Duration = Duration::from_secs(2);

/// When progress is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ProgressMode {
    /// On a terminal, after [`DELAY`].
    Auto,
    /// From the start: a spinner on a terminal, else plain lines.
    Always,
    /// Never.
    Never,
}

impl ProgressMode {
    /// The mode of the `--progress` and `--quiet` flags (clap makes them exclusive).
    pub(crate) fn from_flags(progress: bool, quiet: bool) -> ProgressMode {
        match (progress, quiet) {
            (true, _) => ProgressMode::Always,
            (_, true) => ProgressMode::Never,
            _ => ProgressMode::Auto,
        }
    }

    /// Whether a progress bar of the benchmark's kind (drawn by indicatif on a terminal)
    /// should run.
    pub(crate) fn wants_bar(self) -> bool {
        self != ProgressMode::Never
    }
}

/// Shows the phases of one command; cleared when dropped.
pub(crate) struct Progress {
    shown: Shown,
    start: Instant,
}

enum Shown {
    Off,
    Spinner(ProgressBar),
    Lines,
}

impl Progress {
    /// Starts showing progress as `mode` says.
    pub(crate) fn start(mode: ProgressMode) -> Progress {
        let terminal = std::io::stderr().is_terminal();
        let shown = match (mode, terminal) {
            (ProgressMode::Never, _) | (ProgressMode::Auto, false) => Shown::Off,
            (ProgressMode::Always, false) => Shown::Lines,
            (_, true) => {
                let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
                if let Ok(style) = ProgressStyle::with_template("{spinner} {msg} ({elapsed})") {
                    bar.set_style(style);
                }
                if mode == ProgressMode::Always {
                    bar.set_draw_target(ProgressDrawTarget::stderr());
                } else {
                    // Quick commands print nothing: the spinner appears after DELAY.
                    let later = bar.clone();
                    std::thread::spawn(move || {
                        std::thread::sleep(DELAY);
                        if !later.is_finished() {
                            later.set_draw_target(ProgressDrawTarget::stderr());
                        }
                    });
                }
                bar.enable_steady_tick(Duration::from_millis(120));
                Shown::Spinner(bar)
            }
        };
        Progress {
            shown,
            start: Instant::now(),
        }
    }

    /// The command now does `what`.
    pub(crate) fn phase(&self, what: impl Into<String>) {
        match &self.shown {
            Shown::Off => {}
            Shown::Spinner(bar) => bar.set_message(what.into()),
            Shown::Lines => eprintln!(
                "progress: {} (at {:.1} s)",
                what.into(),
                self.start.elapsed().as_secs_f64()
            ),
        }
    }

    /// Prints `line` on stderr without tearing the spinner.
    pub(crate) fn note(&self, line: &str) {
        match &self.shown {
            Shown::Spinner(bar) => bar.suspend(|| eprintln!("{line}")),
            _ => eprintln!("{line}"),
        }
    }
}

impl Progress {
    /// The command succeeded: the last line says so (where progress is plain lines).
    pub(crate) fn done(self) {
        if let Shown::Lines = self.shown {
            eprintln!(
                "progress: done (at {:.1} s)",
                self.start.elapsed().as_secs_f64()
            );
        }
    }
}

impl Drop for Progress {
    /// Clears the spinner, so that what follows (the result, or the error) stands alone.
    fn drop(&mut self) {
        if let Shown::Spinner(bar) = &self.shown {
            bar.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_pick_the_mode() {
        assert_eq!(ProgressMode::from_flags(false, false), ProgressMode::Auto);
        assert_eq!(ProgressMode::from_flags(true, false), ProgressMode::Always);
        assert_eq!(ProgressMode::from_flags(false, true), ProgressMode::Never);
        assert!(!ProgressMode::Never.wants_bar());
    }
}
