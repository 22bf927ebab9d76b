//! Nelder–Mead minimisation (argmin) of a cost over transformed parameters.

use argmin::core::{CostFunction, Error as ArgminError, Executor};
use argmin::solver::neldermead::NelderMead;

/// A cost function over transformed parameters; non-finite costs are mapped to a large value.
pub(crate) struct Cost<'a> {
    /// The function to minimise.
    pub(crate) f: &'a dyn Fn(&[f64]) -> f64,
}

impl CostFunction for Cost<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Self::Param) -> Result<f64, ArgminError> {
        let c = (self.f)(u);
        Ok(if c.is_finite() { c } else { f64::MAX / 4.0 })
    }
}

/// Minimises `f` from `u0` with Nelder–Mead (initial simplex steps of `step` per coordinate),
/// restarting from the best vertex `restarts` times (restarts recover from collapsed simplices).
/// Returns the best parameters and cost.
pub(crate) fn minimise(
    f: &dyn Fn(&[f64]) -> f64,
    u0: Vec<f64>,
    step: f64,
    max_iters: u64,
    restarts: usize,
) -> Result<(Vec<f64>, f64), String> {
    let mut best = u0;
    let mut best_cost = f64::INFINITY;
    for _ in 0..=restarts {
        let mut simplex = vec![best.clone()];
        for i in 0..best.len() {
            let mut v = best.clone();
            v[i] += step;
            simplex.push(v);
        }
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(1e-14)
            .map_err(|e| e.to_string())?;
        let res = Executor::new(Cost { f }, solver)
            .configure(|s| s.max_iters(max_iters))
            .run()
            .map_err(|e| e.to_string())?;
        let state = res.state();
        if let Some(p) = &state.best_param {
            if state.best_cost <= best_cost {
                best_cost = state.best_cost;
                best = p.clone();
            }
        }
    }
    Ok((best, best_cost))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_minimum_of_a_quadratic() {
        let f = |u: &[f64]| (u[0] - 1.0).powi(2) + 10.0 * (u[1] + 2.0).powi(2);
        let (u, c) = minimise(&f, vec![0.0, 0.0], 0.5, 2000, 1).unwrap();
        assert!(
            (u[0] - 1.0).abs() < 1e-5 && (u[1] + 2.0).abs() < 1e-5,
            "{u:?}"
        );
        assert!(c < 1e-9);
    }
}
