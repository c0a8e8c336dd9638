//! The progress bar of runs and sweeps: indicatif's, drawn only on a terminal, with the cargo
//! feature `progress`; without it a bar that draws nothing, so the library carries no terminal
//! code unless asked.

/// A bar over `total` units (steps of a run, runs of a sweep).
pub(crate) struct Progress {
    #[cfg(feature = "progress")]
    bar: indicatif::ProgressBar,
}

impl Progress {
    /// A bar with `template` (indicatif's syntax) when `on`, a hidden one otherwise.
    #[cfg_attr(not(feature = "progress"), allow(unused_variables))]
    pub(crate) fn new(on: bool, total: u64, template: &str) -> Self {
        #[cfg(feature = "progress")]
        {
            let bar = if on {
                let b = indicatif::ProgressBar::new(total);
                b.set_style(
                    indicatif::ProgressStyle::with_template(template)
                        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
                b
            } else {
                indicatif::ProgressBar::hidden()
            };
            Self { bar }
        }
        #[cfg(not(feature = "progress"))]
        Self {}
    }

    /// Moves the bar to `position`.
    #[cfg_attr(not(feature = "progress"), allow(unused_variables))]
    pub(crate) fn set_position(&self, position: u64) {
        #[cfg(feature = "progress")]
        self.bar.set_position(position);
    }

    /// Advances the bar by `n`.
    #[cfg_attr(not(feature = "progress"), allow(unused_variables))]
    pub(crate) fn inc(&self, n: u64) {
        #[cfg(feature = "progress")]
        self.bar.inc(n);
    }

    /// Removes the bar from the terminal.
    pub(crate) fn finish_and_clear(&self) {
        #[cfg(feature = "progress")]
        self.bar.finish_and_clear();
    }
}
