//! Command-line pieces shared by the examples that read one image.

use vgr_vision::Polarity;

/// `--dark-on-light` / `--bright-on-dark`; neither: chosen from the image
/// border.
#[derive(Debug, clap::Args)]
pub struct PolarityArgs {
    /// The part is darker than its background.
    #[arg(long, conflicts_with = "bright_on_dark")]
    dark_on_light: bool,
    /// The part is brighter than its background.
    #[arg(long)]
    bright_on_dark: bool,
}

impl PolarityArgs {
    /// The polarity asked for, `None` when neither flag was given.
    pub fn polarity(&self) -> Option<Polarity> {
        if self.dark_on_light {
            Some(Polarity::DarkOnBright)
        } else if self.bright_on_dark {
            Some(Polarity::BrightOnDark)
        } else {
            None
        }
    }
}
