//! A formation table: per-drone drag (N) per formation and wind direction at a reference wind
//! speed, and an upwash/downwash power term (W) per formation and drone.

use nalgebra::{DMatrix, DVector};

use crate::error::{bad_param, CoreError};
use crate::wind;

/// Largest swarm a table may describe.
pub const MAX_DRONES: usize = 64;

/// The table as the energy model uses it. Knows nothing of names: formations and directions are
/// indices, in the order of the Python `FormationTable`.
#[derive(Debug, Clone)]
pub struct FormationTable {
    /// One matrix per formation: rows are wind directions, columns drones (N).
    pub drag_n: Vec<DMatrix<f64>>,
    /// Upwash/downwash power (W) per formation (rows) and drone (columns).
    pub upwash_w: DMatrix<f64>,
    /// Wind speed the drag was measured at (m/s).
    pub ref_wind_mps: f64,
    /// Drone air speed the drag was measured at (m/s); `P = D * v`.
    pub ref_drone_speed_mps: f64,
}

impl FormationTable {
    /// Builds a table from flat row-major arrays: `drag` is `[formation][direction][drone]`,
    /// `upwash` is `[formation][drone]`. Checks shapes and values.
    pub fn from_flat(
        n_formations: usize,
        n_directions: usize,
        n_drones: usize,
        drag: &[f64],
        upwash: &[f64],
        ref_wind_mps: f64,
        ref_drone_speed_mps: f64,
    ) -> Result<Self, CoreError> {
        // copied first: everything below checks and keeps these values, even if the caller's
        // buffers change meanwhile (another Python thread writing into the arrays)
        let (drag, upwash) = (&drag.to_vec()[..], &upwash.to_vec()[..]);
        if n_formations == 0 || n_formations > 127 {
            return Err(bad_param(
                "table.formations",
                format!("needs 1 to 127 formations, got {n_formations}"),
            ));
        }
        if n_directions == 0 || n_directions > 127 {
            return Err(bad_param(
                "table.directions",
                format!("needs 1 to 127 directions, got {n_directions}"),
            ));
        }
        if n_drones == 0 || n_drones > MAX_DRONES {
            return Err(bad_param(
                "table.swarm_size",
                format!("needs 1 to {MAX_DRONES} drones, got {n_drones}"),
            ));
        }
        let want = n_formations * n_directions * n_drones;
        if drag.len() != want {
            return Err(bad_param(
                "table.drag",
                format!(
                    "expected {want} values (formations x directions x drones), got {}",
                    drag.len()
                ),
            ));
        }
        if upwash.len() != n_formations * n_drones {
            return Err(bad_param(
                "table.upwash",
                format!(
                    "expected {} values (formations x drones), got {}",
                    n_formations * n_drones,
                    upwash.len()
                ),
            ));
        }
        if let Some(i) = drag.iter().position(|d| !d.is_finite() || *d < 0.0) {
            return Err(bad_param(
                "table.drag",
                format!(
                    "value {} at flat index {i} must be finite and >= 0 (N)",
                    drag[i]
                ),
            ));
        }
        if let Some(i) = upwash.iter().position(|u| !u.is_finite()) {
            return Err(bad_param(
                "table.upwash",
                format!("value {} at flat index {i} must be finite (W)", upwash[i]),
            ));
        }
        if !(ref_wind_mps.is_finite() && ref_wind_mps > 0.0) {
            return Err(bad_param(
                "table.reference_wind_speed_mps",
                format!("must be finite and > 0, got {ref_wind_mps}"),
            ));
        }
        if !(ref_drone_speed_mps.is_finite() && ref_drone_speed_mps > 0.0) {
            return Err(bad_param(
                "table.drone_speed_mps",
                format!("must be finite and > 0, got {ref_drone_speed_mps}"),
            ));
        }
        // derived: the aerodynamic power D * v_ref + U of every drone, and its sum over the swarm
        // (what the energy model adds up), must be finite too (drag 1e307 gives inf power)
        for f in 0..n_formations {
            for d in 0..n_directions {
                let mut sum = 0.0;
                for i in 0..n_drones {
                    let k = (f * n_directions + d) * n_drones + i;
                    let p = drag[k] * ref_drone_speed_mps + upwash[f * n_drones + i];
                    sum += p;
                    if !p.is_finite() || !sum.is_finite() {
                        return Err(bad_param(
                            "table.drag",
                            format!(
                                "value {} at flat index {k} gives an aerodynamic power {} W \
                                 (drag x drone speed + upwash{}) that is not finite",
                                drag[k],
                                if p.is_finite() { sum } else { p },
                                if p.is_finite() {
                                    ", summed over the swarm"
                                } else {
                                    ""
                                }
                            ),
                        ));
                    }
                }
            }
        }
        let per = n_directions * n_drones;
        let drag_n = (0..n_formations)
            .map(|f| DMatrix::from_row_slice(n_directions, n_drones, &drag[f * per..(f + 1) * per]))
            .collect();
        let upwash_w = DMatrix::from_row_slice(n_formations, n_drones, upwash);
        Ok(FormationTable {
            drag_n,
            upwash_w,
            ref_wind_mps,
            ref_drone_speed_mps,
        })
    }

    /// The paper's table (Alkouz & Bouguettaya 2020): Table 3's drag (N) of the five Phantom 3
    /// drones per formation (column, front, echelon, vee, diamond) and wind direction (front,
    /// right, left) at 9.35 m/s, and the upwash terms derived from Table 4 (least squares,
    /// 0.01 W), for a drone speed of 15.6 m/s. The same numbers as
    /// `python/sdaas_fast/data/alkouz2020.json` (a unit test compares them).
    pub fn paper() -> FormationTable {
        #[rustfmt::skip]
        let drag = [
            134.4, 93.88, 90.39, 81.4, 79.29,  187.38, 171.58, 167.57, 184.36, 209.68,  188.68, 169.28, 168.24, 184.45, 210.54,
            187.4, 171.58, 166.77, 183.86, 210.23,  79.93, 82.22, 90.55, 93.83, 133.78,  134.22, 94.26, 92.45, 80.83, 79.21,
            178.64, 187.39, 178.07, 165.74, 136.22,  135.12, 165.74, 179.1, 187.39, 179.64,  179.64, 187.45, 178.07, 165.74, 135.94,
            184.41, 133.87, 131.27, 152.18, 167.81,  379.84, 115.35, 330.57, 160.51, 354.92,  378.4, 332.57, 114.45, 354.83, 164.19,
            180.9, 196.5, 91.67, 182.85, 68.98,  180.52, 68.65, 91.09, 184.65, 195.3,  182.24, 193.0, 92.13, 67.56, 181.85,
        ];
        let u = [363.16, 0.0, -1063.27, -1063.28, -881.71];
        let upwash: Vec<f64> = u.iter().flat_map(|x| std::iter::repeat_n(*x, 5)).collect();
        FormationTable::from_flat(5, 3, 5, &drag, &upwash, 9.35, 15.6)
            .expect("the paper's table is valid")
    }

    /// The drag (N) as a flat row-major `[formation][direction][drone]` array (as passed to
    /// [`FormationTable::from_flat`]).
    pub fn drag_flat(&self) -> Vec<f64> {
        let mut out =
            Vec::with_capacity(self.n_formations() * self.n_directions() * self.n_drones());
        for m in &self.drag_n {
            for d in 0..m.nrows() {
                out.extend(m.row(d).iter().copied());
            }
        }
        out
    }

    /// The upwash/downwash power (W) as a flat row-major `[formation][drone]` array.
    pub fn upwash_flat(&self) -> Vec<f64> {
        let u = &self.upwash_w;
        (0..u.nrows())
            .flat_map(|f| u.row(f).iter().copied().collect::<Vec<_>>())
            .collect()
    }

    pub fn n_formations(&self) -> usize {
        self.drag_n.len()
    }
    pub fn n_directions(&self) -> usize {
        self.drag_n[0].nrows()
    }
    pub fn n_drones(&self) -> usize {
        self.drag_n[0].ncols()
    }
    /// Beaufort number of the reference wind speed (5 for the paper's 9.35 m/s).
    pub fn ref_beaufort(&self) -> i32 {
        wind::beaufort(self.ref_wind_mps)
    }

    /// Per-drone aerodynamic power (W) at the reference wind: `D_{f,d,i} * v_ref + U_{f,i}`.
    pub fn aero_power(&self, formation: usize, direction: usize) -> DVector<f64> {
        let drag = self.drag_n[formation].row(direction).transpose();
        let up = self.upwash_w.row(formation).transpose();
        drag * self.ref_drone_speed_mps + up
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table4_from_table3_and_upwash() {
        let t = FormationTable::paper();
        let table4 = [
            [1858.78, 3235.33, 3237.27],
            [2869.90, 1498.56, 1500.64],
            [1576.44, 1579.35, 1578.85],
            [1337.69, 3121.24, 3131.37],
            [1367.50, 1365.35, 1354.63],
        ];
        for (f, row) in table4.iter().enumerate() {
            for (d, want) in row.iter().enumerate() {
                let avg = t.aero_power(f, d).mean();
                assert!((avg - want).abs() < 0.05, "f{f} d{d}: {avg} vs {want}");
            }
        }
    }

    #[test]
    fn rejects_negative_drag_and_bad_shapes() {
        let e =
            FormationTable::from_flat(1, 1, 2, &[1.0, -1.0], &[0.0, 0.0], 9.35, 15.6).unwrap_err();
        assert!(e.to_string().contains("table.drag"));
        let e = FormationTable::from_flat(1, 1, 2, &[1.0], &[0.0, 0.0], 9.35, 15.6).unwrap_err();
        assert!(e.to_string().contains("expected 2"));
        let e =
            FormationTable::from_flat(1, 1, 65, &[0.0; 65], &[0.0; 65], 9.35, 15.6).unwrap_err();
        assert!(e.to_string().contains("swarm_size"));
    }

    #[test]
    fn rejects_drag_that_gives_infinite_power() {
        for big in [1e308, 1.7e308] {
            let e = FormationTable::from_flat(1, 1, 2, &[1.0, big], &[0.0, 0.0], 9.35, 15.6)
                .unwrap_err();
            assert_eq!(e.arg(), "table.drag");
            assert!(e.to_string().contains("flat index 1"), "{e}");
            assert!(e.to_string().contains("not finite"), "{e}");
        }
        // each power finite, their sum over the swarm not
        let e = FormationTable::from_flat(1, 1, 2, &[1e308, 1e308], &[0.0, 0.0], 9.35, 1.0)
            .unwrap_err();
        assert!(e.to_string().contains("summed over the swarm"), "{e}");
        assert!(FormationTable::from_flat(1, 1, 2, &[1e300, 1.0], &[0.0, 0.0], 9.35, 15.6).is_ok());
    }

    /// The Rust constants equal the Python-side source of truth, `alkouz2020.json`.
    #[test]
    fn paper_table_equals_the_json() {
        let json = include_str!("../../python/sdaas_fast/data/alkouz2020.json");
        let section = |key: &str, end: &str| -> Vec<f64> {
            let a = json.find(key).unwrap_or_else(|| panic!("{key}"));
            let rest = &json[a..];
            let rest = &rest[rest.find("\"values\"").unwrap()..];
            let b = rest.find(end).unwrap_or(rest.len());
            rest[..b]
                .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
                .filter(|w| !w.is_empty() && w.chars().any(|c| c.is_ascii_digit()))
                .map(|w| w.parse().unwrap())
                .collect()
        };
        let t = FormationTable::paper();
        assert_eq!(
            section("\"drag_newton\"", "\"avg_drag_newton_as_printed\""),
            t.drag_flat()
        );
        let up: Vec<f64> = (0..5).map(|f| t.upwash_w[(f, 0)]).collect();
        assert_eq!(section("\"upwash_watt\"", "}"), up);
        assert!(json.contains("\"reference_wind_speed_mps\": 9.35"));
        assert!(json.contains("\"drone_speed_mps\": 15.6"));
        assert!(json.contains("\"swarm_size\": 5"));
        assert_eq!(
            (t.ref_wind_mps, t.ref_drone_speed_mps, t.n_drones()),
            (9.35, 15.6, 5)
        );
        let flat = t.upwash_flat();
        assert_eq!(flat.len(), 25);
        assert!(flat
            .chunks(5)
            .zip(&up)
            .all(|(row, u)| row.iter().all(|x| x == u)));
    }
}
