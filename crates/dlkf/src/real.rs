//! The scalar type the filter is generic over (`f32` for a Cortex-M4F, `f64` on a PC).

/// A floating-point scalar: `f32` or `f64`.
///
/// The trait is sealed: it is implemented for exactly those two types, whose arithmetic and
/// elementary functions (through `libm` in `no_std`) nalgebra provides.
pub trait Real: nalgebra::RealField + Copy + Default + sealed::Sealed {
    /// Converts an `f64` constant to this type (rounding to nearest for `f32`).
    fn lit(x: f64) -> Self;
    /// Converts this value to `f64` exactly.
    fn to_f64(self) -> f64;
    /// The smallest positive normal value (`f32::MIN_POSITIVE`, `f64::MIN_POSITIVE`).
    const MIN_POSITIVE: Self;
    /// The largest finite value (`f32::MAX`, `f64::MAX`).
    const MAX: Self;
    /// The variance a stage's time update adds to each diagonal entry of its covariance, in
    /// units of the trace of its process noise `Q`, so that the rounding of `ΦPΦᵀ` cannot
    /// random-walk the variance along the stage's vector (which gets no process noise) below
    /// zero: `Some(30·ε)` = 3.6e-6 for `f32`, where that took 2,600–170,000 steps at 100 Hz with
    /// a quiet sensor; `None` for `f64`, where 2·10⁷ steps with `accel_noise_std` = 1e-5 m/s²
    /// kept a valid state (`examples/f32_quiet_accelerometer.rs`; `VectorKf::predicted` in
    /// `stage.rs`).
    const COVARIANCE_FLOOR: Option<Self>;
}

impl Real for f32 {
    const MIN_POSITIVE: Self = f32::MIN_POSITIVE;
    const MAX: Self = f32::MAX;
    const COVARIANCE_FLOOR: Option<Self> = Some(30.0 * f32::EPSILON);
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

impl Real for f64 {
    const MIN_POSITIVE: Self = f64::MIN_POSITIVE;
    const MAX: Self = f64::MAX;
    const COVARIANCE_FLOOR: Option<Self> = None;
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self
    }
}

/// The smaller of `a` and `b`; `b` when `a` is NaN, as with `f32::min`, for a `b` that is not NaN
/// (wherever the filter uses it, `b` is a number, or a NaN `b` leaves the result unused: in
/// Shepperd's method the trace is then NaN too). On 32-bit Arm one comparison ([`smaller`]):
/// there `f32::min` is a call into `libm` (`fminf`; a Cortex-M4F has no minimum instruction).
/// Elsewhere `T::min`: on x86-64 the comparison made the update slower (docs/speed.md).
#[inline(always)]
pub(crate) fn min<T: Real>(a: T, b: T) -> T {
    if cfg!(target_arch = "arm") {
        smaller(a, b)
    } else {
        a.min(b)
    }
}

/// The larger of `a` and `b`; `b` when `a` is NaN (see [`min`]).
#[inline(always)]
pub(crate) fn max<T: Real>(a: T, b: T) -> T {
    if cfg!(target_arch = "arm") {
        larger(a, b)
    } else {
        a.max(b)
    }
}

/// [`min`] by one comparison.
#[inline(always)]
fn smaller<T: Real>(a: T, b: T) -> T {
    if a < b {
        a
    } else {
        b
    }
}

/// [`max`] by one comparison.
#[inline(always)]
fn larger<T: Real>(a: T, b: T) -> T {
    if a > b {
        a
    } else {
        b
    }
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// The filter's own check of values it computed: `true` when every component is finite (neither
/// NaN nor infinite) and their sum does not overflow, without branches: a NaN or an infinity makes
/// the sum NaN or infinite, and `s·0` is 0 exactly for a finite sum `s`. (Values near the largest
/// float count as not finite; the inputs are bounded far below that by [`checked_vector`].)
///
/// The sum is taken in four interleaved partial sums, so that the check of a 9-vector waits for
/// four additions rather than nine (the filter's speed is bound by such chains).
#[inline(always)]
pub(crate) fn all_finite<T: Real, const N: usize>(v: &[T; N]) -> bool {
    let mut partial = [T::zero(); 4];
    for (i, x) in v.iter().enumerate() {
        partial[i % 4] = if i < 4 { *x } else { partial[i % 4] + *x };
    }
    let sum = (partial[0] + partial[1]) + (partial[2] + partial[3]);
    sum * T::zero() == T::zero()
}

/// A gyro sample and time step checked to be finite (with a finite squared norm), `dt > 0` and
/// the rate at most `max_rate` (rad/s, [`crate::Settings::gyro_max_rate`]), as an nalgebra vector.
pub(crate) fn checked_gyro<T: Real>(
    gyro: &[T; 3],
    dt: T,
    max_rate: Option<T>,
) -> Result<nalgebra::Vector3<T>, crate::Rejection> {
    let w = nalgebra::Vector3::new(gyro[0], gyro[1], gyro[2]);
    let rate_squared = w.norm_squared();
    if !rate_squared.is_finite() {
        return Err(crate::Rejection::NonFinite);
    }
    if !(dt.is_finite() && dt > T::zero()) {
        return Err(crate::Rejection::InvalidDt);
    }
    if max_rate.is_some_and(|max| rate_squared > max * max) {
        return Err(crate::Rejection::GyroRange);
    }
    Ok(w)
}

/// A measurement vector checked to have a finite squared norm of at least the smallest normal
/// float (so that the squares and products of the filter neither overflow nor vanish), as an
/// nalgebra vector.
pub(crate) fn checked_vector<T: Real>(
    v: &[T; 3],
) -> Result<nalgebra::Vector3<T>, crate::Rejection> {
    let v = nalgebra::Vector3::new(v[0], v[1], v[2]);
    let n2 = v.norm_squared();
    if !n2.is_finite() {
        Err(crate::Rejection::NonFinite)
    } else if n2 >= T::MIN_POSITIVE {
        Ok(v)
    } else {
        Err(crate::Rejection::ZeroNorm)
    }
}

/// Whether a vector whose squared length is `norm_squared` is within half of `length` of it
/// (`length/2 ≤ ‖v‖ ≤ 3·length/2`), tested on the squares: no square root.
#[inline(always)]
pub(crate) fn near_length<T: Real>(norm_squared: T, length: T) -> bool {
    let l2 = length * length;
    norm_squared >= l2 * T::lit(0.25) && norm_squared <= l2 * T::lit(2.25)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_length_is_within_half_of_the_length() {
        // squared lengths against a length of 2: from 1 to 3 inclusive
        for (norm_squared, near) in [(0.99, false), (1.0, true), (4.0, true), (9.0, true)] {
            assert_eq!(near_length(norm_squared, 2.0_f64), near, "{norm_squared}");
        }
        assert!(!near_length(9.01, 2.0_f64) && !near_length(0.0, 2.0_f64));
    }

    #[test]
    fn min_and_max_agree_with_the_float_methods() {
        let values = [
            -2.5,
            -0.0,
            0.0,
            1.0,
            3.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let same = |x: f64, y: f64| x == y || x.is_nan() && y.is_nan();
        // every second operand is a number, as wherever the filter uses them
        for a in values {
            for b in values.into_iter().filter(|b| !b.is_nan()) {
                for (by_comparison, method) in [
                    (smaller(a, b), a.min(b)),
                    (larger(a, b), a.max(b)),
                    (min(a, b), a.min(b)),
                    (max(a, b), a.max(b)),
                ] {
                    assert!(same(by_comparison, method), "{a} {b}");
                }
            }
        }
        assert_eq!((smaller(1.0f32, 2.0), larger(f32::NAN, -1.0)), (1.0, -1.0));
    }
}
