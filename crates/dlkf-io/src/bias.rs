//! A constant gyro bias in the unit check's integrations, to first order. Both checks of
//! [`crate::UnitCheck`] compare the readings as given with other readings (units, axis maps),
//! and an ordinary bias (2–5 °/s) turns a window's integrated orientation by 10–25°, which some
//! wrong axis map can undo better than the readings as given do: it moves the bias onto an axis
//! that the motion does not turn about (a swing about `x` with a bias about `y`: the map that
//! swaps `y` and `z`). So the readings as given are fitted with a bias too.
//!
//! A bias `β` (rad/s, body axes) turns the integrated orientation `R̂_k` (body → window start)
//! away from the truth `R_k` by `ψ_k = A_k β` to first order, with `A_k = ∫₀^{t_k} R̂ dt` (s):
//! `R_k = (I − [ψ_k×]) R̂_k`. A vector `x` fixed in the window's frame (gravity, the Earth's
//! field) is read as `v_k = R_kᵀ x`, so `R̂_k v_k = x + ψ_k × x = x − [x×] A_k β`: linear in
//! `β` once `x` in the cross product is replaced by its fit without a bias, `x₀`. Sums over a
//! window's readings (`Σ A`, `Σ a_i a_jᵀ` of the rows of `A`, `Σ Aᵀ(e_i × R̂v)`, and for the
//! magnetometer's hard iron `Σ R̂ᵀ[e_i×]A`) make the least squares one small solve, with no
//! second pass over the readings. The linearisation holds while `A_k β` is small:
//! [`crate::units_check::WINDOW_DURATION`] keeps a window short.
//!
//! - **Magnetometer** ([`crate::magnetometer`]): the field and the hard iron per window, and one
//!   bias for the recording (each window's explained scatter is quadratic in it), or one per
//!   window where the recording's comes out above 5 °/s.
//! - **Accelerometer**: one bias for the whole recording, at most 11.5 °/s. A bias fitted per
//!   window absorbed real mistakes: a mistake's turn that grows steadily over a window (a slow
//!   rotation, a gyro axis negated or swapped) reads as a bias there, but changes from window
//!   to window with the motion, where a real bias does not. Each window's resultant `|Σ R̂f|`
//!   grows, to first order, by `n·δ / (2|Σ R̂f|)` where `δ = 2mᵀβ − βᵀHβ` is the fall of its
//!   readings' scatter about their mean, so the sum over the windows grows by
//!   `m̃ᵀβ − βᵀH̃β/2` (`m̃`, `H̃`: the windows' `m` and `H` weighted by `n/|Σ R̂f|`), from sums
//!   kept in constant memory.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// The largest gyro bias the model fits, rad/s (11.5 °/s): beyond the zero-rate offsets of
/// consumer MEMS gyros (an MPU-9250 is specified to ±5 °/s), and short of what a unit mistake
/// on a steady turn looks like (a sensor tumbling at a constant 0.55 rad/s with its gyro in
/// rad/s read as °/s reads as if with a bias of 0.54 rad/s). On a turn at a constant rate `ω`,
/// any mistake that changes the rate by at most this much (an axis map `P` with
/// `|Pω − ω| ≤ 0.2 rad/s`) is exactly a bias, and is not flagged. Only the readings as given
/// are fitted: the reading that undoes a mistake still carries the recording's real bias.
/// The bias is `H̃⁻¹m̃` shortened to this length, not the best bias of this length.
pub(crate) const MAX_BIAS: f64 = 0.2;

/// The bias fitted over a whole recording, from the terms of its windows: each window's
/// resultant `|Σ R̂f|` grows, to first order in the fall of its scatter `δ = 2mᵀβ − βᵀHβ`
/// ([`BiasSums::gravity_terms`]), by `n·δ / (2|Σ R̂f|)`, so the sum over the windows grows by
/// `m̃ᵀβ − βᵀH̃β/2` with `m̃`, `H̃` the windows' `m` and `H` weighted by `n / |Σ R̂f|`: at most
/// by `m̃ᵀH̃⁻¹m̃ / 2`, for one bias common to all windows (a real bias changes slowly; a
/// mistake's turn, which a bias per window could mimic, changes with the motion).
#[derive(Clone, Copy, Debug)]
pub(crate) struct RecordingBias {
    /// `m̃`, `H̃`.
    moment: Vector3<f64>,
    curvature: Matrix3<f64>,
}

impl RecordingBias {
    pub(crate) const EMPTY: Self = Self {
        moment: Vector3::new(0.0, 0.0, 0.0),
        curvature: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// Adds a window of `n` readings whose rotated sum is `rotated`, with the bias sums `sums`.
    pub(crate) fn add(&mut self, sums: &BiasSums, n: f64, rotated: [f64; 3]) {
        let (moment, curvature) = sums.gravity_terms(n, rotated);
        let weight = n / Vector3::from(rotated).norm();
        let terms = moment.iter().chain(curvature.iter());
        // finite for a window with readings whose rotated sum is not zero
        if weight.is_finite() && terms.into_iter().all(|x| x.is_finite()) {
            self.moment += moment * weight;
            self.curvature += curvature * weight;
        }
    }

    /// How much the windows' resultants grow by with the bias `β = H̃⁻¹m̃` that makes them grow
    /// most, or with `β` shortened to [`MAX_BIAS`] (`H̃` regularised by `10⁻¹⁰` of its largest
    /// diagonal entry); 0 where `H̃` is singular.
    pub(crate) fn gain(&self) -> f64 {
        let Some(beta) = best_bias(&self.curvature, &self.moment) else {
            return 0.0;
        };
        let beta = beta * f64::min(1.0, MAX_BIAS / beta.norm());
        let gain = self.moment.dot(&beta) - 0.5 * beta.dot(&(self.curvature * beta));
        if gain.is_finite() {
            gain.max(0.0)
        } else {
            0.0
        }
    }
}

/// The bias `β = curvature⁻¹·moment` that maximises `c·momentᵀβ − (c/2)·βᵀ·curvature·β`
/// (any `c > 0`), the curvature regularised by `10⁻¹⁰` of its largest diagonal entry; `None`
/// where it is singular.
pub(crate) fn best_bias(curvature: &Matrix3<f64>, moment: &Vector3<f64>) -> Option<Vector3<f64>> {
    let ridge = curvature.diagonal().max() * 1e-10;
    let regularised = curvature + Matrix3::identity() * ridge;
    regularised.cholesky().map(|c| c.solve(moment))
}

/// A 3×3 matrix, rows first.
pub(crate) type Matrix = [[f64; 3]; 3];

/// A matrix of rows as nalgebra's.
pub(crate) fn matrix(m: &Matrix) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m[i][j])
}

/// The sums of one window over its readings `v_k`, each taken at the orientation `R_k`
/// integrated as given: with `E_i = [e_i×]` and `a_i` the `i`th row of `A`, the normal
/// equations of the [module documentation](self) are linear in these sums and in `x₀`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BiasSums {
    /// `A` at the latest integrated row, s.
    a: Matrix3<f64>,
    /// `Σ A`.
    sum_a: Matrix3<f64>,
    /// `T_i = Σ Rᵀ E_i A`.
    t: [Matrix3<f64>; 3],
    /// `Q_ij = Σ a_i a_jᵀ`.
    q: [[Matrix3<f64>; 3]; 3],
    /// `u_i = Σ Aᵀ(e_i × R v)`.
    u: [Vector3<f64>; 3],
}

impl BiasSums {
    pub(crate) const EMPTY: Self = {
        const ZERO: Matrix3<f64> = Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        Self {
            a: ZERO,
            sum_a: ZERO,
            t: [ZERO; 3],
            q: [[ZERO; 3]; 3],
            u: [Vector3::new(0.0, 0.0, 0.0); 3],
        }
    };

    /// Advances `A` by `dt` s at the orientation `r`.
    pub(crate) fn advance(&mut self, r: &Matrix, dt: f64) {
        self.a += matrix(r) * dt;
    }

    /// Adds `n` readings whose sum is `v`, all taken at the orientation `r` and the present `A`.
    pub(crate) fn add(&mut self, n: f64, r: &Matrix, v: [f64; 3]) {
        let a = self.a;
        let rotated = matrix(r) * Vector3::from(v);
        self.sum_a += a * n;
        for i in 0..3 {
            self.u[i] += a.transpose() * Vector3::ith(i, 1.0).cross(&rotated);
            for j in 0..3 {
                self.q[i][j] += a.row(i).transpose() * a.row(j) * n;
            }
        }
    }

    /// Adds the hard iron's terms `T_i` of [`Self::add`]'s readings (the magnetometer's only).
    pub(crate) fn add_hard_iron(&mut self, n: f64, r: &Matrix) {
        let (r, a) = (matrix(r), self.a);
        for (i, t) in self.t.iter_mut().enumerate() {
            *t += r.transpose() * Vector3::ith(i, 1.0).cross_matrix() * a * n;
        }
    }

    /// `Σ Aᵀ[x₀×]ᵀ[x₀×]A = |x₀|² Σ AᵀA − Σ (Aᵀx₀)(Aᵀx₀)ᵀ`, with `Σ AᵀA = Σ_i Q_ii`.
    fn bias_block(&self, x0: Vector3<f64>) -> Matrix3<f64> {
        let mut block = (self.q[0][0] + self.q[1][1] + self.q[2][2]) * x0.norm_squared();
        for i in 0..3 {
            for j in 0..3 {
                block -= self.q[i][j] * (x0[i] * x0[j]);
            }
        }
        block
    }

    /// `Σ Aᵀ(x₀ × R v) = Σ_i x₀_i u_i`.
    fn bias_moment(&self, x0: Vector3<f64>) -> Vector3<f64> {
        (0..3).map(|i| self.u[i] * x0[i]).sum()
    }

    /// The magnetometer's normal equations `(N, g)` of `θ = (h, b, β)` (field, hard iron, bias)
    /// for a window of `n` readings with `Σ R = sum_r`, `Σ R m = rotated` and `Σ m = sum_m`,
    /// about the field `h0`; `N` is regularised so that it stays positive definite about the
    /// axes the window did not turn about: the field's and hard iron's block by `10⁻¹⁰` of its
    /// largest diagonal entry, the bias's by `10⁻¹⁰` of its own (which grows with the square
    /// of the field: one ridge for both, in nT, swamped the field's block and made the results
    /// depend on the magnetometer's unit, a review found).
    pub(crate) fn mag_normal_equations(
        &self,
        n: f64,
        sum_r: Matrix3<f64>,
        rotated: Vector3<f64>,
        sum_m: Vector3<f64>,
        h0: Vector3<f64>,
    ) -> (SMatrix<f64, 9, 9>, SVector<f64, 9>) {
        let h_beta = -(h0.cross_matrix() * self.sum_a);
        let b_beta: Matrix3<f64> = -(0..3).map(|i| self.t[i] * h0[i]).sum::<Matrix3<f64>>();
        let eye = Matrix3::identity() * n;
        let blocks = [
            [eye, sum_r, h_beta],
            [sum_r.transpose(), eye, b_beta],
            [h_beta.transpose(), b_beta.transpose(), self.bias_block(h0)],
        ];
        let mut normal = SMatrix::<f64, 9, 9>::from_fn(|i, j| blocks[i / 3][j / 3][(i % 3, j % 3)]);
        let diagonal = normal.diagonal();
        let fit = diagonal.fixed_rows::<6>(0).max() * 1e-10;
        let bias = diagonal.fixed_rows::<3>(6).max() * 1e-10;
        for i in 0..9 {
            normal[(i, i)] += if i < 6 { fit } else { bias };
        }
        let g_beta = self.bias_moment(h0);
        let g = SVector::<f64, 9>::from_fn(|i, _| [rotated, sum_m, g_beta][i / 3][i % 3]);
        (normal, g)
    }

    /// The accelerometer's readings (`n` of them, `Σ R̂_k f_k = rotated`): the scatter of the
    /// rotated readings about their mean, each corrected by a bias `β` as
    /// `R̂_k f_k + [x₀×]A_k β` (`x₀` their mean; `x` eliminated), is
    /// `SC(β) = SC(0) − 2mᵀβ + βᵀHβ`; returns `(m, H)`: `m = Σ_i x₀_i u_i` and
    /// `H = Σ (A − Ā)ᵀ[x₀×]ᵀ[x₀×](A − Ā)`.
    pub(crate) fn gravity_terms(&self, n: f64, rotated: [f64; 3]) -> (Vector3<f64>, Matrix3<f64>) {
        let x0 = Vector3::from(rotated) / n;
        let mean_a = self.sum_a / n;
        let cross = x0.cross_matrix();
        let curvature =
            self.bias_block(x0) - mean_a.transpose() * cross.transpose() * cross * mean_a * n;
        (self.bias_moment(x0), curvature)
    }
}
