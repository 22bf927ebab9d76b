//! Unconstrained parametrisation used by the optimiser: `φ = logistic(u)`, every variance and the
//! drift magnitude `= exp(v)`.

use crate::model::ModelSpec;
use crate::process::TermKind;

/// Bound on transformed values, keeping `φ` strictly inside (0, 1) in f64 (1 − φ ≥ 2e-16) and
/// variances finite. The optimiser's cost is infinite outside (see [`in_bounds`]).
const LIMIT_LOGIT: f64 = 36.0;
const LIMIT_LOG: f64 = 700.0;

fn logistic(u: f64) -> f64 {
    1.0 / (1.0 + (-u).exp())
}

/// Maps one transformed value to its natural parameter; `is_phi` selects the logistic map.
fn to_natural(u: f64, is_phi: bool) -> f64 {
    if is_phi {
        logistic(u.clamp(-LIMIT_LOGIT, LIMIT_LOGIT))
    } else {
        u.clamp(-LIMIT_LOG, LIMIT_LOG).exp()
    }
}

/// `true` when every transformed value lies within its bound.
pub(crate) fn in_bounds(u: &[f64], mask: &[bool]) -> bool {
    u.iter()
        .zip(mask)
        .all(|(&u, &p)| u.abs() <= if p { LIMIT_LOGIT } else { LIMIT_LOG })
}

/// Flags, per flat parameter, whether it is an AR1 φ.
pub(crate) fn phi_mask(spec: &ModelSpec) -> Vec<bool> {
    spec.kinds
        .iter()
        .flat_map(|&k| match k {
            TermKind::Ar1 => vec![true, false],
            _ => vec![false],
        })
        .collect()
}

/// Natural parameters θ from transformed ones.
pub(crate) fn natural(u: &[f64], mask: &[bool]) -> Vec<f64> {
    u.iter()
        .zip(mask)
        .map(|(&u, &p)| to_natural(u, p))
        .collect()
}

/// Transformed parameters from natural ones (φ in (0, 1), others > 0).
pub(crate) fn transformed(theta: &[f64], mask: &[bool]) -> Vec<f64> {
    theta
        .iter()
        .zip(mask)
        .map(|(&t, &p)| if p { (t / (1.0 - t)).ln() } else { t.ln() })
        .collect()
}

/// Derivatives dθ/du, per parameter.
pub(crate) fn jacobian_diagonal(u: &[f64], mask: &[bool]) -> Vec<f64> {
    natural(u, mask)
        .iter()
        .zip(mask)
        .map(|(&t, &p)| if p { t * (1.0 - t) } else { t })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_derivative() {
        let spec = ModelSpec::parse("wn+ar1").unwrap();
        let mask = phi_mask(&spec);
        assert_eq!(mask, vec![false, true, false]);
        let theta = [4.6e-6, 0.999, 1e-12];
        let u = transformed(&theta, &mask);
        let back = natural(&u, &mask);
        for (a, b) in theta.iter().zip(&back) {
            assert!((a - b).abs() <= 1e-12 * a);
        }
        let d = jacobian_diagonal(&u, &mask);
        let h = 1e-6;
        let mut up = u.clone();
        up[1] += h;
        let numeric = (natural(&up, &mask)[1] - back[1]) / h;
        assert!((numeric - d[1]).abs() < 1e-6 * d[1].abs().max(1e-9));
    }
}
