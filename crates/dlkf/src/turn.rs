//! The steady-turn detector (beyond the paper, [`SteadyTurn`]): while the sensor turns steadily
//! about a fixed axis, what stays fixed in the body frame is not gravity unless it lies along
//! that axis.

use crate::state::TurnState;
use crate::vector::{from_na, to_na};
use crate::{Real, SteadyTurn};
use nalgebra::Vector3;

impl<T: Real> TurnState<T> {
    /// Feeds the rest detector's new low-passes, the specific force `accel` (m/s²) and the
    /// bias-corrected angular rate `rate` (rad/s), `dt` seconds after the previous ones, with
    /// `cos_axis_change` the cosine of [`SteadyTurn::max_axis_change`]. Returns the unit rotation
    /// axis and the rate's magnitude once the sensor has turned steadily through `min_angle`;
    /// a sample that is not steady starts a new turn at itself.
    pub(crate) fn feed(
        &mut self,
        s: &SteadyTurn<T>,
        cos_axis_change: T,
        accel: &Vector3<T>,
        rate: &Vector3<T>,
        dt: T,
    ) -> Option<(Vector3<T>, T)> {
        let speed = rate.norm();
        let start = to_na(self.start_rate);
        let change = s.max_accel_change;
        let steady = speed >= s.min_rate
            && (accel - to_na(self.start_accel)).norm_squared() < change * change
            && rate.dot(&start) >= cos_axis_change * speed * start.norm();
        if !steady {
            *self = TurnState {
                start_accel: from_na(accel),
                start_rate: from_na(rate),
                angle: T::zero(),
            };
            return None;
        }
        self.angle += speed * dt;
        (self.angle >= s.min_angle).then(|| (rate / speed, speed))
    }
}
