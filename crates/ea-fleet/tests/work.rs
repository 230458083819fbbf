//! The work a fleet run implies (audit 2, G6): the estimate by hand, the refusal before the
//! run starts, and the progress of an accepted run.

use ea_fleet::work::{MAX_WORK, W_QUADRATURE, W_TAIL_DAY};
use ea_fleet::{
    EXAMPLE_TOML, ErrorKind, FleetSpec, simulate, simulate_with_progress, work_estimate,
};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

fn example() -> FleetSpec {
    FleetSpec::from_toml(EXAMPLE_TOML, "example.toml").unwrap()
}

#[test]
fn g6_work_of_the_example_is_its_flights_and_tail_days() {
    // shuttle: 12 tails × 6 flights × 2920 days; charter: 6 tails × 3 flights × 2086 flying
    // days (5 a week: 417 weeks and one day); every tail 2920 days.
    let want =
        12.0 * (2920.0 * 6.0 + 2920.0 * W_TAIL_DAY) + 6.0 * (2086.0 * 3.0 + 2920.0 * W_TAIL_DAY);
    assert_eq!(work_estimate(&example()).unwrap(), want);
    // A segment route of a voltage-aware pack weighs a marched flight.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/evtol-vtc6/scenario.toml"
    ))
    .unwrap();
    let head = &text[..text.find("\n[mission]").unwrap()];
    let seg = format!(
        "{head}\n[fleet]\nyears = 1\ndod_max = 0.9\n\n[[route]]\nname = \"v\"\nmission = {{ kind = \
         \"segments\", segment = [ {{ name = \"t\", power_w = 54.0, duration_s = 75.0 }}, {{ name = \
         \"c\", power_w = 16.0, duration_s = 800.0 }} ] }}\n\n[[group]]\nname = \"s\"\ntails = 1\n\
         battery = \"vah01\"\nflights = [ {{ route = \"v\", per_day = 2 }} ]\n"
    );
    let w = work_estimate(&FleetSpec::from_toml(&seg, "s.toml").unwrap()).unwrap();
    assert_eq!(w, 365.0 * (2.0 * W_QUADRATURE + W_TAIL_DAY));
}

#[test]
fn g6_too_much_work_is_refused_before_the_run_starts() {
    // 10^6 tails × 5 years of the example's schedule: ≈ 1.1·10^10 flights, an hour of work.
    let mut big = example();
    big.fleet.years = 5;
    big.group[0].tails = 999_994;
    assert!(work_estimate(&big).unwrap() > MAX_WORK);
    let t = Instant::now();
    let e = simulate(&big).unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    assert_eq!(e.kind(), ErrorKind::BadInput);
    let e = e.to_string();
    assert!(
        e.contains("flight-equivalents of work (one fleet simulation), above the limit of 1e10"),
        "{e}"
    );
    // Draws multiply the work: 10^6 draws of the example are refused at once.
    let d = ea_sweep::montecarlo::Draws::new(1_000_000, 0);
    let t = Instant::now();
    let e = ea_fleet::montecarlo::simulate_draws(&example(), &d, &ea_sweep::montecarlo::Silent)
        .unwrap_err()
        .to_string();
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    assert!(e.contains("× (1000000 draws + the nominal run)"), "{e}");
    let e = ea_fleet::montecarlo::spares_for(&example(), 0.99, &d, &ea_sweep::montecarlo::Silent)
        .unwrap_err()
        .to_string();
    assert!(e.contains("2 evaluations"), "{e}");
}

/// Counts the days reported, and cancels once `stop_after` days are done.
struct Count {
    days: AtomicU64,
    stop_after: u64,
}

impl ea_sweep::montecarlo::Progress for Count {
    fn advance(&self, days: u64) {
        self.days.fetch_add(days, Ordering::Relaxed);
    }
    fn cancelled(&self) -> bool {
        self.days.load(Ordering::Relaxed) >= self.stop_after
    }
}

#[test]
fn g6_an_accepted_run_reports_its_days_and_can_be_stopped() {
    let spec = example();
    let all = Count {
        days: 0.into(),
        stop_after: u64::MAX,
    };
    let r = simulate_with_progress(&spec, &all).unwrap();
    assert_eq!(all.days.into_inner(), u64::from(spec.days()));
    assert_eq!(r, simulate(&spec).unwrap());
    let stop = Count {
        days: 0.into(),
        stop_after: 100,
    };
    let e = simulate_with_progress(&spec, &stop).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Interrupted, "{e}");
    // stopped after its second block of 73 days
    assert_eq!(stop.days.into_inner(), 146);
}
