//! The local geomagnetic field and time-windowed magnetic disturbances.

use nalgebra::{Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// An invalid magnetic parameter (the message names it).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("magnetic: {0}")]
pub struct MagneticError(pub String);

/// The magnetic environment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MagneticSpec {
    /// Total field intensity ‖h‖, µT. Default 50.
    #[serde(default = "default_field")]
    pub field_ut: f64,
    /// Inclination (dip) I, degrees, positive down. Default 45 (Wuhan ≈ 45°).
    #[serde(default = "default_inclination")]
    pub inclination_deg: f64,
    /// Declination D, degrees, east positive. Default 0 (magnetic = true north).
    #[serde(default)]
    pub declination_deg: f64,
    /// Disturbances, applied in the order given.
    #[serde(default)]
    pub disturbances: Vec<Disturbance>,
}

fn default_field() -> f64 {
    50.0
}

fn default_inclination() -> f64 {
    45.0
}

impl Default for MagneticSpec {
    fn default() -> Self {
        Self {
            field_ut: 50.0,
            inclination_deg: 45.0,
            declination_deg: 0.0,
            disturbances: Vec::new(),
        }
    }
}

/// The time window of a disturbance: off before `start_s`, raised-cosine ramp of `ramp_s` up to
/// full strength, full until `end_s − ramp_s`, ramp down to off at `end_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Window {
    /// Start, s.
    pub start_s: f64,
    /// End, s (> start).
    pub end_s: f64,
    /// Ramp duration at each end, s (0 = abrupt). Default 0.
    #[serde(default)]
    pub ramp_s: f64,
}

impl Window {
    /// Strength in [0, 1] at time `t` (s).
    pub fn weight(&self, t: f64) -> f64 {
        if t < self.start_s || t > self.end_s {
            return 0.0;
        }
        let edge = (t - self.start_s).min(self.end_s - t);
        if self.ramp_s <= 0.0 || edge >= self.ramp_s {
            1.0
        } else {
            0.5 * (1.0 - (PI * edge / self.ramp_s).cos())
        }
    }

    fn validate(&self) -> Result<(), String> {
        let ok = [self.start_s, self.end_s, self.ramp_s]
            .iter()
            .all(|v| v.is_finite())
            && self.end_s > self.start_s
            && self.ramp_s >= 0.0
            && 2.0 * self.ramp_s <= self.end_s - self.start_s;
        ok.then_some(()).ok_or_else(|| {
            "needs finite start_s < end_s and 0 ≤ 2·ramp_s ≤ end_s − start_s".to_owned()
        })
    }
}

/// A magnetic disturbance active during a [`Window`].
///
/// TOML: `{ type = "external", start_s = 40, end_s = 60, ramp_s = 2, field_ut = [15, -10, 20] }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Disturbance {
    /// An external anomaly added to the field in the navigation frame (a nearby iron object the
    /// sensor moves past): changes norm and direction.
    External {
        /// Window start, s.
        start_s: f64,
        /// Window end, s.
        end_s: f64,
        /// Ramp, s.
        #[serde(default)]
        ramp_s: f64,
        /// Added field at full strength, µT, NED.
        field_ut: [f64; 3],
    },
    /// A field fixed to the body (a transient hard iron, e.g. a motor current), µT, body axes.
    Body {
        /// Window start, s.
        start_s: f64,
        /// Window end, s.
        end_s: f64,
        /// Ramp, s.
        #[serde(default)]
        ramp_s: f64,
        /// Added field at full strength, µT, body axes.
        field_ut: [f64; 3],
    },
    /// Turns the navigation-frame field about `axis` by `angle_deg` (times the window weight),
    /// keeping its norm: invisible to a norm gate.
    Rotation {
        /// Window start, s.
        start_s: f64,
        /// Window end, s.
        end_s: f64,
        /// Ramp, s.
        #[serde(default)]
        ramp_s: f64,
        /// Rotation axis, NED (any non-zero length).
        axis: [f64; 3],
        /// Rotation angle at full strength, degrees.
        angle_deg: f64,
    },
}

impl Disturbance {
    fn window(&self) -> Window {
        match *self {
            Self::External {
                start_s,
                end_s,
                ramp_s,
                ..
            }
            | Self::Body {
                start_s,
                end_s,
                ramp_s,
                ..
            }
            | Self::Rotation {
                start_s,
                end_s,
                ramp_s,
                ..
            } => Window {
                start_s,
                end_s,
                ramp_s,
            },
        }
    }
}

impl MagneticSpec {
    /// The undisturbed field m^n = B [cos I cos D, cos I sin D, sin I] (µT, NED).
    pub fn field_ned(&self) -> Vector3<f64> {
        let (si, ci) = self.inclination_deg.to_radians().sin_cos();
        let (sd, cd) = self.declination_deg.to_radians().sin_cos();
        self.field_ut * Vector3::new(ci * cd, ci * sd, si)
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), MagneticError> {
        let base = [self.field_ut, self.inclination_deg, self.declination_deg];
        if !base.iter().all(|v| v.is_finite())
            || self.field_ut < 0.0
            || self.inclination_deg.abs() > 90.0
        {
            return Err(MagneticError(
                "field_ut, inclination_deg and declination_deg must be finite, field_ut ≥ 0 and inclination_deg within ±90".into(),
            ));
        }
        for (i, d) in self.disturbances.iter().enumerate() {
            let context = |m: String| MagneticError(format!("disturbance {i}: {m}"));
            d.window().validate().map_err(context)?;
            let values: Vec<f64> = match *d {
                Disturbance::External { field_ut, .. } | Disturbance::Body { field_ut, .. } => {
                    field_ut.to_vec()
                }
                Disturbance::Rotation {
                    axis, angle_deg, ..
                } => {
                    if Vector3::from(axis).norm() == 0.0 {
                        return Err(context("the rotation axis must be non-zero".into()));
                    }
                    vec![axis[0], axis[1], axis[2], angle_deg]
                }
            };
            if !values.iter().all(|v| v.is_finite()) {
                return Err(context("parameters must be finite".into()));
            }
        }
        Ok(())
    }

    /// The field the magnetometer sees in body axes at time `t` (µT) for the attitude C_b^n:
    /// `m^b = C_n^b (R(t) m^n + Σ w d^n) + Σ w d^b`.
    pub fn body_field(&self, t: f64, attitude: &UnitQuaternion<f64>) -> Vector3<f64> {
        let mut nav = self.field_ned();
        let mut body = Vector3::zeros();
        for d in &self.disturbances {
            let w = d.window().weight(t);
            if w == 0.0 {
                continue;
            }
            match *d {
                Disturbance::External { field_ut, .. } => nav += w * Vector3::from(field_ut),
                Disturbance::Body { field_ut, .. } => body += w * Vector3::from(field_ut),
                Disturbance::Rotation {
                    axis, angle_deg, ..
                } => {
                    let axis = Unit::new_normalize(Vector3::from(axis));
                    nav = UnitQuaternion::from_axis_angle(&axis, w * angle_deg.to_radians()) * nav;
                }
            }
        }
        attitude.inverse() * nav + body
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_inclination_beyond_90_degrees_is_refused() {
        for (inclination_deg, ok) in [(90.0, true), (-90.0, true), (90.5, false), (-100.0, false)] {
            let m = MagneticSpec {
                inclination_deg,
                ..MagneticSpec::default()
            };
            assert_eq!(m.validate().is_ok(), ok, "{inclination_deg}");
        }
    }

    #[test]
    fn field_components_from_inclination_and_declination() {
        let m = MagneticSpec {
            field_ut: 50.0,
            inclination_deg: 60.0,
            declination_deg: 90.0,
            ..MagneticSpec::default()
        };
        let f = m.field_ned();
        assert!(
            (f - Vector3::new(0.0, 25.0, 50.0 * 60f64.to_radians().sin())).norm() < 1e-12,
            "{f}"
        );
    }

    #[test]
    fn rotation_disturbance_keeps_the_norm_and_turns_the_field() {
        let m = MagneticSpec {
            disturbances: vec![Disturbance::Rotation {
                start_s: 1.0,
                end_s: 5.0,
                ramp_s: 1.0,
                axis: [0.0, 0.0, 1.0],
                angle_deg: 40.0,
            }],
            ..MagneticSpec::default()
        };
        let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
        let clean = m.body_field(0.0, &q);
        for t in [1.5, 3.0, 4.2] {
            let f = m.body_field(t, &q);
            assert!((f.norm() - 50.0).abs() < 1e-12);
            // Turning a 45°-dip field by α about the vertical moves it by 2·asin(cos 45° · sin(α/2)).
            let alpha = 40f64.to_radians()
                * Window {
                    start_s: 1.0,
                    end_s: 5.0,
                    ramp_s: 1.0,
                }
                .weight(t);
            let expected = 2.0 * (45f64.to_radians().cos() * (alpha / 2.0).sin()).asin();
            assert!(
                (f.angle(&clean) - expected).abs() < 1e-9,
                "t = {t}: {} vs {expected}",
                f.angle(&clean)
            );
            assert!(alpha > 0.0);
        }
        assert_eq!(m.body_field(6.0, &q), clean);
    }

    #[test]
    fn external_and_body_disturbances_add_in_their_frames() {
        let m = MagneticSpec {
            disturbances: vec![
                Disturbance::External {
                    start_s: 0.0,
                    end_s: 2.0,
                    ramp_s: 0.0,
                    field_ut: [10.0, 0.0, 0.0],
                },
                Disturbance::Body {
                    start_s: 0.0,
                    end_s: 2.0,
                    ramp_s: 0.0,
                    field_ut: [0.0, 5.0, 0.0],
                },
            ],
            ..MagneticSpec::default()
        };
        let q = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let f = m.body_field(1.0, &q);
        let expected = q.inverse() * (m.field_ned() + Vector3::new(10.0, 0.0, 0.0))
            + Vector3::new(0.0, 5.0, 0.0);
        assert!((f - expected).norm() < 1e-12);
        assert!(m.validate().is_ok());
        let bad = MagneticSpec {
            disturbances: vec![Disturbance::Body {
                start_s: 2.0,
                end_s: 1.0,
                ramp_s: 0.0,
                field_ut: [0.0; 3],
            }],
            ..MagneticSpec::default()
        };
        assert!(bad.validate().is_err());
    }
}
