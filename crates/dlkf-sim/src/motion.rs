//! Motion profiles: the orientation and the position of the sensor as functions of time.
//!
//! A [`Track`] is three channels (roll/pitch/yaw in degrees, or north/east/down position in
//! metres) given either as sums of analytic functions of time ([`Track::Functions`]) or as a
//! sequence of segments ([`Track::Segments`]: hold, rotate at a rate, move to a target, bump,
//! sinusoid). Every channel is evaluated together with its first and second time derivatives
//! ([`Jet`]), so the body rate, angular acceleration and linear acceleration are exact.

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A value with its first and second time derivatives (unit, unit/s, unit/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Jet {
    /// Value.
    pub v: f64,
    /// First derivative, per second.
    pub d: f64,
    /// Second derivative, per second².
    pub dd: f64,
}

impl Jet {
    fn scale(self, k: f64) -> Self {
        Self {
            v: self.v * k,
            d: self.d * k,
            dd: self.dd * k,
        }
    }
}

impl std::ops::Add for Jet {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            v: self.v + o.v,
            d: self.d + o.d,
            dd: self.dd + o.dd,
        }
    }
}

impl std::iter::Sum for Jet {
    fn sum<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Self::default(), |a, b| a + b)
    }
}

/// Errors in a motion description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MotionError {
    /// A parameter is NaN or infinite.
    #[error("{context}: `{name}` is not finite")]
    NonFinite {
        /// Where (e.g. "attitude segment 3").
        context: String,
        /// The parameter.
        name: &'static str,
    },
    /// Conflicting, missing or out-of-range parameters.
    #[error("{context}: {message}")]
    Invalid {
        /// Where (e.g. "attitude segment 3").
        context: String,
        /// What is wrong.
        message: String,
    },
}

fn invalid(context: &str, message: impl Into<String>) -> MotionError {
    MotionError::Invalid {
        context: context.to_owned(),
        message: message.into(),
    }
}

fn finite(context: &str, name: &'static str, values: &[f64]) -> Result<(), MotionError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(MotionError::NonFinite {
            context: context.to_owned(),
            name,
        })
    }
}

/// One analytic term of a channel, a function of the absolute time t (s). Units: the channel's
/// (degrees for attitude, metres for position).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Term {
    /// A constant `value`.
    Constant {
        /// Value, channel unit.
        value: f64,
    },
    /// A ramp `rate · t`.
    Rate {
        /// Rate, channel unit per second.
        rate: f64,
    },
    /// A parabola `½ acceleration · t²`.
    Acceleration {
        /// Second derivative, channel unit per second².
        acceleration: f64,
    },
    /// A sinusoid `amplitude · sin(ω t + phase)`, with ω = `angular_frequency_rad_s` or
    /// 2π·`frequency_hz` (give exactly one).
    Sine {
        /// Amplitude, channel unit.
        amplitude: f64,
        /// Frequency, Hz.
        #[serde(default)]
        frequency_hz: Option<f64>,
        /// Angular frequency, rad/s.
        #[serde(default)]
        angular_frequency_rad_s: Option<f64>,
        /// Phase, degrees (default 0).
        #[serde(default)]
        phase_deg: f64,
    },
}

impl Term {
    fn omega(frequency_hz: Option<f64>, angular: Option<f64>) -> f64 {
        angular
            .or(frequency_hz.map(|f| 2.0 * PI * f))
            .unwrap_or(0.0)
    }

    fn eval(&self, t: f64) -> Jet {
        match *self {
            Self::Constant { value } => Jet {
                v: value,
                d: 0.0,
                dd: 0.0,
            },
            Self::Rate { rate } => Jet {
                v: rate * t,
                d: rate,
                dd: 0.0,
            },
            Self::Acceleration { acceleration: a } => Jet {
                v: 0.5 * a * t * t,
                d: a * t,
                dd: a,
            },
            Self::Sine {
                amplitude: a,
                frequency_hz,
                angular_frequency_rad_s,
                phase_deg,
            } => {
                let w = Self::omega(frequency_hz, angular_frequency_rad_s);
                let (s, c) = (w * t + phase_deg.to_radians()).sin_cos();
                Jet {
                    v: a * s,
                    d: a * w * c,
                    dd: -a * w * w * s,
                }
            }
        }
    }

    fn validate(&self, context: &str) -> Result<(), MotionError> {
        match *self {
            Self::Constant { value } => finite(context, "value", &[value]),
            Self::Rate { rate } => finite(context, "rate", &[rate]),
            Self::Acceleration { acceleration } => finite(context, "acceleration", &[acceleration]),
            Self::Sine {
                amplitude,
                frequency_hz,
                angular_frequency_rad_s,
                phase_deg,
            } => {
                finite(context, "amplitude", &[amplitude, phase_deg])?;
                match (frequency_hz, angular_frequency_rad_s) {
                    (Some(f), None) | (None, Some(f)) => finite(context, "frequency", &[f]),
                    _ => Err(invalid(
                        context,
                        "a sine needs exactly one of `frequency_hz` and `angular_frequency_rad_s`",
                    )),
                }
            }
        }
    }
}

/// How a segment's change is distributed over its duration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    /// Cycloidal: rate and acceleration zero at both ends; peak rate twice the mean.
    #[default]
    Smooth,
    /// Constant rate (the rate jumps at the ends; angular/linear acceleration there is ignored).
    Linear,
}

/// A full-cycle oscillation superposed on a segment:
/// `amplitude · (sin(2π·cycles·s + phase) − sin(phase))`, s = τ/duration ∈ [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wave {
    /// Amplitude per channel, channel unit.
    pub amplitude: [f64; 3],
    /// Number of cycles over the segment (need not be an integer).
    pub cycles: f64,
    /// Phase per channel, degrees (default 0).
    #[serde(default)]
    pub phase_deg: [f64; 3],
}

/// One segment of a [`Track::Segments`]. The value over the segment (τ ∈ [0, T], s = τ/T) is
/// `start + Δ·p(s) + bump·(1 − cos 2πs)/2 + wave(s)` per channel, with p the [`Profile`].
///
/// `{ duration_s = 5 }` holds; `{ rate = [0, 10, 0], duration_s = 3 }` rotates at a constant rate;
/// `{ to = [0, 40, 0], mean_rate = 10 }` moves to a target (duration = largest |Δ| / mean_rate).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    /// Duration, s. Required unless `mean_rate` is given.
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Absolute target at the end of the segment, channel unit.
    #[serde(default)]
    pub to: Option<[f64; 3]>,
    /// Change over the segment, channel unit.
    #[serde(default)]
    pub change: Option<[f64; 3]>,
    /// Constant rate, channel unit per second (implies the linear profile).
    #[serde(default)]
    pub rate: Option<[f64; 3]>,
    /// Mean rate of the largest change, channel unit per second; sets the duration.
    #[serde(default)]
    pub mean_rate: Option<f64>,
    /// Shape of the change (default smooth).
    #[serde(default)]
    pub profile: Profile,
    /// Peak of a (1 − cos) bump that returns to zero at the end (e.g. a foot lift), channel unit.
    #[serde(default)]
    pub bump: [f64; 3],
    /// Optional oscillation.
    #[serde(default)]
    pub wave: Option<Wave>,
}

/// A segment resolved against its start value: absolute start time, duration, change.
#[derive(Debug, Clone, PartialEq)]
struct ResolvedSegment {
    start_time: f64,
    duration: f64,
    start: [f64; 3],
    change: [f64; 3],
    profile: Profile,
    bump: [f64; 3],
    wave: Option<Wave>,
}

impl Segment {
    fn resolve(
        &self,
        start_time: f64,
        start: [f64; 3],
        context: &str,
    ) -> Result<ResolvedSegment, MotionError> {
        let given = [
            self.to.is_some(),
            self.change.is_some(),
            self.rate.is_some(),
        ];
        if given.iter().filter(|g| **g).count() > 1 {
            return Err(invalid(
                context,
                "give at most one of `to`, `change` and `rate`",
            ));
        }
        let mut change = self.change.unwrap_or([0.0; 3]);
        if let Some(to) = self.to {
            change = [to[0] - start[0], to[1] - start[1], to[2] - start[2]];
        }
        let duration = match (self.duration_s, self.mean_rate) {
            (Some(d), None) => d,
            (None, Some(r)) if self.rate.is_none() => {
                finite(context, "mean_rate", &[r])?;
                if r <= 0.0 {
                    return Err(invalid(context, "`mean_rate` must be > 0"));
                }
                change.iter().fold(0.0f64, |m, c| m.max(c.abs())) / r
            }
            _ => {
                return Err(invalid(
                    context,
                    "give exactly one of `duration_s` and `mean_rate` (with `to` or `change`)",
                ))
            }
        };
        finite(context, "duration_s", &[duration])?;
        if duration < 0.0 {
            return Err(invalid(context, "the duration must be ≥ 0"));
        }
        let mut profile = self.profile;
        if let Some(rate) = self.rate {
            change = rate.map(|r| r * duration);
            profile = Profile::Linear;
        }
        finite(context, "change", &change)?;
        finite(context, "bump", &self.bump)?;
        if let Some(w) = &self.wave {
            finite(
                context,
                "wave",
                &[w.amplitude, w.phase_deg, [w.cycles; 3]].concat(),
            )?;
        }
        Ok(ResolvedSegment {
            start_time,
            duration,
            start,
            change,
            profile,
            bump: self.bump,
            wave: self.wave,
        })
    }
}

impl ResolvedSegment {
    fn end_value(&self) -> [f64; 3] {
        let end = self.duration;
        std::array::from_fn(|i| self.channel(i, end).v)
    }

    /// Channel i at time τ since the segment start.
    fn channel(&self, i: usize, tau: f64) -> Jet {
        if self.duration <= 0.0 {
            return Jet {
                v: self.start[i],
                d: 0.0,
                dd: 0.0,
            };
        }
        let t = self.duration;
        let s = (tau / t).clamp(0.0, 1.0);
        let two_pi = 2.0 * PI;
        let p = match self.profile {
            Profile::Linear => Jet {
                v: s,
                d: 1.0 / t,
                dd: 0.0,
            },
            Profile::Smooth => {
                let (sn, cs) = (two_pi * s).sin_cos();
                Jet {
                    v: s - sn / two_pi,
                    d: (1.0 - cs) / t,
                    dd: two_pi * sn / (t * t),
                }
            }
        };
        let (sn, cs) = (two_pi * s).sin_cos();
        let bump = Jet {
            v: (1.0 - cs) / 2.0,
            d: PI * sn / t,
            dd: two_pi * PI * cs / (t * t),
        };
        let wave = self.wave.map_or(Jet::default(), |w| {
            let k = two_pi * w.cycles / t;
            let ph = w.phase_deg[i].to_radians();
            let (sn, cs) = (k * tau.clamp(0.0, t) + ph).sin_cos();
            let a = w.amplitude[i];
            Jet {
                v: a * (sn - ph.sin()),
                d: a * k * cs,
                dd: -a * k * k * sn,
            }
        });
        Jet {
            v: self.start[i],
            d: 0.0,
            dd: 0.0,
        } + p.scale(self.change[i])
            + bump.scale(self.bump[i])
            + wave
    }
}

/// Three channels of motion: attitude (roll, pitch, yaw in degrees) or position (north, east,
/// down in metres).
///
/// TOML: `{ type = "functions", x = [terms], y = [terms], z = [terms] }` (x/y/z = roll/pitch/yaw
/// or north/east/down) or `{ type = "segments", start = [a, b, c], segments = [...] }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Track {
    /// Each channel is a sum of analytic [`Term`]s of the absolute time.
    Functions {
        /// First channel (roll or north).
        #[serde(default)]
        x: Vec<Term>,
        /// Second channel (pitch or east).
        #[serde(default)]
        y: Vec<Term>,
        /// Third channel (yaw or down).
        #[serde(default)]
        z: Vec<Term>,
    },
    /// Segments one after the other from t = 0; before 0 the start value and after the last
    /// segment its end value are held.
    Segments {
        /// Value at t = 0, channel unit.
        #[serde(default)]
        start: [f64; 3],
        /// The segments in order.
        segments: Vec<Segment>,
    },
}

impl Default for Track {
    fn default() -> Self {
        Self::Functions {
            x: Vec::new(),
            y: Vec::new(),
            z: Vec::new(),
        }
    }
}

/// A [`Track`] checked and ready to evaluate (see [`Track::compile`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CompiledTrack(Compiled);

#[derive(Debug, Clone, PartialEq)]
enum Compiled {
    Functions([Vec<Term>; 3]),
    /// Never empty.
    Segments(Vec<ResolvedSegment>),
}

impl Track {
    /// Checks the parameters and resolves segments into absolute times. `name` labels errors.
    pub fn compile(&self, name: &str) -> Result<CompiledTrack, MotionError> {
        match self {
            Self::Functions { x, y, z } => {
                for (ch, terms) in ["x", "y", "z"].iter().zip([x, y, z]) {
                    for (i, t) in terms.iter().enumerate() {
                        t.validate(&format!("{name} channel {ch} term {i}"))?;
                    }
                }
                Ok(CompiledTrack(Compiled::Functions([
                    x.clone(),
                    y.clone(),
                    z.clone(),
                ])))
            }
            Self::Segments { start, segments } => {
                finite(name, "start", start)?;
                let mut out = Vec::with_capacity(segments.len().max(1));
                let (mut t, mut value) = (0.0, *start);
                for (i, seg) in segments.iter().enumerate() {
                    let r = seg.resolve(t, value, &format!("{name} segment {i}"))?;
                    t += r.duration;
                    value = r.end_value();
                    out.push(r);
                }
                if out.is_empty() {
                    let hold = Segment {
                        duration_s: Some(0.0),
                        ..Segment::default()
                    };
                    out.push(hold.resolve(0.0, *start, name)?);
                }
                Ok(CompiledTrack(Compiled::Segments(out)))
            }
        }
    }
}

impl CompiledTrack {
    /// The three channels at time `t` (s), with derivatives.
    pub fn eval(&self, t: f64) -> [Jet; 3] {
        match &self.0 {
            Compiled::Functions(ch) => {
                std::array::from_fn(|i| ch[i].iter().map(|term| term.eval(t)).sum())
            }
            Compiled::Segments(segments) => {
                // Last segment that has started (the first one before t = 0).
                let idx = segments
                    .partition_point(|s| s.start_time <= t)
                    .saturating_sub(1);
                let seg = &segments[idx];
                let tau = t - seg.start_time;
                let held = tau < 0.0 || tau > seg.duration;
                std::array::from_fn(|i| {
                    let j = seg.channel(i, tau);
                    if held {
                        Jet {
                            v: j.v,
                            d: 0.0,
                            dd: 0.0,
                        }
                    } else {
                        j
                    }
                })
            }
        }
    }

    /// The end time of the last segment (s); 0 for functions.
    pub fn duration(&self) -> f64 {
        match &self.0 {
            Compiled::Functions(_) => 0.0,
            Compiled::Segments(segments) => {
                segments.last().map_or(0.0, |s| s.start_time + s.duration)
            }
        }
    }
}

/// The kinematic state of the sensor at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Orientation body → navigation (C_b^n).
    pub attitude: UnitQuaternion<f64>,
    /// Body angular rate ω (rad/s, body axes), from the Euler-angle derivatives.
    pub rate: Vector3<f64>,
    /// Body angular acceleration ω̇ (rad/s², body axes).
    pub angular_acceleration: Vector3<f64>,
    /// Linear acceleration of the sensor point in the navigation frame (m/s²), including the
    /// lever-arm terms.
    pub acceleration: Vector3<f64>,
}

/// Attitude track (degrees), position track (metres, NED) and the lever arm, compiled.
#[derive(Debug, Clone, PartialEq)]
pub struct CompiledMotion {
    /// Roll, pitch, yaw in degrees.
    pub attitude: CompiledTrack,
    /// Position of the rotation centre, m, navigation axes.
    pub position: CompiledTrack,
    /// Sensor position relative to the rotation centre, m, body axes.
    pub lever_arm: Vector3<f64>,
}

impl CompiledMotion {
    /// The orientation, rates and acceleration at time `t` (s).
    pub fn kinematics(&self, t: f64) -> Kinematics {
        let e = self.attitude.eval(t).map(|j| j.scale(PI / 180.0));
        let attitude = UnitQuaternion::from_euler_angles(e[0].v, e[1].v, e[2].v);
        let (rate, angular_acceleration) = body_rates(&e);
        let p = self.position.eval(t);
        let r = self.lever_arm;
        let lever = angular_acceleration.cross(&r) + rate.cross(&rate.cross(&r));
        let acceleration = Vector3::new(p[0].dd, p[1].dd, p[2].dd) + attitude * lever;
        Kinematics {
            attitude,
            rate,
            angular_acceleration,
            acceleration,
        }
    }

    /// The orientation only (cheaper than [`CompiledMotion::kinematics`]).
    pub fn attitude(&self, t: f64) -> UnitQuaternion<f64> {
        let e = self.attitude.eval(t);
        UnitQuaternion::from_euler_angles(
            e[0].v.to_radians(),
            e[1].v.to_radians(),
            e[2].v.to_radians(),
        )
    }
}

/// Body rate and its derivative from ZYX Euler angles with derivatives (rad, rad/s, rad/s²),
/// method-notes §6.1: p = φ̇ − ψ̇ sθ, q = θ̇ cφ + ψ̇ sφ cθ, r = −θ̇ sφ + ψ̇ cφ cθ.
fn body_rates(e: &[Jet; 3]) -> (Vector3<f64>, Vector3<f64>) {
    let [phi, th, psi] = *e;
    let (sp, cp) = phi.v.sin_cos();
    let (st, ct) = th.v.sin_cos();
    let rate = Vector3::new(
        phi.d - psi.d * st,
        th.d * cp + psi.d * sp * ct,
        -th.d * sp + psi.d * cp * ct,
    );
    let dot = Vector3::new(
        phi.dd - psi.dd * st - psi.d * th.d * ct,
        th.dd * cp - th.d * phi.d * sp + psi.dd * sp * ct + psi.d * phi.d * cp * ct
            - psi.d * th.d * sp * st,
        -th.dd * sp - th.d * phi.d * cp + psi.dd * cp * ct
            - psi.d * phi.d * sp * ct
            - psi.d * th.d * cp * st,
    );
    (rate, dot)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(amplitude: f64, w: f64) -> Term {
        Term::Sine {
            amplitude,
            frequency_hz: None,
            angular_frequency_rad_s: Some(w),
            phase_deg: 0.0,
        }
    }

    #[test]
    fn segments_chain_and_hold() {
        let track = Track::Segments {
            start: [0.0, 10.0, 0.0],
            segments: vec![
                Segment {
                    duration_s: Some(2.0),
                    ..Segment::default()
                },
                Segment {
                    to: Some([0.0, 40.0, 0.0]),
                    mean_rate: Some(10.0),
                    ..Segment::default()
                },
                Segment {
                    rate: Some([0.0, 0.0, 5.0]),
                    duration_s: Some(4.0),
                    ..Segment::default()
                },
            ],
        }
        .compile("attitude")
        .expect("valid");
        assert_eq!(track.duration(), 2.0 + 3.0 + 4.0);
        assert_eq!(track.eval(1.0)[1].v, 10.0);
        let mid = track.eval(3.5)[1];
        assert!((mid.v - 25.0).abs() < 1e-12, "smooth midpoint {mid:?}");
        assert!((mid.d - 20.0).abs() < 1e-12, "peak rate = 2 × mean {mid:?}");
        let end = track.eval(100.0);
        assert!(
            (end[1].v - 40.0).abs() < 1e-12 && (end[2].v - 20.0).abs() < 1e-12,
            "{end:?}"
        );
        assert_eq!(end[2].d, 0.0);
        assert_eq!(track.eval(7.0)[2].d, 5.0);
    }

    #[test]
    fn segment_derivatives_match_finite_differences() {
        let track = Track::Segments {
            start: [1.0, 2.0, 3.0],
            segments: vec![Segment {
                duration_s: Some(2.0),
                change: Some([3.0, -1.0, 0.5]),
                bump: [0.0, 0.0, -0.2],
                wave: Some(Wave {
                    amplitude: [0.5, 0.0, 1.0],
                    cycles: 1.5,
                    phase_deg: [30.0, 0.0, 0.0],
                }),
                ..Segment::default()
            }],
        }
        .compile("t")
        .expect("valid");
        let h = 1e-5;
        for t in [0.3, 0.9, 1.7] {
            let (a, b, c) = (track.eval(t - h), track.eval(t), track.eval(t + h));
            for i in 0..3 {
                assert!(
                    ((c[i].v - a[i].v) / (2.0 * h) - b[i].d).abs() < 1e-6,
                    "d at {t}"
                );
                assert!(
                    ((c[i].d - a[i].d) / (2.0 * h) - b[i].dd).abs() < 1e-5,
                    "dd at {t}"
                );
            }
        }
    }

    #[test]
    fn body_rate_formulas_match_attitude_derivative() {
        let attitude = Track::Functions {
            x: vec![sine(30.0, 0.7)],
            y: vec![sine(50.0, 0.4), Term::Constant { value: 5.0 }],
            z: vec![Term::Rate { rate: 20.0 }, sine(40.0, 1.1)],
        };
        let motion = CompiledMotion {
            attitude: attitude.compile("a").expect("valid"),
            position: Track::default().compile("p").expect("valid"),
            lever_arm: Vector3::zeros(),
        };
        let h = 1e-6;
        for t in [0.5, 2.0, 7.3] {
            let k = motion.kinematics(t);
            // ω from the quaternion derivative: [ω×] ≈ log(C(t−h)ᵀ C(t+h)) / 2h.
            let fd = (motion.attitude(t - h).inverse() * motion.attitude(t + h)).scaled_axis()
                / (2.0 * h);
            assert!(
                (fd - k.rate).norm() < 1e-6,
                "rate at {t}: {fd} vs {}",
                k.rate
            );
            let dfd = (motion.kinematics(t + h).rate - motion.kinematics(t - h).rate) / (2.0 * h);
            assert!((dfd - k.angular_acceleration).norm() < 1e-4, "ω̇ at {t}");
        }
    }

    #[test]
    fn lever_arm_acceleration_is_second_derivative_of_position() {
        let motion = CompiledMotion {
            attitude: Track::Functions {
                x: vec![sine(20.0, 2.0)],
                y: vec![sine(30.0, 3.0)],
                z: vec![sine(60.0, 1.0)],
            }
            .compile("a")
            .expect("valid"),
            position: Track::Functions {
                x: vec![Term::Acceleration { acceleration: 0.5 }],
                y: vec![sine(0.3, 4.0)],
                z: vec![],
            }
            .compile("p")
            .expect("valid"),
            lever_arm: Vector3::new(0.1, -0.05, 0.2),
        };
        let pos = |t: f64| {
            let p = motion.position.eval(t);
            Vector3::new(p[0].v, p[1].v, p[2].v) + motion.attitude(t) * motion.lever_arm
        };
        let h = 1e-4;
        for t in [0.4, 1.3, 2.9] {
            let fd = (pos(t + h) - 2.0 * pos(t) + pos(t - h)) / (h * h);
            let a = motion.kinematics(t).acceleration;
            assert!((fd - a).norm() < 1e-4, "t = {t}: {fd} vs {a}");
        }
    }

    #[test]
    fn invalid_segments_are_rejected() {
        let bad = [
            Segment {
                to: Some([1.0; 3]),
                change: Some([1.0; 3]),
                duration_s: Some(1.0),
                ..Segment::default()
            },
            Segment::default(),
            Segment {
                duration_s: Some(-1.0),
                ..Segment::default()
            },
            Segment {
                to: Some([1.0; 3]),
                mean_rate: Some(0.0),
                ..Segment::default()
            },
            Segment {
                duration_s: Some(f64::NAN),
                ..Segment::default()
            },
        ];
        for seg in bad {
            let t = Track::Segments {
                start: [0.0; 3],
                segments: vec![seg.clone()],
            };
            assert!(t.compile("a").is_err(), "{seg:?} accepted");
        }
        let sine_without_frequency = Term::Sine {
            amplitude: 1.0,
            frequency_hz: None,
            angular_frequency_rad_s: None,
            phase_deg: 0.0,
        };
        let t = Track::Functions {
            x: vec![sine_without_frequency],
            y: vec![],
            z: vec![],
        };
        assert!(t.compile("a").is_err());
    }
}
