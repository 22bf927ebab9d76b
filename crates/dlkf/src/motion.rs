//! Gyro bias estimation in motion (beyond the paper): the gravity stage's corrections integrated
//! into the bias estimate (see [`crate::MotionBias`]).

use crate::real::{all_finite, max, min};
use crate::state::BiasState;
use crate::vector::{from_na, to_na};
use crate::{MotionBias, Real};
use nalgebra::Vector3;

impl<T: Real> BiasState<T> {
    /// Learns from one accepted gravity correction, from the predicted gravity `before` to the
    /// corrected `after` (m/s²), `dt` seconds after the previous one: a residual bias `e` turns
    /// the prediction by `−e × x⁻·dt`, which the correction undoes, so `x⁻ × Δx / ‖x⁻‖²` is
    /// `e⊥·dt` on average (rad). That angle over `dt` (the rate `e⊥`), clipped to `±clip` per
    /// axis, times `dt/time_constant` is added to the bias, itself clipped to `±clip` (rad/s;
    /// [`BiasState::set_clipped`]). The rate clip is applied to the cross product (bound
    /// `clip·‖x⁻‖²·dt`), so that one division serves; the change is added to
    /// [`BiasState::moved_in_motion`]. A non-finite result (a degenerate `before`) leaves the
    /// estimate as it was.
    pub(crate) fn learn_in_motion(
        &mut self,
        s: &MotionBias<T>,
        clip: T,
        before: &Vector3<T>,
        after: &Vector3<T>,
        dt: T,
    ) {
        let length_squared = before.norm_squared();
        let bound = clip * length_squared * dt;
        let turn = before
            .cross(&(after - before))
            .map(|v| min(max(v, -bound), bound));
        let old = to_na(self.bias);
        let learned = old + turn * (T::one() / (length_squared * s.time_constant));
        if all_finite(&from_na(&learned)) {
            self.set_clipped(&learned, clip);
            let moved = to_na(self.moved_in_motion) + (to_na(self.bias) - old);
            self.moved_in_motion = from_na(&moved);
        }
    }
}
