//! Wind speed classes and the factor that scales the aerodynamic power with wind speed.
//!
//! The formation table is measured at one reference wind speed (the paper: Beaufort 5,
//! 9.35 m/s). The whole aerodynamic term (drag and upwash/downwash) is multiplied by `s(w)`.

use crate::error::CoreError;

/// Wind at or above this speed (m/s) is unsafe: such a service is never selected.
pub const UNSAFE_WIND_MPS: f64 = 13.8;

/// Lower bounds (m/s) of Beaufort classes 1..=6, half-open intervals `[lo_B, lo_{B+1})`:
/// 0 `[0, 0.5)`, 1 `[0.5, 1.6)`, 2 `[1.6, 3.4)`, 3 `[3.4, 5.5)`, 4 `[5.5, 8.0)`,
/// 5 `[8.0, 10.8)`, 6 `[10.8, 13.8)`. The paper's table, without gaps.
pub const BEAUFORT_LOWER_MPS: [f64; 6] = [0.5, 1.6, 3.4, 5.5, 8.0, 10.8];

/// How the aerodynamic power scales with wind speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scaling {
    /// The paper's rule: the term doubles per Beaufort number, `s = 2^(B - B_ref)`. For the
    /// "minimal" classes 0 and 1 the same halving is continued (B1 = 1/16, B0 = 1/32 of B5).
    Paper,
    /// Physical and continuous: `s = (w / w_ref)^2`.
    Quadratic,
}

impl Scaling {
    /// `"paper"` or `"quadratic"` (the argument `wind_scaling`).
    pub fn parse(name: &str) -> Result<Scaling, CoreError> {
        match name {
            "paper" => Ok(Scaling::Paper),
            "quadratic" => Ok(Scaling::Quadratic),
            _ => Err(CoreError::BadOption {
                arg: "wind_scaling",
                expected: "'paper' or 'quadratic'",
                got: name.to_string(),
            }),
        }
    }

    /// The option's name, as [`Scaling::parse`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            Scaling::Paper => "paper",
            Scaling::Quadratic => "quadratic",
        }
    }
}

/// Beaufort number (0..=6) of a wind speed in m/s. Speeds at or above 10.8 m/s are class 6 here;
/// whether they are safe is a separate test against [`UNSAFE_WIND_MPS`].
#[inline]
pub fn beaufort(wind_mps: f64) -> i32 {
    BEAUFORT_LOWER_MPS
        .iter()
        .map(|lo| (wind_mps >= *lo) as i32)
        .sum()
}

/// A wind speed `wind_mps` (argument `arg`) checked: finite and >= 0 (m/s).
pub fn check_wind(arg: &'static str, wind_mps: f64) -> Result<f64, CoreError> {
    if wind_mps.is_finite() && wind_mps >= 0.0 {
        Ok(wind_mps)
    } else {
        Err(crate::error::bad_param(
            arg,
            format!("= {wind_mps}: wind speeds must be finite and >= 0 (m/s)"),
        ))
    }
}

/// [`beaufort`] of a checked wind speed: NaN, infinite or negative speeds are errors about the
/// argument `wind_mps` (the unchecked [`beaufort`] would put NaN in class 0).
pub fn beaufort_checked(wind_mps: f64) -> Result<i32, CoreError> {
    Ok(beaufort(check_wind("wind_mps", wind_mps)?))
}

/// The factor `s(w)` for wind speed `wind_mps`, given the table's reference wind speed and its
/// Beaufort number.
#[inline]
pub fn factor(scaling: Scaling, wind_mps: f64, ref_wind_mps: f64, ref_beaufort: i32) -> f64 {
    match scaling {
        Scaling::Paper => 2.0f64.powi(beaufort(wind_mps) - ref_beaufort),
        Scaling::Quadratic => {
            let r = wind_mps / ref_wind_mps;
            r * r
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_are_half_open_without_gaps() {
        assert_eq!(beaufort(0.0), 0);
        assert_eq!(beaufort(0.49), 0);
        assert_eq!(beaufort(0.5), 1);
        assert_eq!(beaufort(1.55), 1);
        assert_eq!(beaufort(1.6), 2);
        assert_eq!(beaufort(3.35), 2);
        assert_eq!(beaufort(5.5), 4);
        assert_eq!(beaufort(9.35), 5);
        assert_eq!(beaufort(10.75), 5);
        assert_eq!(beaufort(10.8), 6);
        assert_eq!(beaufort(13.79), 6);
    }

    #[test]
    fn checked_beaufort_refuses_nan_negative_and_inf() {
        assert_eq!(beaufort_checked(9.35).unwrap(), 5);
        assert_eq!(beaufort_checked(0.0).unwrap(), 0);
        for w in [f64::NAN, -1.0, f64::INFINITY, -0.5] {
            let e = beaufort_checked(w).unwrap_err();
            assert_eq!(e.arg(), "wind_mps");
            assert!(e.to_string().contains("must be finite and >= 0"), "{e}");
        }
    }

    #[test]
    fn paper_factor_doubles_per_class() {
        let f = |w| factor(Scaling::Paper, w, 9.35, 5);
        assert_eq!(f(9.35), 1.0);
        assert_eq!(f(12.0), 2.0);
        assert_eq!(f(6.0), 0.5);
        assert_eq!(f(4.0), 0.25);
        assert_eq!(f(2.0), 0.125);
        assert_eq!(f(1.0), 0.0625);
        assert_eq!(f(0.0), 0.03125);
    }

    #[test]
    fn quadratic_factor_is_one_at_reference() {
        assert_eq!(factor(Scaling::Quadratic, 9.35, 9.35, 5), 1.0);
        assert!((factor(Scaling::Quadratic, 4.675, 9.35, 5) - 0.25).abs() < 1e-15);
    }
}
