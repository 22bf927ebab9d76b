//! `dlkf settings`: print the commented default settings file or the paper's settings, or check a
//! settings file.

use anyhow::Context;
use dlkf_io::{default_settings_toml, settings_toml, FilterSettings};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `dlkf settings`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("action").required(true).args(["print_default", "print_paper", "check"])))]
pub struct Args {
    /// Print a settings file with every field, its meaning, unit and default (TOML, commented).
    #[arg(long)]
    pub print_default: bool,
    /// Print the paper's filter (`Settings::paper()`) as a plain settings file.
    #[arg(long)]
    pub print_paper: bool,
    /// Check a settings file: parse and validate it, and report the first problem.
    #[arg(long, value_name = "FILE")]
    pub check: Option<PathBuf>,
}

/// Runs `dlkf settings`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(path) = &args.check {
        FilterSettings::load(path)?;
        out!("{}: valid settings", path.display());
        return Ok(());
    }
    let text = if args.print_paper {
        settings_toml(&FilterSettings {
            settings: dlkf::Settings::paper(),
            ..FilterSettings::default()
        })
    } else {
        default_settings_toml()
    };
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context("writing standard output")
}
