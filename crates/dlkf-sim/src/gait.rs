//! A foot-mounted pedestrian: stance phases (foot at rest) and swing phases (the foot pitches
//! toe-down then toe-up, travels one stride, lifts and turns), compiled into motion segments.

use crate::motion::{MotionError, Segment, Track, Wave};
use serde::{Deserialize, Serialize};

/// A walk: legs of strides, each stride = stance then swing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitSpec {
    /// Standing still at the start, s. Default 5.
    #[serde(default = "five")]
    pub rest_before_s: f64,
    /// Standing still at the end, s. Default 5.
    #[serde(default = "five")]
    pub rest_after_s: f64,
    /// Stance (foot flat and still) per stride, s. Default 0.5.
    #[serde(default = "stance")]
    pub stance_s: f64,
    /// Swing per stride, s. Default 0.45.
    #[serde(default = "swing")]
    pub swing_s: f64,
    /// Horizontal stride length, m. Default 1.3.
    #[serde(default = "stride")]
    pub stride_m: f64,
    /// Peak foot lift during the swing, m. Default 0.12.
    #[serde(default = "lift")]
    pub foot_lift_m: f64,
    /// Pitch amplitude of the swing (one full cycle, toe down first), degrees; peak pitch rate =
    /// 2π·amplitude/swing_s. Default 33 (≈ 460 °/s with the default swing).
    #[serde(default = "pitch")]
    pub swing_pitch_deg: f64,
    /// Heading at the start, degrees. Default 0 (north).
    #[serde(default)]
    pub heading_deg: f64,
    /// Sensor position relative to the foot's rotation point, m, body axes. Default [0.1, 0, 0].
    #[serde(default = "lever")]
    pub lever_arm_m: [f64; 3],
    /// The legs of the walk, in order.
    pub legs: Vec<Leg>,
}

/// A run of identical strides.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Leg {
    /// Number of strides.
    pub strides: u32,
    /// Height gained per stride, m (stairs: e.g. 0.3 for two 0.15 m steps). Default 0.
    #[serde(default)]
    pub rise_m: f64,
    /// Heading change over the whole leg, degrees (a corner: e.g. 180). Default 0.
    #[serde(default)]
    pub turn_deg: f64,
    /// Stride length for this leg, m. Default: the gait's.
    #[serde(default)]
    pub stride_m: Option<f64>,
}

fn five() -> f64 {
    5.0
}
fn stance() -> f64 {
    0.5
}
fn swing() -> f64 {
    0.45
}
fn stride() -> f64 {
    1.3
}
fn lift() -> f64 {
    0.12
}
fn pitch() -> f64 {
    33.0
}
fn lever() -> [f64; 3] {
    [0.1, 0.0, 0.0]
}

fn hold(duration: f64) -> Segment {
    Segment {
        duration_s: Some(duration),
        ..Segment::default()
    }
}

impl GaitSpec {
    /// The most strides a walk may have in all its legs (two motion segments each): about 26
    /// hours of walking with the default stance and swing, far beyond any test record, and a
    /// bound on the memory the compiled motion takes (tens of MB).
    pub const MAX_STRIDES: u64 = 100_000;

    /// The attitude (degrees) and position (m, NED) tracks of this walk, or an error when its
    /// legs have more than [`Self::MAX_STRIDES`] strides in all.
    pub fn tracks(&self) -> Result<(Track, Track), MotionError> {
        if self.strides() > Self::MAX_STRIDES {
            return Err(MotionError::Invalid {
                context: "gait".into(),
                message: format!(
                    "{} strides in all; at most {} are supported",
                    self.strides(),
                    Self::MAX_STRIDES
                ),
            });
        }
        let mut attitude = vec![hold(self.rest_before_s)];
        let mut position = vec![hold(self.rest_before_s)];
        let mut heading = self.heading_deg;
        for leg in &self.legs {
            let turn = if leg.strides == 0 {
                0.0
            } else {
                leg.turn_deg / f64::from(leg.strides)
            };
            let length = leg.stride_m.unwrap_or(self.stride_m);
            for _ in 0..leg.strides {
                attitude.push(hold(self.stance_s));
                position.push(hold(self.stance_s));
                attitude.push(Segment {
                    duration_s: Some(self.swing_s),
                    change: Some([0.0, 0.0, turn]),
                    wave: Some(Wave {
                        amplitude: [0.0, -self.swing_pitch_deg, 0.0],
                        cycles: 1.0,
                        phase_deg: [0.0; 3],
                    }),
                    ..Segment::default()
                });
                let chord = (heading + turn / 2.0).to_radians();
                position.push(Segment {
                    duration_s: Some(self.swing_s),
                    change: Some([length * chord.cos(), length * chord.sin(), -leg.rise_m]),
                    bump: [0.0, 0.0, -self.foot_lift_m],
                    ..Segment::default()
                });
                heading += turn;
            }
        }
        attitude.push(hold(self.rest_after_s));
        position.push(hold(self.rest_after_s));
        Ok((
            Track::Segments {
                start: [0.0, 0.0, self.heading_deg],
                segments: attitude,
            },
            Track::Segments {
                start: [0.0; 3],
                segments: position,
            },
        ))
    }

    /// The number of strides in all legs.
    pub fn strides(&self) -> u64 {
        self.legs.iter().map(|l| u64::from(l.strides)).sum()
    }

    /// Total duration, s.
    pub fn duration_s(&self) -> f64 {
        let strides = self.strides() as f64;
        self.rest_before_s + self.rest_after_s + strides * (self.stance_s + self.swing_s)
    }
}
