//! The energy model (MODEL.md sections 2 to 4): per-drone power, battery, feasibility.
//!
//! Per drone `i` on a directed service of length `L` (m) at swarm speed `v` (m/s), in formation
//! `f` with wind of speed `w` from relative direction `d`:
//!
//! ```text
//! t     = L / v                                       travel time (s)
//! P_fr  = P0 * ((m + p_i) / m)^1.5                     base flight power with payload (W)
//! P_a   = D_{f,d,i} * v_ref + U_{f,i}                  aerodynamic power at the reference wind (W)
//! E_i   = t * (P_fr_i + s(w) * P_a_{f,d,i})            energy (J)
//! E     = t * (sum_i P_fr_i + s(w) * sum_i P_a_{f,d,i}) swarm energy (J)
//! feasible  <=>  E_i <= (b_i - r_i) * C  for every drone, C = mAh * 3.6 * V (J)
//! ```

use nalgebra::DVector;

use crate::error::{bad_element, bad_param, CoreError};
use crate::formation::{FormationTable, MAX_DRONES};
use crate::wind::{self, Scaling};

/// The swarm: one drone type, per-drone payload, battery level and reserve.
#[derive(Debug, Clone)]
pub struct Swarm {
    /// Air speed of the swarm (m/s); sets the travel time.
    pub speed_mps: f64,
    /// Battery capacity of one drone (mAh).
    pub battery_mah: f64,
    /// Battery voltage (V).
    pub voltage_v: f64,
    /// Mass of one drone with battery, without payload (kg).
    pub drone_mass_kg: f64,
    /// Base flight power of one drone without payload, in still air (W).
    pub base_power_w: f64,
    /// Payload per drone (kg).
    pub payload_kg: DVector<f64>,
    /// Battery level per drone, as a fraction of capacity (0, 1].
    pub battery_level: DVector<f64>,
    /// Reserve per drone that must stay in the battery, fraction of capacity [0, level).
    pub reserve: DVector<f64>,
}

impl Swarm {
    /// A checked swarm: every field in its domain and the three per-drone vectors of one length
    /// (1 to [`MAX_DRONES`] drones). [`EnergyModel::new`] checks it again against the table.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        speed_mps: f64,
        battery_mah: f64,
        voltage_v: f64,
        drone_mass_kg: f64,
        base_power_w: f64,
        payload_kg: &[f64],
        battery_level: &[f64],
        reserve: &[f64],
    ) -> Result<Swarm, CoreError> {
        let n = payload_kg.len();
        for (arg, len) in [
            ("swarm.battery_level", battery_level.len()),
            ("swarm.reserve", reserve.len()),
        ] {
            if len != n {
                return Err(CoreError::LengthMismatch {
                    arg,
                    len,
                    expected: n,
                    other: "swarm.payload_kg",
                });
            }
        }
        if n == 0 || n > MAX_DRONES {
            return Err(bad_param(
                "swarm.payload_kg",
                format!("needs 1 to {MAX_DRONES} drones, got {n}"),
            ));
        }
        let s = Swarm {
            speed_mps,
            battery_mah,
            voltage_v,
            drone_mass_kg,
            base_power_w,
            payload_kg: DVector::from_column_slice(payload_kg),
            battery_level: DVector::from_column_slice(battery_level),
            reserve: DVector::from_column_slice(reserve),
        };
        s.validate(n)?;
        Ok(s)
    }

    /// The paper's swarm of `n_drones` DJI Phantom 3 drones: 15.6 m/s, 4480 mAh at 15.2 V
    /// (245,145.6 J), 1.28 kg, base power 245,145.6 J over 23 min (177.64 W), no payload, full
    /// batteries, no reserve. The same numbers as the Python `sdaas_fast` `PHANTOM3`.
    pub fn phantom3(n_drones: usize) -> Swarm {
        Swarm {
            speed_mps: 15.6,
            battery_mah: 4480.0,
            voltage_v: 15.2,
            drone_mass_kg: 1.28,
            base_power_w: 245_145.6 / 1380.0,
            payload_kg: DVector::zeros(n_drones),
            battery_level: DVector::from_element(n_drones, 1.0),
            reserve: DVector::zeros(n_drones),
        }
    }

    /// Number of drones (the length of the per-drone vectors).
    pub fn n_drones(&self) -> usize {
        self.payload_kg.len()
    }

    /// Battery capacity of one drone in J: `mAh * 3.6 * V`.
    pub fn capacity_j(&self) -> f64 {
        self.battery_mah * 3.6 * self.voltage_v
    }

    /// Checks every field, and that the swarm has `n_drones` drones (the table's).
    pub fn validate(&self, n_drones: usize) -> Result<(), CoreError> {
        let pos = |name: &'static str, v: f64| -> Result<(), CoreError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad_param(name, format!("must be finite and > 0, got {v}")))
            }
        };
        pos("swarm.speed_mps", self.speed_mps)?;
        pos("swarm.battery_mah", self.battery_mah)?;
        pos("swarm.voltage_v", self.voltage_v)?;
        pos("swarm.drone_mass_kg", self.drone_mass_kg)?;
        // derived: the capacity mAh * 3.6 * V (J), finite and > 0 (1e308 mAh at 1e308 V is inf)
        let cap = self.capacity_j();
        if !(cap.is_finite() && cap > 0.0) {
            return Err(bad_param(
                "swarm.battery_mah",
                format!(
                    "battery_mah x 3.6 x voltage_v = {} x 3.6 x {} = {cap} J: the capacity must be \
                     finite and > 0",
                    self.battery_mah, self.voltage_v
                ),
            ));
        }
        if !(self.base_power_w.is_finite() && self.base_power_w >= 0.0) {
            return Err(bad_param(
                "swarm.base_power_w",
                format!("must be finite and >= 0, got {}", self.base_power_w),
            ));
        }
        for (name, v) in [
            ("swarm.payload_kg", &self.payload_kg),
            ("swarm.battery_level", &self.battery_level),
            ("swarm.reserve", &self.reserve),
        ] {
            if v.len() != n_drones {
                return Err(bad_param(
                    name,
                    format!("has {} values but the table has {n_drones} drones", v.len()),
                ));
            }
        }
        for i in 0..n_drones {
            let p = self.payload_kg[i];
            if !(p.is_finite() && p >= 0.0) {
                return Err(bad_element(
                    "swarm.payload_kg",
                    i,
                    format!("must be finite and >= 0, got {p}"),
                ));
            }
            let b = self.battery_level[i];
            if !(b.is_finite() && b > 0.0 && b <= 1.0) {
                return Err(bad_element(
                    "swarm.battery_level",
                    i,
                    format!("must be in (0, 1], got {b}"),
                ));
            }
            let r = self.reserve[i];
            if !(r.is_finite() && r >= 0.0 && r < b) {
                return Err(bad_element(
                    "swarm.reserve",
                    i,
                    format!("must be in [0, battery_level[{i}]) = [0, {b}), got {r}"),
                ));
            }
        }
        for i in 0..n_drones {
            // derived: the energy above the reserve, (b_i - r_i) C, and its inverse
            let a = (self.battery_level[i] - self.reserve[i]) * cap;
            if !(a.is_finite() && a > 0.0 && (1.0 / a).is_finite()) {
                return Err(bad_element(
                    "swarm.reserve",
                    i,
                    format!("leaves (battery_level - reserve) x capacity = {a} J to spend; must be finite and > 0"),
                ));
            }
        }
        Ok(())
    }
}

/// Everything the selection loops and the composer need, precomputed once per (table, swarm,
/// scaling): ONE model serves selection and routing. It keeps the table and swarm it was built
/// from ([`EnergyModel::table`], [`EnergyModel::swarm`]).
#[derive(Debug, Clone)]
pub struct EnergyModel {
    pub(crate) table: FormationTable,
    pub(crate) swarm: Swarm,
    pub(crate) n_formations: usize,
    pub(crate) n_directions: usize,
    pub(crate) n_drones: usize,
    /// `P_a` per `[formation][direction][drone]` (W).
    pub(crate) aero_w: Vec<f64>,
    /// `sum_i P_a` per `[formation][direction]` (W), summed in drone order.
    pub(crate) aero_sum_w: Vec<f64>,
    /// `P_fr` per drone (W).
    pub(crate) base_w: Vec<f64>,
    /// `sum_i P_fr` (W), summed in drone order.
    pub(crate) base_sum_w: f64,
    /// Energy each drone may spend: `(b_i - r_i) * C` (J).
    pub(crate) available_j: Vec<f64>,
    pub(crate) capacity_j: f64,
    pub(crate) speed_mps: f64,
    pub(crate) scaling: Scaling,
    pub(crate) ref_wind_mps: f64,
    pub(crate) ref_beaufort: i32,
    /// `s` per Beaufort number 0..=6 under the paper's scaling.
    pub(crate) paper_factor: [f64; 7],
    /// `1 / available_i`, for the worst drone's fraction.
    pub(crate) inv_available: Vec<f64>,
    /// The selection's per wind class table (paper scaling), built on first use and kept.
    pub(crate) class_table: std::sync::OnceLock<Option<crate::classes::ClassTable>>,
}

/// The lowest wind speed of Beaufort class `b`.
fn lower_bound(b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        wind::BEAUFORT_LOWER_MPS[b - 1]
    }
}

/// Left-to-right sum from 0.0, the same order as the Python reference's loop (not `math.fsum`,
/// and not Python 3.12's compensated `sum()`).
fn ordered_sum(xs: impl Iterator<Item = f64>) -> f64 {
    xs.fold(0.0, |acc, x| acc + x)
}

impl EnergyModel {
    pub fn new(table: &FormationTable, swarm: &Swarm, scaling: Scaling) -> Result<Self, CoreError> {
        let (nf, nd, n) = (table.n_formations(), table.n_directions(), table.n_drones());
        swarm.validate(n)?;
        let mut aero_w = Vec::with_capacity(nf * nd * n);
        let mut aero_sum_w = Vec::with_capacity(nf * nd);
        for f in 0..nf {
            for d in 0..nd {
                let p: DVector<f64> = table.aero_power(f, d);
                aero_sum_w.push(ordered_sum(p.iter().copied()));
                aero_w.extend(p.iter().copied());
            }
        }
        let m = swarm.drone_mass_kg;
        let base: DVector<f64> = swarm
            .payload_kg
            .map(|p| swarm.base_power_w * ((m + p) / m).powf(1.5));
        // derived: the base power with payload, per drone and summed over the swarm, and the
        // aerodynamic power summed over the swarm (checked per table too), must be finite
        let mut sum = 0.0;
        for (i, &b) in base.iter().enumerate() {
            sum += b;
            if !b.is_finite() || !sum.is_finite() {
                return Err(bad_element(
                    "swarm.payload_kg",
                    i,
                    format!(
                        "gives a base power {} W (base_power_w x ((mass + payload) / mass)^1.5{}) \
                         that is not finite",
                        if b.is_finite() { sum } else { b },
                        if b.is_finite() {
                            ", summed over the swarm"
                        } else {
                            ""
                        }
                    ),
                ));
            }
        }
        // ... and so must the power at the strongest safe wind, per drone and for the swarm
        // (else a service gives inf energy, and NaN when it has length 0)
        let s_max = match scaling {
            Scaling::Paper => wind::factor(
                Scaling::Paper,
                wind::UNSAFE_WIND_MPS,
                table.ref_wind_mps,
                table.ref_beaufort(),
            ),
            Scaling::Quadratic => wind::factor(
                Scaling::Quadratic,
                wind::UNSAFE_WIND_MPS,
                table.ref_wind_mps,
                table.ref_beaufort(),
            ),
        };
        let base_sum = ordered_sum(base.iter().copied());
        for (k, &a) in aero_sum_w.iter().enumerate() {
            let per_drone = &aero_w[k * n..(k + 1) * n];
            let finite = (base_sum + s_max * a).is_finite()
                && per_drone
                    .iter()
                    .zip(base.iter())
                    .all(|(&p, &b)| (b + s_max * p).is_finite());
            if !finite {
                return Err(bad_param(
                    "table.drag",
                    format!(
                        "formation {} direction {}: the power at the strongest safe wind (wind \
                         factor {s_max} x {a} W aerodynamic + {base_sum} W base, over the swarm) \
                         is not finite",
                        k / nd,
                        k % nd,
                    ),
                ));
            }
        }
        let capacity_j = swarm.capacity_j();
        let available: DVector<f64> = (&swarm.battery_level - &swarm.reserve) * capacity_j;
        Ok(EnergyModel {
            table: table.clone(),
            swarm: swarm.clone(),
            n_formations: nf,
            n_directions: nd,
            n_drones: n,
            aero_w,
            aero_sum_w,
            base_sum_w: ordered_sum(base.iter().copied()),
            base_w: base.iter().copied().collect(),
            available_j: available.iter().copied().collect(),
            capacity_j,
            speed_mps: swarm.speed_mps,
            scaling,
            ref_wind_mps: table.ref_wind_mps,
            ref_beaufort: table.ref_beaufort(),
            paper_factor: std::array::from_fn(|b| {
                wind::factor(
                    Scaling::Paper,
                    lower_bound(b),
                    table.ref_wind_mps,
                    table.ref_beaufort(),
                )
            }),
            inv_available: available.iter().map(|a| 1.0 / a).collect(),
            class_table: std::sync::OnceLock::new(),
        })
    }

    /// The per wind class table of the selection (None unless the scaling is the paper's),
    /// built once, on first use.
    pub(crate) fn class_table(&self) -> Option<&crate::classes::ClassTable> {
        self.class_table
            .get_or_init(|| crate::classes::ClassTable::new(self))
            .as_ref()
    }

    /// The formation table the model was built from.
    pub fn table(&self) -> &FormationTable {
        &self.table
    }
    /// The swarm the model was built from.
    pub fn swarm(&self) -> &Swarm {
        &self.swarm
    }
    pub fn n_formations(&self) -> usize {
        self.n_formations
    }
    pub fn n_directions(&self) -> usize {
        self.n_directions
    }
    pub fn n_drones(&self) -> usize {
        self.n_drones
    }
    pub fn scaling(&self) -> Scaling {
        self.scaling
    }
    /// Battery capacity of one drone (J).
    pub fn capacity_j(&self) -> f64 {
        self.capacity_j
    }
    /// Energy each drone may spend before its reserve, `(b_i - r_i) C` (J).
    pub fn available_j(&self) -> &[f64] {
        &self.available_j
    }
    /// Base flight power per drone with its payload, `P_fr` (W).
    pub fn base_power_w(&self) -> &[f64] {
        &self.base_w
    }
    /// Air speed of the swarm (m/s).
    pub fn speed_mps(&self) -> f64 {
        self.speed_mps
    }
    /// Mean aerodynamic power per drone (W) of formation `f` with the wind from direction `d`
    /// at the reference wind speed (the paper's Table 4).
    pub fn mean_aero_power_w(&self, f: usize, d: usize) -> f64 {
        self.aero_sum_w[f * self.n_directions + d] / self.n_drones as f64
    }

    /// The wind factor `s(w)`.
    #[inline]
    pub fn wind_factor(&self, wind_mps: f64) -> f64 {
        match self.scaling {
            // the same values as wind::factor, looked up instead of computed
            Scaling::Paper => self.paper_factor[wind::beaufort(wind_mps) as usize],
            Scaling::Quadratic => wind::factor(
                Scaling::Quadratic,
                wind_mps,
                self.ref_wind_mps,
                self.ref_beaufort,
            ),
        }
    }

    #[inline]
    pub(crate) fn aero(&self, f: usize, d: usize) -> &[f64] {
        let k = (f * self.n_directions + d) * self.n_drones;
        &self.aero_w[k..k + self.n_drones]
    }

    /// Swarm energy (J) for travel time `t` (s) and wind factor `s`.
    #[inline]
    pub fn swarm_energy(&self, f: usize, d: usize, t: f64, s: f64) -> f64 {
        t * (self.base_sum_w + s * self.aero_sum_w[f * self.n_directions + d])
    }

    /// Energy (J) of drone `i`.
    #[inline]
    pub fn drone_energy(&self, f: usize, d: usize, i: usize, t: f64, s: f64) -> f64 {
        t * (self.base_w[i] + s * self.aero(f, d)[i])
    }

    /// The worst drone's reserve after the flight: `min_i (available_i - E_i)` (J).
    #[inline]
    #[allow(clippy::needless_range_loop)] // the indexed loop is the measured hot path
    pub fn min_reserve(&self, f: usize, d: usize, t: f64, s: f64) -> f64 {
        let a = self.aero(f, d);
        let mut worst = f64::INFINITY;
        for i in 0..self.n_drones {
            let r = self.available_j[i] - t * (self.base_w[i] + s * a[i]);
            worst = if r < worst { r } else { worst };
        }
        worst
    }

    /// Feasibility of formation `f`: `(all drones fit, max_i E_i / available_i, min_i (available_i - E_i))`.
    /// When `drone_out` is given, the per-drone energies (J) are written to it.
    #[inline]
    pub fn check(
        &self,
        f: usize,
        d: usize,
        t: f64,
        s: f64,
        drone_out: Option<&mut [std::mem::MaybeUninit<f64>]>,
    ) -> (bool, f64, f64) {
        let a = self.aero(f, d);
        self.check_powers(|i| self.base_w[i] + s * a[i], t, drone_out)
    }

    /// [`EnergyModel::check`] from the drones' powers `power(i)` (W): `E_i = t * power(i)`.
    #[inline(always)]
    pub(crate) fn check_powers(
        &self,
        power: impl Fn(usize) -> f64,
        t: f64,
        drone_out: Option<&mut [std::mem::MaybeUninit<f64>]>,
    ) -> (bool, f64, f64) {
        check_drones(&self.available_j, &self.inv_available, power, t, drone_out)
    }
}

/// The feasibility check over drones `0..available.len()`: `(all fit, max_i E_i /
/// available_i, min_i (available_i - E_i))` with `E_i = t * power(i)`, the per-drone energies
/// written to `drone_out` when given. Inlined, a caller passing `[f64; N]` arrays gets the loop
/// unrolled and without bounds checks.
#[inline(always)]
pub(crate) fn check_drones(
    available: &[f64],
    inv_available: &[f64],
    power: impl Fn(usize) -> f64,
    t: f64,
    mut drone_out: Option<&mut [std::mem::MaybeUninit<f64>]>,
) -> (bool, f64, f64) {
    let inv_available = &inv_available[..available.len()];
    let mut ok = true;
    let mut worst_frac = f64::NEG_INFINITY;
    let mut min_res = f64::INFINITY;
    for (i, (&avail, &inv)) in available.iter().zip(inv_available).enumerate() {
        let e = t * power(i);
        if let Some(out) = drone_out.as_deref_mut() {
            out[i].write(e);
        }
        ok &= e <= avail;
        let frac = e * inv;
        worst_frac = if frac > worst_frac { frac } else { worst_frac };
        let r = avail - e;
        min_res = if r < min_res { r } else { min_res };
    }
    (ok, worst_frac, min_res)
}

/// The paper's model for the unit tests: Table 3, five Phantom 3 drones, the paper's scaling.
#[cfg(test)]
pub(crate) fn paper_model() -> EnergyModel {
    EnergyModel::new(
        &crate::formation::FormationTable::paper(),
        &Swarm::phantom3(5),
        crate::wind::Scaling::Paper,
    )
    .unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phantom3() -> Swarm {
        Swarm::phantom3(5)
    }

    #[test]
    fn capacity_is_mah_times_volt() {
        assert!((phantom3().capacity_j() - 245_145.6).abs() < 1e-6);
    }

    #[test]
    fn energy_grows_with_payload_and_length() {
        let t = FormationTable::paper();
        let mut s = phantom3();
        let m0 = EnergyModel::new(&t, &s, Scaling::Paper).unwrap();
        s.payload_kg = DVector::from_element(5, 0.5);
        let m1 = EnergyModel::new(&t, &s, Scaling::Paper).unwrap();
        assert!(m1.swarm_energy(3, 0, 10.0, 1.0) > m0.swarm_energy(3, 0, 10.0, 1.0));
        assert!(m0.swarm_energy(3, 0, 20.0, 1.0) > m0.swarm_energy(3, 0, 10.0, 1.0));
    }

    #[test]
    fn rejects_reserve_above_level() {
        let mut s = phantom3();
        s.reserve[2] = 1.0;
        let e = EnergyModel::new(&FormationTable::paper(), &s, Scaling::Paper).unwrap_err();
        assert!(e.to_string().contains("swarm.reserve[2]"), "{e}");
    }

    #[test]
    fn rejects_infinite_derived_values() {
        // an infinite capacity from finite inputs
        let e = Swarm::new(
            15.6, 1e308, 1e308, 1.28, 177.0, &[0.0; 5], &[1.0; 5], &[0.0; 5],
        )
        .unwrap_err();
        assert_eq!(e.arg(), "swarm.battery_mah");
        assert!(e.to_string().contains("= inf J"), "{e}");
        // a capacity that underflows to 0
        let e = Swarm::new(
            15.6, 1e-200, 1e-200, 1.28, 177.0, &[0.0; 5], &[1.0; 5], &[0.0; 5],
        )
        .unwrap_err();
        assert_eq!(e.arg(), "swarm.battery_mah");
        // a payload that makes the base power infinite
        let mut s = phantom3();
        s.payload_kg[3] = 1e300;
        let e = EnergyModel::new(&FormationTable::paper(), &s, Scaling::Paper).unwrap_err();
        assert_eq!((e.arg(), e.index()), ("swarm.payload_kg", Some(3)));
        // drag whose power is finite at the reference wind but not at the strongest safe wind
        let t = FormationTable::from_flat(1, 1, 5, &[1e307; 5], &[0.0; 5], 9.35, 2.0).unwrap();
        let e = EnergyModel::new(&t, &phantom3(), Scaling::Paper).unwrap_err();
        assert_eq!(e.arg(), "table.drag");
        assert!(e.to_string().contains("strongest safe wind"), "{e}");
        let e = EnergyModel::new(&t, &phantom3(), Scaling::Quadratic).unwrap_err();
        assert_eq!(e.arg(), "table.drag");
        // the same through EnergyModel::new for a swarm built field by field
        let mut s = phantom3();
        s.battery_mah = 1e308;
        s.voltage_v = 1e308;
        let e = EnergyModel::new(&FormationTable::paper(), &s, Scaling::Paper).unwrap_err();
        assert_eq!(e.arg(), "swarm.battery_mah");
    }

    #[test]
    fn swarm_new_checks_fields() {
        let ok = Swarm::new(
            15.6, 4480.0, 15.2, 1.28, 177.0, &[0.0; 5], &[1.0; 5], &[0.0; 5],
        );
        assert_eq!(ok.unwrap().n_drones(), 5);
        let e = Swarm::new(
            -1.0, 4480.0, 15.2, 1.28, 177.0, &[0.0; 5], &[1.0; 5], &[0.0; 5],
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "swarm.speed_mps: must be finite and > 0, got -1"
        );
        let e = Swarm::new(
            15.6,
            4480.0,
            15.2,
            1.28,
            177.0,
            &[0.0; 5],
            &[1.0, 1.0, 2.0, 1.0, 1.0],
            &[0.0; 5],
        )
        .unwrap_err();
        assert_eq!((e.arg(), e.index()), ("swarm.battery_level", Some(2)));
        assert_eq!(
            e.to_string(),
            "swarm.battery_level[2]: must be in (0, 1], got 2"
        );
        let e = Swarm::new(
            15.6, 4480.0, 15.2, 1.28, 177.0, &[0.0; 5], &[1.0; 4], &[0.0; 5],
        )
        .unwrap_err();
        assert!(matches!(
            e,
            CoreError::LengthMismatch {
                arg: "swarm.battery_level",
                ..
            }
        ));
        let e = EnergyModel::new(
            &FormationTable::paper(),
            &Swarm::phantom3(4),
            Scaling::Paper,
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "swarm.payload_kg: has 4 values but the table has 5 drones"
        );
    }
}
