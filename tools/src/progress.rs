//! A progress bar on standard error fed by the engine's event channel; it appears only when the work
//! lasts more than a second, and never when standard error is not a terminal or `--quiet` is given.

use crossbeam::channel::Receiver;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rectmesh_systems::EngineEvent;
use std::io::IsTerminal;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Drains engine events on a thread of its own until the sender side hangs up.
pub fn spawn(events: Receiver<EngineEvent>, quiet: bool) -> JoinHandle<()> {
    let visible = !quiet && std::io::stderr().is_terminal();
    std::thread::spawn(move || {
        let mut bar: Option<ProgressBar> = None;
        let mut phase_start = Instant::now();
        let mut total = 0usize;
        let mut phase_name = "";
        for event in events {
            match event {
                EngineEvent::PhaseStarted { phase, total: t } => {
                    phase_start = Instant::now();
                    total = t;
                    phase_name = phase.name();
                }
                EngineEvent::Progress { done, .. } => {
                    if visible && bar.is_none() && phase_start.elapsed() > Duration::from_secs(1) {
                        // A phase of unknown length (the decomposition) counts operators.
                        let (len, template) = if total > 0 {
                            (
                                Some(total as u64),
                                "{prefix:>13} [{bar:40}] {pos}/{len} facets, {eta} left",
                            )
                        } else {
                            (None, "{prefix:>13} {spinner} {pos} operators applied")
                        };
                        let b = ProgressBar::with_draw_target(len, ProgressDrawTarget::stderr());
                        b.set_style(
                            ProgressStyle::with_template(template)
                                .unwrap_or_else(|_| ProgressStyle::default_bar())
                                .progress_chars("=> "),
                        );
                        b.set_prefix(phase_name);
                        bar = Some(b);
                    }
                    if let Some(b) = &bar {
                        b.set_position(done as u64);
                    }
                }
                EngineEvent::PhaseFinished { .. } => {
                    if let Some(b) = bar.take() {
                        b.finish_and_clear();
                    }
                }
                // Operator counts and result notices add nothing to the bar.
                _ => {}
            }
        }
    })
}

/// A spinner on standard error for a step of unknown length (writing the EXR maps and the
/// pictures); none when standard error is not a terminal or `--quiet` is given. Finish it with
/// [`done`].
pub fn spinner(message: &'static str, quiet: bool) -> Option<ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.set_message(message);
    bar.enable_steady_tick(Duration::from_millis(120));
    Some(bar)
}

/// Clears a spinner made by [`spinner`].
pub fn done(bar: Option<ProgressBar>) {
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
}
