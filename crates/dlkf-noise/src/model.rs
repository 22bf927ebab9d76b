//! Composite models: independent sums of [`Term`]s, and their model strings.

use crate::error::{NoiseError, Result};
use crate::process::{Term, TermKind};

/// The structure of a composite model: which terms, in which order.
///
/// Parsed from strings such as `"wn+gm+gm+gm"`, `"ar1"` or `"wn + rw"`: terms joined by `+`,
/// each one of `wn`, `qn`, `rw`, `dr` (each at most once, since two of them would not be
/// identifiable) or `ar1`/`gm` (any number).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelSpec {
    /// The terms in order of appearance.
    pub kinds: Vec<TermKind>,
}

impl ModelSpec {
    /// Parses a model string; see the type documentation.
    pub fn parse(model: &str) -> Result<Self> {
        let invalid = |reason: String| NoiseError::InvalidModel {
            model: model.to_string(),
            reason,
        };
        let mut kinds = Vec::new();
        for token in model.split('+') {
            let kind = TermKind::parse(token).ok_or_else(|| {
                invalid(format!(
                    "unknown term {:?} (expected wn, qn, rw, dr, ar1 or gm)",
                    token.trim()
                ))
            })?;
            if kind != TermKind::Ar1 && kinds.contains(&kind) {
                return Err(invalid(format!("term {} appears twice", kind.name())));
            }
            kinds.push(kind);
        }
        Ok(Self { kinds })
    }

    /// Total number of parameters.
    pub fn parameter_count(&self) -> usize {
        self.kinds.iter().map(|k| k.parameter_count()).sum()
    }

    /// Canonical model string, e.g. `wn+ar1+ar1`.
    pub fn to_model_string(&self) -> String {
        let names: Vec<&str> = self.kinds.iter().map(|k| k.name()).collect();
        names.join("+")
    }

    /// Builds the model from a flat parameter vector (concatenated [`Term::parameters`]).
    /// `theta` must hold [`ModelSpec::parameter_count`] values.
    pub fn model(&self, theta: &[f64]) -> Model {
        let mut offset = 0;
        let terms = self
            .kinds
            .iter()
            .map(|&kind| {
                let n = kind.parameter_count();
                let term = Term::from_parameters(kind, &theta[offset..offset + n]);
                offset += n;
                term
            })
            .collect();
        Model { terms }
    }
}

/// A composite model: the sum of independent latent processes.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// The latent processes.
    pub terms: Vec<Term>,
}

impl Model {
    /// Theoretical Haar wavelet variance (u²) of the sum at scale `tau` (samples).
    pub fn wavelet_variance(&self, tau: f64) -> f64 {
        self.terms.iter().map(|t| t.wavelet_variance(tau)).sum()
    }

    /// The structure of this model.
    pub fn spec(&self) -> ModelSpec {
        ModelSpec {
            kinds: self.terms.iter().map(Term::kind).collect(),
        }
    }

    /// Flat parameter vector (concatenated [`Term::parameters`]).
    pub fn parameters(&self) -> Vec<f64> {
        self.terms.iter().flat_map(Term::parameters).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_paper_models() {
        let s = ModelSpec::parse("wn+gm+GM + ar1").unwrap();
        assert_eq!(s.kinds.len(), 4);
        assert_eq!(s.parameter_count(), 7);
        assert_eq!(s.to_model_string(), "wn+ar1+ar1+ar1");
    }

    #[test]
    fn rejects_unknown_and_duplicate_terms() {
        assert!(matches!(
            ModelSpec::parse("wn+pink"),
            Err(NoiseError::InvalidModel { .. })
        ));
        assert!(ModelSpec::parse("wn+wn").is_err());
        assert!(ModelSpec::parse("").is_err());
    }

    #[test]
    fn sum_of_terms_adds_wavelet_variances() {
        let spec = ModelSpec::parse("wn+rw").unwrap();
        let m = spec.model(&[2.0, 0.5]);
        let want = 2.0 / 8.0 + 0.5 * 66.0 / 96.0;
        assert!((m.wavelet_variance(8.0) - want).abs() < 1e-15);
        assert_eq!(m.parameters(), vec![2.0, 0.5]);
    }
}
