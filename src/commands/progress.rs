//! A progress bar on stderr for long runs; hidden with `--quiet` or when
//! stderr is not a terminal.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

pub fn bar(total: u64, quiet: bool, what: &str) -> ProgressBar {
    styled(total, quiet, what, "{msg} [{bar:40}] {pos}/{len} ({eta})")
}

/// A bar for many short runs: done / total, the rate and the time left.
pub fn rate_bar(total: u64, quiet: bool, what: &str) -> ProgressBar {
    styled(
        total,
        quiet,
        what,
        "{msg} [{bar:40}] {pos}/{len} ({per_sec}, {eta} left)",
    )
}

fn styled(total: u64, quiet: bool, what: &str, template: &str) -> ProgressBar {
    let bar = ProgressBar::new(total);
    if quiet || !std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what.to_string());
    bar
}
