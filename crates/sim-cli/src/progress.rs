//! Progress bars on stderr.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use clap::ValueEnum;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle, TermLike};

/// When the `sim` command draws progress bars (`--progress`).
///
/// ```
/// use clap::ValueEnum;
/// use sim_cli::ProgressMode;
///
/// assert_eq!(ProgressMode::from_str("always", false), Ok(ProgressMode::Always));
/// assert_eq!(ProgressMode::default(), ProgressMode::Auto);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ValueEnum)]
pub enum ProgressMode {
    /// On a terminal (stderr), once the work has taken more than a second.
    #[default]
    Auto,
    /// From the start: redrawn in place on a terminal, otherwise one plain
    /// line per second (for logs).
    Always,
    /// Never.
    Never,
}

/// A progress bar on stderr, drawn according to a [`ProgressMode`]. Safe to
/// advance from several threads.
pub(crate) struct Progress {
    bar: ProgressBar,
    start: Instant,
    /// `auto` on a terminal: not drawn yet, waiting for the first second.
    pending: AtomicBool,
}

impl Progress {
    /// A bar of `total` steps with an indicatif `template`.
    pub(crate) fn new(mode: ProgressMode, total: u64, template: &str) -> Self {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template(template)
                .expect("static template")
                .progress_chars("=> "),
        );
        let pending = match mode {
            ProgressMode::Never => false,
            ProgressMode::Auto => std::io::stderr().is_terminal(),
            ProgressMode::Always => {
                bar.set_draw_target(forced_target());
                false
            }
        };
        Self {
            bar,
            start: Instant::now(),
            pending: AtomicBool::new(pending),
        }
    }

    /// Shows a pending `auto` bar once the work has taken over a second.
    fn reveal(&self) {
        if self.pending.load(Ordering::Relaxed)
            && self.start.elapsed() > Duration::from_secs(1)
            && self.pending.swap(false, Ordering::Relaxed)
        {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }

    pub(crate) fn set_prefix(&self, prefix: &str) {
        self.bar.set_prefix(prefix.to_owned());
    }

    pub(crate) fn set_position(&self, pos: u64) {
        self.reveal();
        self.bar.set_position(pos);
    }

    pub(crate) fn inc(&self) {
        self.reveal();
        self.bar.inc(1);
    }

    pub(crate) fn finish(&self) {
        self.bar.finish_and_clear();
    }

    /// Runs `f` (which prints to stderr) with the bar cleared.
    pub(crate) fn suspend<R>(&self, f: impl FnOnce() -> R) -> R {
        self.bar.suspend(f)
    }
}

/// `--progress always`: the terminal when stderr is one, else plain lines.
fn forced_target() -> ProgressDrawTarget {
    let term = ProgressDrawTarget::stderr();
    if term.is_hidden() {
        ProgressDrawTarget::term_like_with_hz(Box::new(PlainLines::default()), 20)
    } else {
        term
    }
}

/// A [`TermLike`] for a stderr that is not a terminal: each drawn frame
/// becomes one line (no cursor movement), at most one a second, so that a
/// log shows the progress without escape codes.
#[derive(Debug, Default)]
struct PlainLines {
    state: Mutex<(String, Option<Instant>)>,
}

impl TermLike for PlainLines {
    fn width(&self) -> u16 {
        120
    }
    fn move_cursor_up(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_down(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_right(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_left(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn write_line(&self, s: &str) -> std::io::Result<()> {
        self.write_str(s)
    }
    fn write_str(&self, s: &str) -> std::io::Result<()> {
        let mut st = self
            .state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        st.0.push_str(s);
        Ok(())
    }
    fn clear_line(&self) -> std::io::Result<()> {
        Ok(())
    }
    fn flush(&self) -> std::io::Result<()> {
        let mut st = self
            .state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let frame = std::mem::take(&mut st.0);
        let line = frame.trim_matches(|c: char| c.is_whitespace());
        let due = st.1.is_none_or(|t| t.elapsed() >= Duration::from_secs(1));
        if !line.is_empty() && due {
            st.1 = Some(Instant::now());
            let mut err = std::io::stderr().lock();
            writeln!(err, "{line}")?;
            err.flush()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn progress_modes_choose_their_draw_target() {
        // Under the test harness stderr is captured or piped: not a terminal.
        let terminal = std::io::stderr().is_terminal();
        let never = Progress::new(ProgressMode::Never, 10, "{pos}");
        assert!(never.bar.is_hidden());
        assert!(!never.pending.load(Ordering::Relaxed));
        let always = Progress::new(ProgressMode::Always, 10, "{pos}");
        assert!(!always.bar.is_hidden(), "a forced bar must draw");
        let auto = Progress::new(ProgressMode::Auto, 10, "{pos}");
        assert!(auto.bar.is_hidden(), "auto starts hidden");
        assert_eq!(auto.pending.load(Ordering::Relaxed), terminal);
        auto.set_position(3);
        assert_eq!(auto.bar.position(), 3);
        always.finish();
    }
}
