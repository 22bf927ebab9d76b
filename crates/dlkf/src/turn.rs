//! The steady-turn detector (beyond the paper, [`SteadyTurn`]): while the sensor turns steadily
//! about a fixed axis, what stays fixed in the body frame is not gravity unless it lies along
//! that axis.

use crate::real::min;
use crate::state::TurnState;
use crate::vector::{from_na, to_na};
use crate::{Real, SteadyTurn};
use nalgebra::Vector3;

impl<T: Real> TurnState<T> {
    /// Feeds the rest detector's new low-passes (time constant `tau`, s), the specific force
    /// `accel` (m/s²) and the bias-corrected angular rate `rate` (rad/s), `dt` seconds after the
    /// previous ones, with `cos_axis_change` the cosine of [`SteadyTurn::max_axis_change`]. A
    /// component across the axis that turns with the sensor (gravity, if the axis is not vertical)
    /// reaches the low-passed accelerometer shrunk by `1/√(1 + (‖ω‖τ)²)`, so its change is scaled
    /// back by that factor before it is compared with `max_accel_change`. Returns the unit rotation
    /// axis and the rate's magnitude once the sensor has turned steadily through `min_angle`
    /// (the angle is counted up to there); a sample that is not steady starts a new turn at
    /// itself.
    pub(crate) fn feed(
        &mut self,
        s: &SteadyTurn<T>,
        cos_axis_change: T,
        accel: &Vector3<T>,
        rate: &Vector3<T>,
        dt: T,
        tau: T,
    ) -> Option<(Vector3<T>, T)> {
        // squared, so that only a steady turn takes a root
        let speed_squared = rate.norm_squared();
        let start = to_na(self.start_rate);
        let (change, along) = (s.max_accel_change, rate.dot(&start));
        let (cos_squared, min_squared) =
            (cos_axis_change * cos_axis_change, s.min_rate * s.min_rate);
        let shrink = T::one() + speed_squared * tau * tau;
        let steady = speed_squared >= min_squared
            && start.norm_squared() >= min_squared // (a zero start would pass any axis)
            && (accel - to_na(self.start_accel)).norm_squared() * shrink < change * change
            && along >= T::zero()
            && along * along >= cos_squared * speed_squared * start.norm_squared();
        if !steady {
            *self = TurnState {
                start_accel: from_na(accel),
                start_rate: from_na(rate),
                angle: T::zero(),
            };
            return None;
        }
        let speed = speed_squared.sqrt();
        // counted up to `min_angle` only, so that it stays finite whatever the time step
        self.angle = min(self.angle + speed * dt, s.min_angle);
        self.is_steady(s).then(|| (rate / speed, speed))
    }

    /// Whether the sensor has turned steadily through `min_angle`.
    pub(crate) fn is_steady(&self, s: &SteadyTurn<T>) -> bool {
        self.angle >= s.min_angle
    }
}
