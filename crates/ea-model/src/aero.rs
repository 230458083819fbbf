//! Steady level cruise of an electric aircraft (Paek, Kim & Raj, Section 2).
//!
//! With lift equal to weight and thrust equal to drag (Eq. 1), the drag polar is (Eq. 2)
//!
//! ```text
//! D(v) = ½ C_D0 ρ S v² + 2 K W² / (ρ S v²)
//! ```
//!
//! and the power and battery current follow from Eq. 3–4:
//!
//! ```text
//! P = D v = η U I   ⇒   I(v) = D(v) v / (η U) = (C_D0 ρ² S² v⁴ + 4 K W²) / (2 ρ S v² η U)
//! ```
//!
//! Minimising `D v` gives the endurance-optimal speed (Eq. 6) and the beginning-of-life
//! endurance (Eq. 7); minimising `D` gives the range-optimal speed (Eq. 9) and range (Eq. 10):
//!
//! ```text
//! v_E* = sqrt( 2W/(ρS) · sqrt(K / (3 C_D0)) )      E* = Q0 η U / (D(v_E*) v_E*)
//! v_R* = sqrt( 2W/(ρS) · sqrt(K / C_D0) )          R* = Q0 η U / (2 W sqrt(C_D0 K))
//! ```
//!
//! Assumptions (the paper's): constant altitude and density, constant speed, a parabolic drag
//! polar, a constant total system efficiency η, and — in this module — a constant battery
//! terminal voltage `U`. Voltage sag is handled by the voltage-aware missions instead.

use crate::error::{ModelError, fraction, in_range, positive_in_range};
use crate::input::tables::AircraftSpec;
use crate::units::STANDARD_GRAVITY;

/// Heaviest aircraft accepted, kg (an A380 is 5.75·10⁵ kg): a bound that keeps every later
/// power and current finite.
pub const MAX_MASS_KG: f64 = 1e6;

impl AircraftSpec {
    /// Validates into an SI [`Aircraft`].
    ///
    /// # Errors
    /// The first field that is not physical.
    pub fn validate(&self) -> Result<Aircraft, ModelError> {
        let m = positive_in_range("aircraft.mass_kg", self.mass_kg, "kg", 1e-4, MAX_MASS_KG)?;
        let a = Aircraft::new(
            m * STANDARD_GRAVITY,
            self.wing_area_m2,
            self.air_density_kg_m3,
            self.efficiency,
            self.cd0,
            self.k,
        )?;
        match (self.disk_area_m2, self.figure_of_merit) {
            (None, None) => Ok(a),
            (Some(area), Some(fm)) => a.with_hover(area, fm),
            (Some(_), None) | (None, Some(_)) => Err(ModelError::Invalid {
                field: "aircraft.disk_area_m2".into(),
                message: "disk_area_m2 and figure_of_merit go together: give both or neither"
                    .into(),
            }),
        }
    }
}

/// A validated aircraft in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aircraft {
    weight_n: f64,
    wing_area_m2: f64,
    air_density_kg_m3: f64,
    efficiency: f64,
    cd0: f64,
    k: f64,
    /// Rotor disk area `A` (m²) and hover figure of merit `FM`, when the aircraft can hover.
    hover: Option<(f64, f64)>,
}

impl Aircraft {
    /// Builds a validated aircraft. `weight_n` is the weight `W` in newtons (mass × g).
    ///
    /// # Errors
    /// Any value that is not finite and positive, or an efficiency outside `(0, 1]`.
    pub fn new(
        weight_n: f64,
        wing_area_m2: f64,
        air_density_kg_m3: f64,
        efficiency: f64,
        cd0: f64,
        k: f64,
    ) -> Result<Self, ModelError> {
        Ok(Self {
            weight_n: positive_in_range("aircraft.weight", weight_n, "N", 1e-3, 1e7)?,
            wing_area_m2: positive_in_range(
                "aircraft.wing_area_m2",
                wing_area_m2,
                "m²",
                1e-4,
                1e4,
            )?,
            air_density_kg_m3: positive_in_range(
                "aircraft.air_density_kg_m3",
                air_density_kg_m3,
                "kg/m³",
                1e-3,
                10.0,
            )?,
            efficiency: in_range(
                "aircraft.efficiency",
                fraction("aircraft.efficiency", efficiency)?,
                "",
                1e-3,
                1.0,
            )?,
            cd0: positive_in_range("aircraft.cd0", cd0, "", 1e-5, 10.0)?,
            k: positive_in_range("aircraft.k", k, "", 1e-5, 10.0)?,
            hover: None,
        })
    }

    /// The same aircraft able to hover on a total rotor disk area `disk_area_m2` with the
    /// figure of merit `figure_of_merit` (electric-to-ideal: the rotors' FM times the drivetrain
    /// efficiency; `η` is not applied again in hover).
    ///
    /// # Errors
    /// A disk area outside `[1e-4, 1e4]` m² or a figure of merit outside `(0, 1]`.
    pub fn with_hover(
        mut self,
        disk_area_m2: f64,
        figure_of_merit: f64,
    ) -> Result<Self, ModelError> {
        let a = positive_in_range("aircraft.disk_area_m2", disk_area_m2, "m²", 1e-4, 1e4)?;
        let fm = fraction("aircraft.figure_of_merit", figure_of_merit)?;
        self.hover = Some((a, fm));
        Ok(self)
    }

    /// Electric power of hover from momentum theory, W: `P = W^{3/2} / (FM · √(2ρA))`
    /// (thrust equal to weight, out of ground effect). `None` without a disk area.
    pub fn hover_power_w(&self) -> Option<f64> {
        self.hover.map(|(a, fm)| {
            self.weight_n.powf(1.5) / (fm * (2.0 * self.air_density_kg_m3 * a).sqrt())
        })
    }

    /// Weight `W`, N.
    pub fn weight_n(&self) -> f64 {
        self.weight_n
    }
    /// Wing area `S`, m².
    pub fn wing_area_m2(&self) -> f64 {
        self.wing_area_m2
    }
    /// Air density `ρ`, kg/m³.
    pub fn air_density_kg_m3(&self) -> f64 {
        self.air_density_kg_m3
    }
    /// Total system efficiency `η` (battery terminals → thrust power).
    pub fn efficiency(&self) -> f64 {
        self.efficiency
    }
    /// Parasitic drag coefficient `C_D0`.
    pub fn cd0(&self) -> f64 {
        self.cd0
    }
    /// Induced drag coefficient `K`.
    pub fn k(&self) -> f64 {
        self.k
    }

    /// Drag `D(v)` in N at true airspeed `v` (m/s), Eq. 2.
    pub fn drag_n(&self, v: f64) -> f64 {
        let rs = self.air_density_kg_m3 * self.wing_area_m2;
        0.5 * self.cd0 * rs * v * v + 2.0 * self.k * self.weight_n * self.weight_n / (rs * v * v)
    }

    /// Thrust power `P = D v` in W, Eq. 3.
    pub fn thrust_power_w(&self, v: f64) -> f64 {
        self.drag_n(v) * v
    }

    /// Electric power drawn from the battery, `P_e = D v / η`, W.
    pub fn electric_power_w(&self, v: f64) -> f64 {
        self.thrust_power_w(v) / self.efficiency
    }

    /// Battery current `I = D v / (η U)` in A at terminal voltage `voltage_v`, Eq. 4.
    pub fn current_a(&self, v: f64, voltage_v: f64) -> f64 {
        self.electric_power_w(v) / voltage_v
    }

    /// Endurance-optimal speed `v_E*` (m/s), Eq. 6: the minimum of `D v`.
    pub fn endurance_speed_ms(&self) -> f64 {
        let rs = self.air_density_kg_m3 * self.wing_area_m2;
        (2.0 * self.weight_n / rs * (self.k / (3.0 * self.cd0)).sqrt()).sqrt()
    }

    /// Range-optimal speed `v_R*` (m/s), Eq. 9: the minimum of `D`.
    pub fn range_speed_ms(&self) -> f64 {
        let rs = self.air_density_kg_m3 * self.wing_area_m2;
        (2.0 * self.weight_n / rs * (self.k / self.cd0).sqrt()).sqrt()
    }

    /// Beginning-of-life maximum endurance `E*` (s) of a charge `q0_c` (C) at voltage `U`, Eq. 7
    /// in its closed form `3^¾ η U Q0 sqrt(ρS) / (2^{5/2} C_D0^¼ K^¾ W^{3/2})`.
    pub fn max_endurance_s(&self, q0_c: f64, voltage_v: f64) -> f64 {
        let rs = self.air_density_kg_m3 * self.wing_area_m2;
        3f64.powf(0.75) * self.efficiency * voltage_v * q0_c * rs.sqrt()
            / (2f64.powf(2.5) * self.cd0.powf(0.25) * self.k.powf(0.75) * self.weight_n.powf(1.5))
    }

    /// Beginning-of-life maximum range `R*` (m) of a charge `q0_c` (C) at voltage `U`, Eq. 10:
    /// `Q0 η U / (2 W sqrt(C_D0 K))`.
    pub fn max_range_m(&self, q0_c: f64, voltage_v: f64) -> f64 {
        q0_c * self.efficiency * voltage_v / (2.0 * self.weight_n * (self.cd0 * self.k).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::presets;

    fn efan() -> Aircraft {
        presets::efan_aircraft().validate().unwrap()
    }

    #[test]
    fn endurance_speed_is_the_minimum_of_power() {
        let a = efan();
        let v = a.endurance_speed_ms();
        for dv in [-0.5, -0.01, 0.01, 0.5] {
            assert!(a.thrust_power_w(v + dv) > a.thrust_power_w(v));
        }
        // Paper: ≈ 100.0 km/h from Eq. 6.
        assert!((v * 3.6 - 100.0).abs() < 0.3, "{}", v * 3.6);
    }

    #[test]
    fn range_speed_is_the_minimum_of_drag() {
        let a = efan();
        let v = a.range_speed_ms();
        for dv in [-0.5, -0.01, 0.01, 0.5] {
            assert!(a.drag_n(v + dv) > a.drag_n(v));
        }
        // v_R* = 3^¼ v_E*.
        assert!((v / a.endurance_speed_ms() - 3f64.powf(0.25)).abs() < 1e-12);
    }

    #[test]
    fn closed_forms_agree_with_drag_polar() {
        let a = efan();
        let q0 = 288_000.0;
        let u = 250.0;
        let ve = a.endurance_speed_ms();
        let e_direct = q0 / a.current_a(ve, u);
        assert!((a.max_endurance_s(q0, u) / e_direct - 1.0).abs() < 1e-12);
        let vr = a.range_speed_ms();
        let r_direct = vr * q0 / a.current_a(vr, u);
        assert!((a.max_range_m(q0, u) / r_direct - 1.0).abs() < 1e-12);
    }

    #[test]
    fn endurance_optimal_current_matches_paper() {
        // Paper: 69.3 A ≈ 0.88 C at the endurance optimum.
        let a = efan();
        let i = a.current_a(a.endurance_speed_ms(), 250.0);
        assert!((i - 69.3).abs() / 69.3 < 0.005, "{i}");
    }

    #[test]
    fn rejects_unphysical_values() {
        assert!(Aircraft::new(0.0, 10.0, 1.1, 0.68, 0.025, 0.039).is_err());
        assert!(Aircraft::new(5884.0, f64::NAN, 1.1, 0.68, 0.025, 0.039).is_err());
        assert!(Aircraft::new(5884.0, 10.0, 1.1, 1.2, 0.025, 0.039).is_err());
        let e = Aircraft::new(5884.0, 10.0, -1.0, 0.68, 0.025, 0.039).unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid aircraft.air_density_kg_m3 = -1 kg/m³: expected a finite number > 0"
        );
    }
}
