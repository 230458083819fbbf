//! One draw of a whole scenario ([`ScenarioSampler`]; the order of the draws is in
//! [`super::uncertainty`]).

use crate::error::ModelError;

use super::scenario::ScenarioSpec;
use super::uncertainty::{Parts, Plan, Uncertainty};

/// The draws of a scenario spec: the spec without its uncertainty and the steps that perturb
/// it ([`super::uncertainty`] for the order).
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioSampler {
    base: ScenarioSpec,
    plan: Plan,
}

impl ScenarioSampler {
    /// Checks the uncertainty table of `spec` and prepares its draws.
    ///
    /// # Errors
    /// As [`Plan::new`]: one line naming the field as written.
    pub fn new(spec: &ScenarioSpec) -> Result<Self, ModelError> {
        let plan = Plan::new(
            &spec.uncertainty,
            &spec.battery,
            spec.pack.as_ref(),
            &spec.fade,
        )?;
        let base = ScenarioSpec {
            uncertainty: Uncertainty::default(),
            ..spec.clone()
        };
        Ok(Self { base, plan })
    }

    /// Whether no parameter varies (every draw is the nominal scenario).
    pub fn is_empty(&self) -> bool {
        self.plan.is_empty()
    }

    /// The varying parameters, in draw order (`battery.capacity_ah`, `fade[sqrt].alpha`, …).
    pub fn parameters(&self) -> &[String] {
        self.plan.parameters()
    }

    /// The nominal scenario (every parameter at its nominal value, no uncertainty).
    pub fn nominal(&self) -> &ScenarioSpec {
        &self.base
    }

    /// Draw `draw` under `seed`, written into `out` (which is overwritten with the nominal
    /// spec first; reusing it saves the allocations of a fresh clone).
    pub fn draw_into(&self, seed: u64, draw: u64, out: &mut ScenarioSpec) {
        out.clone_from(&self.base);
        self.perturb(seed, draw, out);
    }

    /// Draw `draw` under `seed` ([`super::uncertainty`]).
    pub fn draw(&self, seed: u64, draw: u64) -> ScenarioSpec {
        let mut out = self.base.clone();
        self.perturb(seed, draw, &mut out);
        out
    }

    fn perturb(&self, seed: u64, draw: u64, out: &mut ScenarioSpec) {
        self.plan.perturb(
            seed,
            draw,
            Parts {
                aircraft: &mut out.aircraft,
                battery: &mut out.battery,
                pack: out.pack.as_mut(),
                fades: &mut out.fade,
            },
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::tables::BatterySpec;
    use crate::input::tables::Covariance;
    use crate::input::uncertainty::{Entry, cholesky_psd};
    use crate::uncertainty::{Distribution, DrawRng};

    fn spec_with(text: &str) -> Result<ScenarioSpec, String> {
        let s: ScenarioSpec = toml::from_str(text).map_err(|e| e.to_string())?;
        s.validate().map_err(|e| e.to_string())?;
        Ok(s)
    }

    fn base(extra_battery: &str, fade: &str) -> String {
        format!(
            "[aircraft]\nmass_kg = 600.0\nwing_area_m2 = 10.0\nair_density_kg_m3 = 1.1\n\
             efficiency = 0.68\ncd0 = 0.025\nk = 0.039\n\n[battery]\ncapacity_ah = 80.0\n\
             voltage_v = 250.0\neol_soh = 0.8\n{extra_battery}\n{fade}"
        )
    }

    const SQRT: &str = "[[fade]]\nname = \"sqrt\"\nlaw = \"sqrt\"\nalpha = 2.41e-3\n";
    const SQRT_EXP: &str = "[[fade]]\nname = \"se\"\nlaw = \"sqrt-exp\"\nalpha = 2e-3\n\
                            alpha_exp = 3.1e-5\nbeta = 1000.0\n";

    #[test]
    fn the_issue_form_reads_and_draws() {
        let s = spec_with(&base(
            "uncertainty = { capacity_ah = { normal = { sd = 2.0 } } }",
            &format!("{SQRT}[fade.uncertainty]\nalpha = {{ lognormal = 0.1 }}\n"),
        ))
        .unwrap();
        let sm = ScenarioSampler::new(&s).unwrap();
        assert_eq!(
            sm.parameters(),
            &["battery.capacity_ah".to_string(), "fade[sqrt].alpha".into()]
        );
        let a = sm.draw(1, 5);
        assert_eq!(a, sm.draw(1, 5));
        assert_ne!(a, sm.draw(1, 6));
        assert!(a.uncertainty.is_empty());
        // By hand: the capacity takes the first normal of the stream, alpha the second.
        let mut r = DrawRng::for_draw(1, 5);
        let cap = 80.0 + 2.0 * r.standard_normal();
        let alpha = 2.41e-3 * (0.1 * r.standard_normal()).exp();
        assert_eq!(a.battery.capacity_ah, cap);
        assert_eq!(a.fade[0].alpha, alpha);
        assert_eq!(a.aircraft, sm.nominal().aircraft);
        // A spec without uncertainty is its own nominal and draws nothing.
        let plain = ScenarioSpec::default();
        let sm = ScenarioSampler::new(&plain).unwrap();
        assert!(sm.is_empty());
        assert_eq!(sm.draw(3, 9), plain);
    }

    #[test]
    fn the_resistance_alpha_draws_after_the_covariance() {
        // A fitted block: the capacity law's covariance first, then the resistance law's alpha.
        let fade = format!(
            "{SQRT}resistance = {{ law = \"linear\", alpha = 1.8e-4 }}\n[fade.uncertainty]\n\
             resistance_alpha = {{ normal = 1e-5 }}\ncovariance = [[4e-10]]\n"
        );
        let s: ScenarioSpec = toml::from_str(&base("", &fade)).unwrap(); // not validated: no pack
        let sm = ScenarioSampler::new(&s).unwrap();
        assert_eq!(
            sm.parameters(),
            &[
                "fade[sqrt].alpha".to_string(),
                "fade[sqrt].resistance_alpha".into()
            ]
        );
        let a = sm.draw(7, 3);
        let mut r = DrawRng::for_draw(7, 3);
        let alpha = 2.41e-3 + 2e-5 * r.standard_normal();
        let ra = 1.8e-4 + 1e-5 * r.standard_normal();
        assert_eq!(a.fade[0].alpha, alpha);
        assert_eq!(
            a.fade[0].resistance,
            Some(crate::resistance::ResistanceSpec::Linear { alpha: ra })
        );
    }

    #[test]
    fn pack_parameters_draw_after_the_battery_and_before_the_fades() {
        let pack = "[pack]\nseries = 1\nparallel = 1\ncell_preset = \"electrify-1300\"\n\
                    cutoff_voltage_v = 10.0\ncell_resistance_ohm = 0.02\n\
                    uncertainty = { cell_resistance_ohm = { lognormal = 0.2 }, \
                    cutoff_voltage_v = { uniform = [9.8, 10.2] } }\n";
        let text = format!(
            "{}\n{pack}",
            base(
                "uncertainty = { voltage_v = { normal = 1.0 } }",
                &format!("{SQRT}[fade.uncertainty]\nalpha = {{ lognormal = 0.1 }}\n"),
            )
        );
        let s: ScenarioSpec = toml::from_str(&text).unwrap();
        let sm = ScenarioSampler::new(&s).unwrap();
        assert_eq!(
            sm.parameters(),
            &[
                "battery.voltage_v".to_string(),
                "pack.cell_resistance_ohm".into(),
                "pack.cutoff_voltage_v".into(),
                "fade[sqrt].alpha".into()
            ]
        );
        let a = sm.draw(4, 2);
        let mut r = DrawRng::for_draw(4, 2);
        let v = 250.0 + r.standard_normal();
        let res = 0.02 * (0.2 * r.standard_normal()).exp();
        let pack = a.pack.as_ref().unwrap();
        assert_eq!(a.battery.voltage_v, v);
        assert_eq!(pack.cell_resistance_ohm, Some(res));
        let cut = pack.cutoff_voltage_v.unwrap();
        assert!((9.8..=10.2).contains(&cut) && cut != 10.0, "{cut}");
        assert!(a.uncertainty.is_empty());
        assert_ne!(a.fade[0].alpha, 2.41e-3);
    }

    #[test]
    fn pack_parameters_without_a_nominal_value_are_refused() {
        for (key, want) in [
            ("cell_resistance_ohm", "set pack.cell_resistance_ohm"),
            ("cutoff_voltage_v", "set pack.cutoff_voltage_v"),
            ("series", "no parameter series may vary in pack"),
        ] {
            let text = format!(
                "{}\n[pack]\nseries = 1\nparallel = 1\ncell_preset = \"electrify-1300\"\n\
                 uncertainty = {{ {key} = {{ lognormal = 0.2 }} }}\n",
                base("", SQRT)
            );
            let s: ScenarioSpec = toml::from_str(&text).unwrap();
            let e = ScenarioSampler::new(&s).unwrap_err().to_string();
            assert!(e.contains(&format!("pack.uncertainty.{key}")), "{e}");
            assert!(e.contains(want), "{e}");
        }
    }

    #[test]
    fn round_trips_through_toml() {
        let s = spec_with(&base(
            "uncertainty = { voltage_v = { uniform = [240, 260] } }",
            &format!(
                "{SQRT_EXP}[fade.uncertainty]\ncalendar_per_sqrt_day = {{ normal = 1e-4 }}\n\
                 covariance = [[1e-8, 0, 0], [0, 1e-12, 0], [0, 0, 100.0]]\n"
            ),
        ))
        .unwrap();
        let text = toml::to_string(&s).unwrap();
        let back: ScenarioSpec = toml::from_str(&text).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn bad_input_names_the_field() {
        for (battery, fade, says) in [
            (
                "uncertainty = { capacity = { normal = 1 } }",
                SQRT.to_string(),
                "invalid battery.uncertainty.capacity: no parameter capacity may vary in battery",
            ),
            (
                "",
                format!("{SQRT}[fade.uncertainty]\nname = {{ normal = 1 }}\n"),
                "invalid fade[sqrt].uncertainty.name: name is not a number",
            ),
            (
                "",
                format!("{SQRT}[fade.uncertainty]\nalpha = {{ lognormal = -0.1 }}\n"),
                "invalid fade[sqrt].uncertainty.alpha.sigma = -0.1",
            ),
            (
                "",
                format!("{SQRT}[fade.uncertainty]\nbeta = {{ lognormal = 0.1 }}\n"),
                "invalid fade[sqrt].uncertainty.beta: the sqrt law has no beta",
            ),
            (
                "uncertainty = { eol_soh = { uniform = [0.85, 0.75] } }",
                SQRT.to_string(),
                "invalid battery.uncertainty.eol_soh.hi = 0.75: expected a finite number >= lo",
            ),
            (
                "uncertainty = { one_c_current_a = { normal = 1 } }",
                SQRT.to_string(),
                "invalid battery.uncertainty.one_c_current_a: has no nominal value",
            ),
            (
                "",
                format!("{SQRT}[fade.uncertainty]\nresistance_alpha = {{ normal = 1e-5 }}\n"),
                "invalid fade[sqrt].uncertainty.resistance_alpha: has no nominal value",
            ),
            (
                "",
                format!("{SQRT}[fade.uncertainty]\ncovariance = [[-1e-8]]\n"),
                "invalid fade[sqrt].uncertainty.covariance: (over alpha) is not positive \
                 semi-definite",
            ),
            (
                "",
                format!("{SQRT}[fade.uncertainty]\ncovariance = [[1e-8, 0]]\n"),
                "must be a 1×1 matrix over alpha",
            ),
            (
                "",
                format!(
                    "{SQRT_EXP}[fade.uncertainty]\ncovariance = [[1, 2, 0], [2, 1, 0], [0, 0, 1]]\n"
                ),
                "is not positive semi-definite",
            ),
            (
                "",
                format!(
                    "{SQRT_EXP}[fade.uncertainty]\ncovariance = [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]\n"
                ),
                "is not symmetric",
            ),
            (
                "",
                format!(
                    "{SQRT}[fade.uncertainty]\nalpha = {{ lognormal = 0.1 }}\ncovariance = [[1e-8]]\n"
                ),
                "invalid fade[sqrt].uncertainty.alpha: is already drawn from the covariance",
            ),
        ] {
            let e = spec_with(&base(battery, &fade)).unwrap_err();
            assert!(e.contains(says), "expected {says:?} in {e:?}");
            assert!(!e.contains('\n'), "{e}");
        }
    }

    #[test]
    fn capacity_cannot_vary_under_a_pack() {
        let mut s = ScenarioSpec {
            pack: Some(crate::input::tables::PackSpec::with_cell(
                2,
                2,
                crate::discharge::presets::cell("electrify-1300").unwrap(),
            )),
            battery: BatterySpec {
                ..ScenarioSpec::default().battery
            },
            ..ScenarioSpec::default()
        };
        s.uncertainty
            .insert("battery.capacity_ah", Distribution::Normal { sd: 1.0 });
        let e = ScenarioSampler::new(&s).unwrap_err().to_string();
        assert!(
            e.contains("battery.uncertainty.capacity_ah: cannot vary with a [pack]"),
            "{e}"
        );
    }

    #[test]
    fn cholesky_reproduces_the_covariance_and_accepts_semi_definite() {
        let a = [4.0, 2.0, 0.4, 2.0, 2.0, 0.2, 0.4, 0.2, 0.05];
        let l = cholesky_psd(&a, 3).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let llt: f64 = (0..3).map(|k| l[i * 3 + k] * l[j * 3 + k]).sum();
                assert!((llt - a[i * 3 + j]).abs() < 1e-12, "{i}{j}");
            }
        }
        // Rank one (perfectly correlated) and a zero variance are semi-definite.
        assert!(cholesky_psd(&[1.0, 1.0, 1.0, 1.0], 2).is_ok());
        assert!(cholesky_psd(&[0.0, 0.0, 0.0, 1.0], 2).is_ok());
        assert!(cholesky_psd(&[0.0, 0.5, 0.5, 1.0], 2).is_err());
    }

    #[test]
    fn joint_draws_have_the_covariance() {
        // alpha and alpha_exp correlated at 0.8; the sample covariance within 5 %.
        let (sa, sb, rho) = (1e-4, 2e-6, 0.8);
        let cov = format!(
            "covariance = [[{}, {}, 0.0], [{}, {}, 0.0], [0.0, 0.0, 0.0]]\n",
            sa * sa,
            rho * sa * sb,
            rho * sa * sb,
            sb * sb
        );
        let s = spec_with(&base("", &format!("{SQRT_EXP}[fade.uncertainty]\n{cov}"))).unwrap();
        let sm = ScenarioSampler::new(&s).unwrap();
        let n = 40_000;
        let (mut ma, mut mb, mut caa, mut cbb, mut cab) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let mut out = s.clone();
        for k in 0..n {
            sm.draw_into(11, k, &mut out);
            let (a, b) = (
                out.fade[0].alpha - 2e-3,
                out.fade[0].alpha_exp.unwrap() - 3.1e-5,
            );
            assert_eq!(out.fade[0].beta, Some(1000.0));
            ma += a;
            mb += b;
            caa += a * a;
            cbb += b * b;
            cab += a * b;
        }
        let nf = n as f64;
        assert!((ma / nf).abs() < 4.0 * sa / nf.sqrt());
        assert!((mb / nf).abs() < 4.0 * sb / nf.sqrt());
        assert!((caa / nf / (sa * sa) - 1.0).abs() < 0.05);
        assert!((cbb / nf / (sb * sb) - 1.0).abs() < 0.05);
        assert!((cab / nf / (sa * sb) - rho).abs() < 0.02);
    }

    #[test]
    fn log_covariance_draws_stay_positive_with_the_covariance_of_the_logs() {
        // sigma 0.3 and 2 on ln alpha, ln alpha_exp (correlated at 0.5), beta fixed: a normal
        // with these relative spreads would draw negative values
        let (sa, sb, rho) = (0.3, 2.0, 0.5);
        let cov = format!(
            "log_covariance = [[{}, {}, 0.0], [{}, {}, 0.0], [0.0, 0.0, 0.0]]\n",
            sa * sa,
            rho * sa * sb,
            rho * sa * sb,
            sb * sb
        );
        let s = spec_with(&base("", &format!("{SQRT_EXP}[fade.uncertainty]\n{cov}"))).unwrap();
        assert!(matches!(
            s.uncertainty.get("fade[se].log_covariance"),
            Some(Entry::Covariance(Covariance::Log(m))) if m.len() == 3
        ));
        assert!(s.uncertainty.get("fade[se].covariance").is_none());
        let sm = ScenarioSampler::new(&s).unwrap();
        assert_eq!(
            sm.parameters(),
            ["fade[se].alpha", "fade[se].alpha_exp", "fade[se].beta"]
        );
        let n = 40_000;
        let (mut caa, mut cbb, mut cab, mut below) = (0.0, 0.0, 0.0, 0);
        let mut out = s.clone();
        for k in 0..n {
            sm.draw_into(5, k, &mut out);
            let f = &out.fade[0];
            assert!(f.alpha > 0.0 && f.alpha_exp.unwrap() > 0.0);
            assert_eq!(f.beta, Some(1000.0));
            assert!(f.validate().is_ok());
            let (a, b) = ((f.alpha / 2e-3).ln(), (f.alpha_exp.unwrap() / 3.1e-5).ln());
            below += usize::from(a < 0.0);
            caa += a * a;
            cbb += b * b;
            cab += a * b;
        }
        let nf = n as f64;
        // the median is the nominal value
        assert!((below as f64 / nf - 0.5).abs() < 0.01, "{below}");
        assert!((caa / nf / (sa * sa) - 1.0).abs() < 0.05);
        assert!((cbb / nf / (sb * sb) - 1.0).abs() < 0.05);
        assert!((cab / nf / (sa * sb) - rho).abs() < 0.02);
        // it round-trips under its own key, and the two forms exclude each other
        let text = toml::to_string(&s).unwrap();
        assert!(text.contains("log_covariance = [["), "{text}");
        let back: ScenarioSpec = toml::from_str(&text).unwrap();
        assert_eq!(back, s);
        let both =
            format!("{SQRT}[fade.uncertainty]\ncovariance = [[1e-8]]\nlog_covariance = [[0.01]]\n");
        let e = spec_with(&base("", &both)).unwrap_err();
        assert!(
            e.contains("give covariance or log_covariance, not both"),
            "{e}"
        );
        // a bad matrix (negative variance, wrong size) is named by its own key
        let bad = format!("{SQRT}[fade.uncertainty]\nlog_covariance = [[-0.01]]\n");
        let e = spec_with(&base("", &bad)).unwrap_err();
        assert!(e.contains("fade[sqrt].uncertainty.log_covariance"), "{e}");
        let bad = format!("{SQRT}[fade.uncertainty]\nlog_covariance = [[0.01, 0.0]]\n");
        let e = spec_with(&base("", &bad)).unwrap_err();
        assert!(e.contains("fade[sqrt].uncertainty.log_covariance"), "{e}");
    }

    #[test]
    fn one_parameter_covariance_draws_are_x0_plus_or_times_the_drawn_step() {
        // covariance: x = x0 + sd z, bit for bit as before log_covariance existed;
        // log_covariance: x = x0 exp(sigma z); z the first normal of the draw's stream
        for (key, var) in [("covariance", 1e-8_f64), ("log_covariance", 0.04)] {
            let t = format!("{SQRT}[fade.uncertainty]\n{key} = [[{var}]]\n");
            let s = spec_with(&base("", &t)).unwrap();
            let sm = ScenarioSampler::new(&s).unwrap();
            for k in 0..50 {
                let z = DrawRng::for_draw(9, k).standard_normal();
                let want = if key == "covariance" {
                    2.41e-3 + var.sqrt() * z
                } else {
                    2.41e-3 * (var.sqrt() * z).exp()
                };
                assert_eq!(sm.draw(9, k).fade[0].alpha, want, "{key} draw {k}");
            }
        }
    }
}
