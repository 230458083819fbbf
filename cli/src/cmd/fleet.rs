//! `eaplan fleet init|simulate|optimize`: packs, replacements, spares and cost per km of a whole
//! fleet over years (library: `ea-fleet`).

use std::path::{Path, PathBuf};

use ea_fleet::document;
use ea_fleet::report::FleetReport;
use ea_fleet::{FleetSpec, OptimizeOptions};
use serde_json::Value;

use crate::error::CliError;
use crate::figures;
use crate::output::{self, Format, human_number};
use crate::units;

/// Arguments of `eaplan fleet`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub command: FleetCommand,
}

/// `--exact`, on every `fleet` subcommand that flies a fleet.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct EngineArg {
    /// Fly every flight of every pack (the exact engine: each pack bit for bit the single-pack
    /// lifetime step) instead of the default, which jumps the stretches of days in which no pack
    /// can stop (a bound on the capacity keeps every stop flown flight by flight): every pack
    /// ends for the same reason and each retired pack's life is within ±1 flight of the exact
    /// engine's (tested on the golden, random and example fleets; `ea_fleet::Engine`). JSON
    /// `inputs.engine` says which answered.
    #[arg(long)]
    pub exact: bool,
}

impl EngineArg {
    /// The engine asked for.
    pub fn engine(self) -> ea_fleet::Engine {
        ea_fleet::Engine::exact_if(self.exact)
    }
}

/// The fleet subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum FleetCommand {
    /// Print a commented example fleet file that `fleet simulate --fleet` accepts.
    Init,
    /// Simulate the fleet day by day: packs bought and when, flights lost to stock-outs, cost
    /// per km.
    Simulate(SimulateArgs),
    /// The cruise speed per route (fixed legs, and the cruise segments with a distance of
    /// segment routes) and the battery per group with the lowest fleet cost per km.
    Optimize(OptimizeArgs),
    /// Two plans side by side: headline figures and years, with the difference B − A.
    Compare(CompareArgs),
    /// A fleet that learns: capacity checks per tail (CSV) → each tail's pack in service (its
    /// first, or a replacement `<tail>#<n>`) fade factor posterior → a replan (order calendar, spares) and each tail's retirement band.
    Update(UpdateArgs),
    /// One self-contained HTML report (answer, SOH, purchase calendar, costs, inputs; with
    /// --compare plan B beside it) that opens from disk and prints on A4.
    Report(crate::cmd::fleet_report::ReportArgs),
}

/// Arguments of `eaplan fleet compare`.
#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// The two fleet files: `--fleet a.toml --fleet b.toml` (plan A, then plan B); or one, with
    /// `--set`, which then makes plan B.
    #[arg(long, value_name = "FILE", num_args = 1, required = true)]
    pub fleet: Vec<PathBuf>,
    /// With one `--fleet`: plan B is plan A with this key set, `KEY=VALUE` (a dotted key path
    /// of the fleet file, `[i]` for an entry of a list, e.g. `spares.policy=forecast`,
    /// `cost.lost_flight_usd=5000`, `group[0].battery=lfp-158`; the value in TOML, a bare word
    /// taken as a string); repeatable.
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output format: a table for people, csv (the headline) or json for programs.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    #[command(flatten)]
    pub engine: EngineArg,
}

/// Which table `fleet simulate` prints (table and csv formats).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TableArg {
    /// One row per pack.
    Packs,
    /// One row per year: flights, orders, deliveries, installs (`replacements`),
    /// retirements, capex, opex, lost flights and their cost, discounted cost.
    Years,
    /// One row per tail.
    Tails,
    /// One row per group: its flights, packs and cost per km, flight and flight-hour.
    Groups,
    /// One row per route: its flights and cost per km, flight and flight-hour (the split rule
    /// of `ea_fleet::report::RouteRow`).
    Routes,
    /// One row per group and route: flight, charge (CC, CV) and ground time, flights per day
    /// and the day they fill (`ea_fleet::turnaround`; empty when the file states no charge,
    /// `ground_min` or operating day).
    Turnaround,
    /// One row per `[[base]]`: chargers, power limit, charger-hours had and asked for a day,
    /// the waits for a free charger and the flights its queue loses (`ea_fleet::chargers`;
    /// empty without `[[base]]`).
    Bases,
}

/// Arguments of `eaplan fleet simulate`.
#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// The fleet file (TOML; `eaplan fleet init` prints an example).
    #[arg(long, value_name = "FILE")]
    pub fleet: PathBuf,
    /// Output format: a table for people, csv or json for programs.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// The table printed by the table and csv formats.
    #[arg(long, value_enum, default_value_t = TableArg::Years)]
    pub table: TableArg,
    /// Also write fleet SOH over time, replacements per quarter and the shelf as an SVG file.
    #[arg(long, value_name = "FILE.svg", value_parser = crate::figures::svg_path)]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub mc: crate::montecarlo::McArgs,
    #[command(flatten)]
    pub engine: EngineArg,
}

/// Which table `fleet update` prints (table and csv formats).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum UpdateTable {
    /// One row per tail: its checks, its learned pack's (first or latest checked) factor band and retirement band.
    Retirement,
    /// One row per year of the replan: orders, deliveries, installs, retirements, money.
    Years,
    /// The rotations the rule proposes: pairs of first packs to swap between a higher- and a
    /// lower-stress group of one pack type, with the saving (empty: the note on stderr says why).
    Rotations,
}

/// Arguments of `eaplan fleet update`.
#[derive(clap::Args, Debug)]
pub struct UpdateArgs {
    /// The fleet file (TOML).
    #[arg(long, value_name = "FILE")]
    pub fleet: PathBuf,
    /// The capacity checks (CSV): `tail` (or `pack` as `<tail>#<n>`, the tail's n-th pack in the plan of `fleet simulate`), `capacity_ah` (or `soh`),
    /// `flights` (flights the pack had flown) and/or `date` (YYYY-MM-DD, needs `[fleet]
    /// start_date`), optional `dcir_mohm` (carried, not used).
    #[arg(long, value_name = "FILE")]
    pub checks: PathBuf,
    /// Today, a fleet day (1 = the fleet's first day): no check may hold more flights than
    /// its tail could have flown by then. Default: the day of the latest check.
    #[arg(long, value_name = "DAY")]
    pub today_day: Option<u32>,
    /// Today as a date YYYY-MM-DD (needs `[fleet] start_date`), instead of --today-day.
    #[arg(long, value_name = "YYYY-MM-DD")]
    pub today: Option<String>,
    /// Noise of a capacity check, SOH (fraction of the rated capacity), in (0, 0.2].
    #[arg(long, value_name = "SOH", default_value_t = ea_fleet::update::DEFAULT_NOISE_SOH)]
    pub noise_soh: f64,
    /// Output format: a table for people, csv or json for programs.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// The table printed by the table and csv formats.
    #[arg(long, value_enum, default_value_t = UpdateTable::Retirement)]
    pub table: UpdateTable,
    #[command(flatten)]
    pub mc: crate::montecarlo::McArgs,
    #[command(flatten)]
    pub engine: EngineArg,
}

/// Arguments of `eaplan fleet optimize`.
#[derive(clap::Args, Debug)]
pub struct OptimizeArgs {
    /// The fleet file (TOML).
    #[arg(long, value_name = "FILE")]
    pub fleet: PathBuf,
    /// Speeds tried per route, MIN..MAX[:STEP] in km/h.
    #[arg(long, allow_hyphen_values = true, value_parser = units::speed_range, value_name = "RANGE", default_value = "60..200:1")]
    pub speed: (f64, f64, f64),
    /// Candidate batteries for every group: `all` (every `[[battery_type]]`, or every
    /// `[[fade]]` when the file has no types), or names separated by commas.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "all",
        value_name = "NAMES"
    )]
    pub batteries: Vec<String>,
    /// With `[spares]`: the procurement policies searched, names separated by commas
    /// (`on-retirement,forecast`); beside the speed and battery search, or with `--spares-for`
    /// / `--service` the smallest spares of each (the answer names the chosen one). Default:
    /// the file's.
    #[arg(long, value_delimiter = ',', value_name = "POLICIES")]
    pub policy: Vec<String>,
    /// With `[spares]`: the initial spares per pack type searched beside the speeds and
    /// batteries, MIN..MAX[:STEP] packs (e.g. `0..12:2`; step default 1). Default: the file's.
    #[arg(long, value_name = "RANGE", value_parser = spares_range, conflicts_with_all = ["spares_for", "service"])]
    pub spares: Option<(u32, u32, u32)>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// Instead of the speed and battery search: the smallest `[spares] initial` with
    /// P(no flight lost) at least this probability over the Monte Carlo draws (`--draws`,
    /// default 1000), e.g. `0.99`.
    #[arg(long, value_name = "P", allow_hyphen_values = true, value_parser = probability)]
    pub spares_for: Option<f64>,
    /// Instead of the speed and battery search: the smallest `[spares] initial` whose fleet
    /// flies at least this fraction of its scheduled flights (e.g. `0.995`) on at least
    /// `--confidence` of the Monte Carlo draws.
    #[arg(long, value_name = "FRACTION", allow_hyphen_values = true, value_parser = probability, conflicts_with = "spares_for")]
    pub service: Option<f64>,
    /// With `--service`: the fraction of draws that must reach it, in (0, 1] (default 0.9).
    #[arg(long, value_name = "P", allow_hyphen_values = true, value_parser = probability, requires = "service")]
    pub confidence: Option<f64>,
    /// Instead of the speed and battery search: per route with a charge, the fleet at each
    /// CC charge rate MIN..MAX[:STEP] in C (e.g. `0.5..3:0.25`; step default 0.25): turnaround,
    /// flights per day, pack life, packs per year, cost per km split, and the best rate per
    /// route (`ea_fleet::charge_rates`). With `--draws`, P(no flight lost) per row.
    #[arg(long, value_name = "RANGE", allow_hyphen_values = true, value_parser = charge_rate_range, conflicts_with_all = ["spares_for", "service", "spares", "policy"])]
    pub charge_rate: Option<(f64, f64, f64)>,
    /// With `--charge-rate`: the CV voltages per cell searched too, MIN..MAX[:STEP] in V (e.g.
    /// `4.0..4.2:0.05`; step default 0.05), within the `[pack]`'s cutoff and full_voltage_v.
    #[arg(long, value_name = "RANGE", allow_hyphen_values = true, value_parser = cv_range, requires = "charge_rate")]
    pub cv: Option<(f64, f64, f64)>,
    #[command(flatten)]
    pub mc: crate::montecarlo::McArgs,
    #[command(flatten)]
    pub engine: EngineArg,
}

/// `--charge-rate MIN..MAX[:STEP]` in C (a `C` after each number allowed); its range is the
/// library's to check.
fn charge_rate_range(s: &str) -> Result<(f64, f64, f64), String> {
    charge_range("charge_rate", s, "C", 0.25)
}

/// `--cv MIN..MAX[:STEP]` in V (a `V` after each number allowed); its range is the library's
/// to check (it depends on the cell).
fn cv_range(s: &str) -> Result<(f64, f64, f64), String> {
    charge_range("cv", s, "V", 0.05)
}

/// The library's range syntax ([`ea_fleet::charge_rates::parse_range`]), its words without the
/// field (clap names the flag).
fn charge_range(field: &str, s: &str, unit: &str, step: f64) -> Result<(f64, f64, f64), String> {
    ea_fleet::charge_rates::parse_range(field, s, unit, step).map_err(|e| match e {
        ea_fleet::Error::Invalid { message, .. } => message,
        e => e.to_string(),
    })
}

/// `--spares-for`: a number (its range, (0, 1], is the library's to check: a negative value
/// gets that message too, not clap's "unexpected argument").
fn probability(s: &str) -> Result<f64, String> {
    s.trim().parse().map_err(|_| {
        format!(
            "expected a probability in (0, 1], e.g. 0.99{}",
            if s.trim_end().ends_with('%') {
                " (a fraction, not a percentage)"
            } else {
                ""
            }
        )
    })
}

/// `--spares MIN..MAX[:STEP]`: whole packs (the range's checks are the library's).
fn spares_range(s: &str) -> Result<(u32, u32, u32), String> {
    let bad = || {
        format!(
            "{}: expected MIN..MAX[:STEP] in whole packs, e.g. 0..12:2",
            ea_io::clip(s)
        )
    };
    let (a, rest) = s.split_once("..").ok_or_else(bad)?;
    let (b, step) = rest.split_once(':').unwrap_or((rest, "1"));
    let n = |x: &str| x.trim().parse::<u32>().map_err(|_| bad());
    Ok((n(a)?, n(b)?, n(step)?))
}

/// `--policy a,b`: the library's policies (an unknown name is its error).
fn policies(names: &[String]) -> Result<Vec<ea_fleet::Policy>, CliError> {
    Ok(names
        .iter()
        .map(|n| ea_fleet::Policy::from_name(n))
        .collect::<Result<_, _>>()?)
}

/// The fleet file at `path`, to be flown by `engine`.
fn load(path: &Path, engine: EngineArg) -> Result<FleetSpec, CliError> {
    let mut spec = FleetSpec::from_file(path)?;
    spec.engine = engine.engine();
    Ok(spec)
}

/// Runs `eaplan fleet …`.
pub fn run(a: &Args) -> Result<String, CliError> {
    match &a.command {
        FleetCommand::Init => Ok(ea_fleet::EXAMPLE_TOML.to_string()),
        FleetCommand::Simulate(s) => simulate(s),
        FleetCommand::Optimize(o) => optimize(o),
        FleetCommand::Compare(c) => compare(c),
        FleetCommand::Report(r) => crate::cmd::fleet_report::run(r),
        FleetCommand::Update(u) => update(u),
    }
}

/// `eaplan fleet update --fleet F --checks C`.
fn update(a: &UpdateArgs) -> Result<String, CliError> {
    let draws = a.mc.draws()?;
    if draws.is_some() && a.table != UpdateTable::Retirement {
        return Err(CliError::usage(
            "--draws bands the summary and the years: drop --table",
        ));
    }
    let spec = load(&a.fleet, a.engine)?;
    let checks = ea_io::load_fleet_checks_file(&a.checks).map_err(ea_fleet::Error::from)?;
    let opts = ea_fleet::update::UpdateOptions {
        noise_soh: a.noise_soh,
        today_day: a.today_day,
        today_date: a.today.clone(),
    };
    let u = ea_fleet::update::update(&spec, &checks, &opts)?;
    u.warnings.iter().cloned().for_each(output::warn);
    u.report.warnings.iter().cloned().for_each(output::warn);
    let rotation_text = || -> Result<String, CliError> {
        let mut s = format!(
            "\nRotations (rule: README \"A fleet that learns\"): {}\n",
            u.rotations_note
        );
        if !u.rotations.is_empty() {
            s.push_str(&output::table(&cells(&u.rotations, "rotations")?)?);
        }
        Ok(s)
    };
    if let Some(d) = draws {
        let stats = crate::montecarlo::with_progress(&d, |p| {
            Ok(ea_fleet::montecarlo::simulate_draws_learned(
                &spec, &d, p, &u,
            ))
        })??;
        let banded = fleet_banded(&spec, &u.report, &stats, d, "fleet update")?;
        return match a.format {
            Format::Json => {
                let mut v: Value = serde_json::from_str(&banded.render(Format::Json)?)
                    .map_err(|e| CliError::internal(e.to_string()))?;
                if let Value::Object(m) = &mut v {
                    for (k, x) in document::update_sections(&u, a.noise_soh)? {
                        m.insert(k.into(), x);
                    }
                }
                let v = output::to_value_allowing(&v, "output", &document::NONE_ALLOWED)?;
                let mut s = serde_json::to_string_pretty(&v)
                    .map_err(|e| CliError::internal(e.to_string()))?;
                s.push('\n');
                Ok(s)
            }
            Format::Csv => banded.render(Format::Csv),
            Format::Table => {
                let mut s = banded.render(Format::Table)?;
                s.push_str("\nEach tail's learned pack (its first, or its latest checked; its checks' posterior)\n");
                s.push_str(&output::table(&cells(&u.tails, "retirement")?)?);
                s.push_str(&rotation_text()?);
                Ok(s)
            }
        };
    }
    let rows = || match a.table {
        UpdateTable::Retirement => cells(&u.tails, "retirement"),
        UpdateTable::Years => cells(&u.report.per_year, "per_year"),
        UpdateTable::Rotations => cells(&u.rotations, "rotations"),
    };
    if a.table == UpdateTable::Rotations && a.format == Format::Csv && u.rotations.is_empty() {
        output::warn(u.rotations_note.clone());
    }
    match a.format {
        Format::Json => output::document(document::update(&spec, &u, a.noise_soh)?),
        Format::Csv => output::csv(&rows()?),
        Format::Table => {
            let learned = u.tails.iter().filter(|t| t.checks > 0).count();
            let date = u
                .today_date
                .as_ref()
                .map_or(String::new(), |d| format!(", {d}"));
            let mut s = format!(
                "{} checks of {learned} tail(s) learned (today: fleet day {}{date}); the replan:\n",
                u.checks, u.today_day
            );
            s.push_str(&document::simulate_words(&spec, &u.report));
            s.push('\n');
            s.push_str(&output::table(&rows()?)?);
            if a.table == UpdateTable::Retirement {
                s.push_str(
                    "(retire_day empty: in service at the end of the horizon; the factor's P90 \
                     gives the retirement's P10)\n",
                );
                s.push_str(&rotation_text()?);
            } else if a.table == UpdateTable::Rotations && u.rotations.is_empty() {
                s.push_str(&u.rotations_note);
                s.push('\n');
            }
            Ok(s)
        }
    }
}

/// `eaplan fleet compare --fleet a.toml --fleet b.toml`.
fn compare(a: &CompareArgs) -> Result<String, CliError> {
    let (pa, sa, sb, b_name) = match (a.fleet.as_slice(), a.set.is_empty()) {
        ([pa, pb], true) => (
            pa,
            load(pa, a.engine)?,
            load(pb, a.engine)?,
            pb.display().to_string(),
        ),
        ([pa], false) => {
            let sa = load(pa, a.engine)?;
            let name = format!("{} with --set {}", pa.display(), a.set.join(" --set "));
            let sb = ea_fleet::compare::with_sets(&sa, &a.set, &name)?;
            (pa, sa, sb, name)
        }
        _ => {
            return Err(CliError::usage(format!(
                "--fleet: fleet compare takes exactly two fleet files (plan A, then plan B), or \
                 one with --set KEY=VALUE making plan B; got {} file(s) and {} --set",
                a.fleet.len(),
                a.set.len()
            )));
        }
    };
    let c = ea_fleet::compare::compare(&sa, &sb)?;
    c.warnings.iter().cloned().for_each(output::warn);
    let table = |rows: Value| blank_nulls(rows);
    match a.format {
        Format::Json => output::document(document::compare(&sa, &sb, &c)?),
        Format::Csv => output::csv(&table(document::value(&c.headline, "headline")?)),
        Format::Table => {
            let mut s = document::compare_words(&c, &pa.display().to_string(), &b_name);
            s.push('\n');
            s.push_str(&output::table(&table(document::value(
                &c.headline,
                "headline",
            )?))?);
            s.push('\n');
            s.push_str(&output::table(&table(document::value(
                &c.per_year,
                "per_year",
            )?))?);
            Ok(s)
        }
    }
}

/// `rows` with every `null` an empty cell (table and CSV).
fn blank_nulls(rows: Value) -> Vec<Value> {
    let Value::Array(rows) = rows else {
        return Vec::new();
    };
    rows.into_iter()
        .map(|mut r| {
            if let Value::Object(o) = &mut r {
                for v in o.values_mut() {
                    if v.is_null() {
                        *v = Value::from("");
                    }
                }
            }
            r
        })
        .collect()
}

/// Rows for the table and CSV formats: the cells that are none
/// ([`document::NONE_ALLOWED`]) empty; any other `null` (a NaN) is an internal error.
fn cells<T: serde::Serialize>(rows: &[T], what: &str) -> Result<Vec<Value>, CliError> {
    Ok(blank_nulls(output::to_value_allowing(
        &rows,
        what,
        &document::NONE_ALLOWED,
    )?))
}

fn simulate(a: &SimulateArgs) -> Result<String, CliError> {
    let draws = a.mc.draws()?;
    if draws.is_some() && (a.plot.is_some() || a.table != TableArg::Years) {
        return Err(CliError::usage(
            "--draws bands the summary and the years: drop --plot and --table",
        ));
    }
    let spec = load(&a.fleet, a.engine)?;
    let days = crate::montecarlo::Bar::new(
        u64::from(spec.days()),
        "{bar:40} day {pos}/{len} of the fleet, {elapsed} elapsed, about {eta} left",
    );
    let r = ea_fleet::simulate_with_progress(&spec, &days)?;
    drop(days);
    r.warnings.iter().cloned().for_each(output::warn);
    if let Some(d) = draws {
        // The library's error as it is (its class gives the exit code): the progress bar only
        // carries it out.
        let stats = crate::montecarlo::with_progress(&d, |p| {
            Ok(ea_fleet::montecarlo::simulate_draws(&spec, &d, p))
        })??;
        return fleet_banded(&spec, &r, &stats, d, "fleet simulate")?.render(a.format);
    }
    // Rendered now, written only once the output has rendered (audit F9).
    let plot = match &a.plot {
        Some(path) => Some((
            figures::render(&figures::fleet(
                &r,
                &ea_fleet::timeline::timeline(&spec, &r)?,
            ))?,
            path.as_path(),
        )),
        None => None,
    };
    let rows = || -> Result<Vec<Value>, CliError> {
        match a.table {
            TableArg::Years => cells(&r.per_year, "per_year"),
            TableArg::Tails => cells(&r.tails, "tails"),
            TableArg::Packs => cells(&r.packs, "packs"),
            TableArg::Groups => cells(&r.groups, "groups"),
            TableArg::Routes => cells(&r.routes, "routes"),
            TableArg::Turnaround => cells(&r.turnaround, "turnaround"),
            TableArg::Bases => cells(&r.bases, "bases"),
        }
    };
    let out = match a.format {
        Format::Json => output::document(document::simulate(&spec, &r)?),
        Format::Csv => output::csv(&rows()?),
        Format::Table => {
            let mut s = document::simulate_words(&spec, &r);
            s.push('\n');
            s.push_str(&output::table(&rows()?)?);
            match a.table {
                TableArg::Packs => s.push_str("(retired_day empty: still in service at the end)\n"),
                TableArg::Routes => s.push_str(
                    "(a group's pack, swap and lost-flight money less its residual value goes to \
                     its routes by their share of its charge throughput)\n",
                ),
                _ => {}
            }
            Ok(s)
        }
    };
    figures::finish(out, plot)
}

/// The banded output of `fleet simulate --draws` (and `fleet update --draws`): the library's
/// rows and words ([`document::banded_rows`]), rendered as every banded answer.
fn fleet_banded<'a>(
    spec: &FleetSpec,
    nominal: &FleetReport,
    stats: &'a ea_sweep::montecarlo::McStats,
    d: ea_sweep::montecarlo::Draws,
    command: &'a str,
) -> Result<crate::montecarlo::Banded<'a>, CliError> {
    let rows = document::banded_rows(nominal);
    Ok(crate::montecarlo::Banded {
        command,
        inputs: document::banded_inputs(spec)?,
        row_names: crate::montecarlo::names_by(&rows, "row"),
        rows,
        compact_table: false,
        stats,
        draws: d,
        answer: document::banded_words(nominal, stats),
    })
}

/// `fleet optimize --spares-for P` (or `--service F`).
fn spares_for(a: &OptimizeArgs, spec: &FleetSpec, target: f64) -> Result<String, CliError> {
    let d = a.mc.draws()?.unwrap_or(ea_sweep::montecarlo::Draws::new(
        1000,
        a.mc.seed.unwrap_or(0),
    ));
    // The draws keep no warnings: the nominal fleet, flown once beside them, says where the
    // batteries fly outside their blocks' envelopes.
    if spec.fade.iter().any(|f| f.envelope.is_some()) {
        let nominal = ea_fleet::simulate(spec)?;
        nominal.warnings.into_iter().for_each(output::warn);
    }
    let service = a.service.map(|s| (s, a.confidence.unwrap_or(0.9)));
    let asked = document::SparesAsked {
        target,
        service,
        draws: d,
    };
    if !a.policy.is_empty() {
        return spares_by_policy(a, spec, &asked);
    }
    let ans = crate::montecarlo::with_progress(&d, |p| {
        Ok(match service {
            Some((s, c)) => ea_fleet::montecarlo::spares_for_service(spec, s, c, &d, p),
            None => ea_fleet::montecarlo::spares_for(spec, target, &d, p),
        })
    })??;
    match a.format {
        Format::Json => output::document(document::spares(spec, &asked, &ans)?),
        Format::Csv => output::csv(&[&ans]),
        Format::Table => Ok(document::spares_words(&asked, &ans)),
    }
}

/// `fleet optimize --spares-for P | --service F --policy a,b`: the smallest spares of each
/// policy and the one chosen.
fn spares_by_policy(
    a: &OptimizeArgs,
    spec: &FleetSpec,
    asked: &document::SparesAsked,
) -> Result<String, CliError> {
    let pols = policies(&a.policy)?;
    let (t, svc) = match asked.service {
        Some((s, c)) => (c, Some(s)),
        None => (asked.target, None),
    };
    let d = asked.draws;
    let ans = crate::montecarlo::with_progress(&d, |p| {
        Ok(ea_fleet::montecarlo::spares_by_policy(
            spec, &pols, t, svc, &d, p,
        ))
    })??;
    ans.warnings.iter().cloned().for_each(output::warn);
    match a.format {
        Format::Json => output::document(document::spares_by_policy(spec, asked, &a.policy, &ans)?),
        Format::Csv => output::csv(&ans.policies),
        Format::Table => {
            let mut s = document::spares_by_policy_words(asked, &ans);
            s.push('\n');
            s.push_str(&output::table(&ans.policies)?);
            Ok(s)
        }
    }
}

fn optimize(a: &OptimizeArgs) -> Result<String, CliError> {
    let spec = load(&a.fleet, a.engine)?;
    if let Some(target) = a.spares_for.or(a.service) {
        return spares_for(a, &spec, target);
    }
    if let Some(rates) = a.charge_rate {
        return charge_rates(a, &spec, rates);
    }
    if a.mc.draws.is_some() {
        return Err(CliError::usage(
            "--draws applies to fleet optimize only with --spares-for, --service or \
             --charge-rate (the speed and battery search is deterministic)",
        ));
    }
    let (lo, hi, step) = a.speed;
    let opts = OptimizeOptions {
        speed_min_kmh: lo,
        speed_max_kmh: hi,
        speed_step_kmh: step,
        batteries: a.batteries.clone(),
        policies: policies(&a.policy)?,
        spares: a.spares,
    };
    let o = ea_fleet::optimize(&spec, &opts)?;
    o.warnings.iter().cloned().for_each(output::warn);
    let asked = document::OptimizeAsked {
        speed_kmh: a.speed,
        batteries: a.batteries.clone(),
        policy: a.policy.clone(),
        spares: a.spares,
    };
    match a.format {
        Format::Json => output::document(document::optimize(&spec, &asked, &o)?),
        Format::Csv => output::csv(&o.routes),
        Format::Table => {
            let mut s = document::optimize_words(&o);
            s.push('\n');
            s.push_str(&output::table(&o.routes)?);
            s.push('\n');
            s.push_str(&output::table(&o.groups)?);
            Ok(s)
        }
    }
}

/// One row of the `--charge-rate` table: every column present (a refused point's figures are
/// empty, and its reason printed below the table).
#[derive(serde::Serialize)]
struct ChargeTableRow<'a> {
    route: &'a str,
    c_rate: f64,
    cv_voltage_v: f64,
    turnaround_min: String,
    flights_per_day: String,
    pack_life_flights: String,
    packs_per_year: String,
    lost_flights: String,
    cost_per_km_usd: String,
    battery_per_km_usd: String,
    energy_per_km_usd: String,
    aircraft_hours_per_km_usd: String,
    lost_flights_per_km_usd: String,
    cost_per_flight_usd: String,
    p_no_flight_lost: String,
    best: &'static str,
}

/// A table cell: the number, or empty when it cannot be computed (said below the table).
fn cell(x: Option<f64>) -> String {
    x.map_or(String::new(), human_number)
}

fn charge_rates(
    a: &OptimizeArgs,
    spec: &FleetSpec,
    rates: (f64, f64, f64),
) -> Result<String, CliError> {
    let opts = ea_fleet::charge_rates::ChargeRateOptions {
        c_rate: rates,
        cv_voltage_v: a.cv,
        draws: a.mc.draws()?,
    };
    let t = ea_fleet::charge_rates::charge_rates(spec, &opts)?;
    t.warnings.iter().cloned().for_each(output::warn);
    match a.format {
        Format::Json => output::document(document::charge_rates(spec, &opts, &t)?),
        Format::Csv => output::csv(&t.rows),
        Format::Table => {
            let rows: Vec<ChargeTableRow> = t
                .rows
                .iter()
                .map(|r| ChargeTableRow {
                    route: &r.route,
                    c_rate: r.c_rate,
                    cv_voltage_v: r.cv_voltage_v,
                    turnaround_min: cell(r.turnaround_min),
                    flights_per_day: r.flights_per_day.map_or(String::new(), |x| x.to_string()),
                    pack_life_flights: cell(r.pack_life_flights),
                    packs_per_year: cell(r.packs_per_year),
                    lost_flights: r.lost_flights.map_or(String::new(), |x| x.to_string()),
                    cost_per_km_usd: cell(r.cost_per_km_usd),
                    battery_per_km_usd: cell(r.battery_per_km_usd),
                    energy_per_km_usd: cell(r.energy_per_km_usd),
                    aircraft_hours_per_km_usd: cell(r.aircraft_hours_per_km_usd),
                    lost_flights_per_km_usd: cell(r.lost_flights_per_km_usd),
                    cost_per_flight_usd: cell(r.cost_per_flight_usd),
                    p_no_flight_lost: cell(r.p_no_flight_lost),
                    best: document::charge_rate_mark(&t, r),
                })
                .collect();
            let mut s = document::charge_rates_words(&t);
            s.push('\n');
            s.push_str(&output::table(&rows)?);
            s.push_str(&document::charge_rates_notes(&t));
            Ok(s)
        }
    }
}
