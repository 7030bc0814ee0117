//! One module per subcommand; shared argument handling here.

pub mod analyze;
pub mod bench;
pub mod budget;
pub mod canvas;
pub mod crosscheck;
pub mod demo;
pub mod plots;
pub mod population;
pub mod report;
pub mod run;
pub mod simulate;
pub mod sweep;
pub mod temperature;

use gyro::Config;

/// Errors of a command, shown to the user as one line.
pub type CmdResult = Result<(), Box<dyn std::error::Error>>;

/// `--set name=value`, repeatable; names are the FMU parameter names.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SetArgs {
    /// Set a parameter, e.g. `--set split_ppm=50` (FMU parameter names; repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
}

impl SetArgs {
    /// The default configuration with every assignment applied, validated.
    pub fn config(&self) -> Result<Config, gyro::GyroError> {
        let mut c = Config::default();
        for a in &self.set {
            c.apply_assignment(a)?;
        }
        c.validate()?;
        Ok(c)
    }
}
