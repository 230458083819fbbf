//! `eaplan fleet report`: one self-contained HTML file (library: `ea-report`, which Python's
//! `eaplan.fleet_report` calls too, so both write the same bytes).

use std::path::PathBuf;

use ea_report::FleetFile;

use crate::error::CliError;
use crate::output;

/// Arguments of `eaplan fleet report`.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// The fleet file (TOML; `eaplan fleet init` prints an example).
    #[arg(long, value_name = "FILE")]
    pub fleet: PathBuf,
    /// Plan B: a second fleet file shown side by side with plan A.
    #[arg(long, value_name = "FILE")]
    pub compare: Option<PathBuf>,
    /// The HTML file to write (replaced atomically: a failed run leaves no file).
    #[arg(long, value_name = "FILE.html")]
    pub out: PathBuf,
    #[command(flatten)]
    pub mc: crate::montecarlo::McArgs,
    #[command(flatten)]
    pub engine: crate::cmd::fleet::EngineArg,
}

/// Runs `eaplan fleet report`: the report is simulated and rendered in full before the file is
/// written; stdout gets the headline and the file's name.
pub fn run(a: &ReportArgs) -> Result<String, CliError> {
    let draws = a.mc.draws()?;
    let read = |path: &std::path::Path| -> Result<FleetFile, CliError> {
        let mut f = FleetFile::read(path)?;
        f.spec.engine = a.engine.engine();
        Ok(f)
    };
    let fa = read(&a.fleet)?;
    let fb = a.compare.as_deref().map(read).transpose()?;
    let report = match &draws {
        Some(d) => {
            crate::montecarlo::with_progress(d, |p| Ok(ea_report::run(fa, fb, Some(d), p)))??
        }
        None => ea_report::run(fa, fb, None, &ea_sweep::montecarlo::Silent)?,
    };
    report.warnings().into_iter().for_each(output::warn);
    let html = report.html();
    ea_report::write_report(&a.out, &html)?;
    Ok(format!(
        "{}\nReport written to {} ({} bytes).\n",
        report.headline(),
        a.out.display(),
        html.len()
    ))
}
