//! Composite models: independent sums of [`Term`]s, and their model strings.

use crate::error::{NoiseError, Result};
use crate::process::{Term, TermKind};

/// The structure of a composite model: which terms, in which order.
///
/// Parsed from strings such as `"wn+gm+gm+gm"`, `"ar1"` or `"wn + rw"`: terms joined by `+`,
/// each one of `wn`, `qn`, `rw`, `dr` (each at most once, since two of them would not be
/// identifiable) or `ar1`/`gm` (any number up to [`ModelSpec::MAX_PARAMETERS`] parameters in all).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelSpec {
    /// The terms in order of appearance.
    pub kinds: Vec<TermKind>,
}

impl ModelSpec {
    /// The most parameters a model may have: a fit needs at least as many wavelet scales, and a
    /// record of `N` samples has `⌊log₂ N⌋` (40 for a year at 35 kHz).
    pub const MAX_PARAMETERS: usize = 40;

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
        if kinds.iter().all(|k| *k == TermKind::Drift) {
            // the wavelet variance of a drift alone has no scatter (V = 0): nothing to weigh the
            // fit by, and every interval would have zero width
            return Err(invalid(
                "a drift alone is no noise model (expected at least one of wn, qn, rw, ar1 or gm with it)"
                    .to_string(),
            ));
        }
        let spec = Self { kinds };
        if spec.parameter_count() > Self::MAX_PARAMETERS {
            return Err(invalid(format!(
                "{} parameters, at most {} are supported",
                spec.parameter_count(),
                Self::MAX_PARAMETERS
            )));
        }
        Ok(spec)
    }

    /// Total number of parameters.
    pub fn parameter_count(&self) -> usize {
        self.kinds.iter().map(|k| k.parameter_count()).sum()
    }

    /// The fewest samples a record needs for a fit of this model: `2^p` for `p` parameters
    /// (one wavelet scale per parameter; saturating at `usize::MAX` for a model built in code
    /// beyond [`ModelSpec::MAX_PARAMETERS`]).
    pub fn samples_needed(&self) -> usize {
        u32::try_from(self.parameter_count())
            .ok()
            .and_then(|p| 1_usize.checked_shl(p))
            .unwrap_or(usize::MAX)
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
        let drift_alone = ModelSpec::parse("dr").unwrap_err().to_string();
        assert!(
            drift_alone.contains("a drift alone is no noise model"),
            "{drift_alone}"
        );
        assert!(ModelSpec::parse("wn+dr").is_ok());
        assert!(ModelSpec::parse("").is_err());
    }

    #[test]
    fn models_beyond_the_parameter_limit_are_rejected_and_samples_needed_saturates() {
        let gm = |n: usize| vec!["gm"; n].join("+");
        let twenty = ModelSpec::parse(&gm(20)).unwrap(); // 40 parameters
        assert_eq!(twenty.samples_needed(), 1 << 40);
        let e = ModelSpec::parse(&gm(21)).unwrap_err().to_string();
        assert!(e.contains("42 parameters, at most 40"), "{e}");
        let built = ModelSpec {
            kinds: vec![TermKind::Ar1; 40],
        };
        assert_eq!(built.samples_needed(), usize::MAX);
        assert_eq!(ModelSpec::parse("wn+rw").unwrap().samples_needed(), 4);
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
