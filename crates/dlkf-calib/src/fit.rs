//! Fitting an affine map `u ↦ M·(u − b)` that sends samples onto a sphere.
//!
//! Initial values come from closed-form algebraic fits (Li & Griffiths ellipsoid, linear sphere);
//! a Levenberg–Marquardt refinement of the geometric residual `‖M(u − b)‖ − 1` follows, and its
//! Jacobian gives the condition number reported as a quality figure. All fitting is done on data
//! centred on their mean and scaled to unit RMS radius, so the numbers are unit-free.

use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, SVector, SymmetricEigen, Vector3};

/// The family of correction matrices `M` that is fitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Shape {
    /// `M = k·I`: offset and one scale (4 parameters).
    Sphere,
    /// Diagonal `M`: offsets and per-axis scale factors (6 parameters).
    Diagonal,
    /// Symmetric `M`: offsets, scale factors and cross-axis terms (9 parameters).
    Symmetric,
}

impl Shape {
    fn matrix_params(self) -> usize {
        match self {
            Self::Sphere => 1,
            Self::Diagonal => 3,
            Self::Symmetric => 6,
        }
    }
}

/// A map `u ↦ M (u − b)` onto the unit sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SphereMap {
    pub matrix: Matrix3<f64>,
    pub offset: Vector3<f64>,
}

/// A refined fit with its condition number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Refined {
    pub map: SphereMap,
    /// Condition number of the column-scaled Jacobian at the solution.
    pub condition: f64,
}

/// Why an algebraic fit or a refinement failed.
pub(crate) type FitFailure = &'static str;

/// Centre and scale of a point set: `u' = (u − centre) / scale`.
struct Normalisation {
    centre: Vector3<f64>,
    scale: f64,
}

impl Normalisation {
    fn of(points: &[Vector3<f64>]) -> Self {
        let n = points.len().max(1) as f64;
        let centre = points.iter().sum::<Vector3<f64>>() / n;
        let ms = points
            .iter()
            .map(|p| (p - centre).norm_squared())
            .sum::<f64>()
            / n;
        Self {
            centre,
            scale: ms.sqrt().max(f64::MIN_POSITIVE),
        }
    }

    fn apply(&self, points: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        points
            .iter()
            .map(|p| (p - self.centre) / self.scale)
            .collect()
    }

    /// Converts a map fitted on normalised points back to raw units.
    fn denormalise(&self, m: SphereMap) -> SphereMap {
        SphereMap {
            matrix: m.matrix / self.scale,
            offset: self.centre + m.offset * self.scale,
        }
    }

    /// Converts a raw-unit map to normalised coordinates.
    fn normalise(&self, m: SphereMap) -> SphereMap {
        SphereMap {
            matrix: m.matrix * self.scale,
            offset: (m.offset - self.centre) / self.scale,
        }
    }
}

/// Fits `shape` to `points` (raw units), starting from `initial` (raw units; `None`: the
/// algebraic fit of the shape: Li & Griffiths for `Symmetric`, linear sphere otherwise).
pub(crate) fn fit(
    points: &[Vector3<f64>],
    shape: Shape,
    initial: Option<SphereMap>,
) -> Result<Refined, FitFailure> {
    let norm = Normalisation::of(points);
    let p = norm.apply(points);
    let start = match initial {
        Some(m) => norm.normalise(m),
        None if shape == Shape::Symmetric => li_griffiths(&p)?,
        None => linear_sphere(&p)?,
    };
    let refined = refine(&p, shape, start)?;
    Ok(Refined {
        map: norm.denormalise(refined.map),
        condition: refined.condition,
    })
}

/// Li & Griffiths (2004) least-squares ellipsoid-specific fit (method-notes §4.2), k = 4.
fn li_griffiths(p: &[Vector3<f64>]) -> Result<SphereMap, FitFailure> {
    let mut s = SMatrix::<f64, 10, 10>::zeros();
    for u in p {
        let (x, y, z) = (u.x, u.y, u.z);
        let d = SVector::<f64, 10>::from_column_slice(&[
            x * x,
            y * y,
            z * z,
            2.0 * y * z,
            2.0 * x * z,
            2.0 * x * y,
            2.0 * x,
            2.0 * y,
            2.0 * z,
            1.0,
        ]);
        s += d * d.transpose();
    }
    let s11 = s.fixed_view::<6, 6>(0, 0).into_owned();
    let s12 = s.fixed_view::<6, 4>(0, 6).into_owned();
    let s22 = s.fixed_view::<4, 4>(6, 6).into_owned();
    let s22_inv = s22.try_inverse().ok_or("singular linear block")?;
    let mut reduced = s11 - s12 * s22_inv * s12.transpose();
    reduced = (reduced + reduced.transpose()) * 0.5;
    let ridge = 1e-12 * reduced.trace().abs().max(f64::MIN_POSITIVE);
    reduced += SMatrix::<f64, 6, 6>::identity() * ridge;
    let chol = reduced.cholesky().ok_or("scatter not positive definite")?;
    let l = chol.l();
    let mut c1 = SMatrix::<f64, 6, 6>::zeros();
    for i in 0..3 {
        for j in 0..3 {
            c1[(i, j)] = if i == j { -1.0 } else { 1.0 };
        }
        c1[(i + 3, i + 3)] = -4.0;
    }
    let c1_inv = c1.try_inverse().ok_or("constraint matrix")?;
    let sym = l.transpose() * c1_inv * l;
    let eig = SymmetricEigen::new((sym + sym.transpose()) * 0.5);
    let (k, &lambda) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .ok_or("no eigenvalue")?;
    if !(lambda > 0.0) {
        return Err("no positive eigenvalue");
    }
    let w = eig.eigenvectors.column(k).into_owned();
    let v1 = l
        .transpose()
        .solve_upper_triangular(&w)
        .ok_or("triangular solve")?;
    let v2 = -(s22_inv * s12.transpose() * v1);
    quadric_to_map(&v1, &v2)
}

/// Converts quadric coefficients `[a b c f g h]`, `[p q r d]` into the unit-sphere map.
fn quadric_to_map(v1: &SVector<f64, 6>, v2: &SVector<f64, 4>) -> Result<SphereMap, FitFailure> {
    let (a, b, c, f, g, h) = (v1[0], v1[1], v1[2], v1[3], v1[4], v1[5]);
    let mut m = Matrix3::new(a, h, g, h, b, f, g, f, c);
    let mut n = Vector3::new(v2[0], v2[1], v2[2]);
    let mut d = v2[3];
    if m.trace() < 0.0 {
        m = -m;
        n = -n;
        d = -d;
    }
    let m_inv = m.try_inverse().ok_or("singular quadric")?;
    let offset = -(m_inv * n);
    let radius_sq = n.dot(&(m_inv * n)) - d;
    let eig = SymmetricEigen::new(m);
    if !(eig.eigenvalues.min() > 0.0 && radius_sq > 0.0) {
        return Err("quadric is not an ellipsoid");
    }
    let sqrt_m = eig.eigenvectors
        * Matrix3::from_diagonal(&eig.eigenvalues.map(f64::sqrt))
        * eig.eigenvectors.transpose();
    Ok(SphereMap {
        matrix: sqrt_m / radius_sq.sqrt(),
        offset,
    })
}

/// Linear least-squares sphere: `[2x 2y 2z 1]·[b; c] = ‖u‖²`, radius² = c + ‖b‖² (§4.2 step 7).
fn linear_sphere(p: &[Vector3<f64>]) -> Result<SphereMap, FitFailure> {
    let mut ata = SMatrix::<f64, 4, 4>::zeros();
    let mut atb = SVector::<f64, 4>::zeros();
    for u in p {
        let row = SVector::<f64, 4>::new(2.0 * u.x, 2.0 * u.y, 2.0 * u.z, 1.0);
        ata += row * row.transpose();
        atb += row * u.norm_squared();
    }
    let x = ata.cholesky().ok_or("points are coplanar")?.solve(&atb);
    let offset = Vector3::new(x[0], x[1], x[2]);
    let radius_sq = x[3] + offset.norm_squared();
    if !(radius_sq > 0.0) {
        return Err("negative sphere radius");
    }
    Ok(SphereMap {
        matrix: Matrix3::identity() / radius_sq.sqrt(),
        offset,
    })
}

/// The parameter vector `[b; shape parameters]` of a map.
fn to_params(m: &SphereMap, shape: Shape) -> DVector<f64> {
    let k = &m.matrix;
    let tail: Vec<f64> = match shape {
        Shape::Sphere => vec![(k[(0, 0)] + k[(1, 1)] + k[(2, 2)]) / 3.0],
        Shape::Diagonal => vec![k[(0, 0)], k[(1, 1)], k[(2, 2)]],
        Shape::Symmetric => vec![
            k[(0, 0)],
            k[(1, 1)],
            k[(2, 2)],
            0.5 * (k[(1, 2)] + k[(2, 1)]),
            0.5 * (k[(0, 2)] + k[(2, 0)]),
            0.5 * (k[(0, 1)] + k[(1, 0)]),
        ],
    };
    DVector::from_iterator(3 + tail.len(), m.offset.iter().copied().chain(tail))
}

fn from_params(x: &DVector<f64>, shape: Shape) -> SphereMap {
    let offset = Vector3::new(x[0], x[1], x[2]);
    let matrix = match shape {
        Shape::Sphere => Matrix3::identity() * x[3],
        Shape::Diagonal => Matrix3::from_diagonal(&Vector3::new(x[3], x[4], x[5])),
        Shape::Symmetric => Matrix3::new(x[3], x[8], x[7], x[8], x[4], x[6], x[7], x[6], x[5]),
    };
    SphereMap { matrix, offset }
}

/// Indices `(j, k)` of the matrix entries that each shape parameter sets (both, if symmetric).
const SYM_ENTRIES: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)];

/// Normal equations `JᵀJ`, `Jᵀr` and the cost `Σ r²` of the residuals `‖M(u − b)‖ − 1`.
fn normal_equations(
    p: &[Vector3<f64>],
    shape: Shape,
    x: &DVector<f64>,
) -> (DMatrix<f64>, DVector<f64>, f64) {
    let n = x.len();
    let map = from_params(x, shape);
    let (mut jtj, mut jtr, mut cost) = (DMatrix::zeros(n, n), DVector::zeros(n), 0.0);
    let mut row = DVector::zeros(n);
    for u in p {
        let e = u - map.offset;
        let y = map.matrix * e;
        let rho = y.norm();
        if !(rho > 0.0) {
            continue;
        }
        let yh = y / rho;
        let db = -(map.matrix.transpose() * yh);
        row.rows_mut(0, 3).copy_from(&db);
        match shape {
            Shape::Sphere => row[3] = yh.dot(&e),
            Shape::Diagonal => (0..3).for_each(|i| row[3 + i] = yh[i] * e[i]),
            Shape::Symmetric => {
                for (i, &(j, k)) in SYM_ENTRIES.iter().enumerate() {
                    row[3 + i] = if j == k {
                        yh[j] * e[k]
                    } else {
                        yh[j] * e[k] + yh[k] * e[j]
                    };
                }
            }
        }
        let r = rho - 1.0;
        jtj.ger(1.0, &row, &row, 1.0);
        jtr.axpy(r, &row, 1.0);
        cost += r * r;
    }
    (jtj, jtr, cost)
}

/// Condition number of `J` with its columns scaled to unit norm, from `JᵀJ`.
fn condition_number(jtj: &DMatrix<f64>) -> f64 {
    let d = jtj
        .diagonal()
        .map(|v| 1.0 / v.max(f64::MIN_POSITIVE).sqrt());
    let scaled = DMatrix::from_fn(jtj.nrows(), jtj.ncols(), |i, j| jtj[(i, j)] * d[i] * d[j]);
    let eig = SymmetricEigen::new(scaled).eigenvalues;
    let (lo, hi) = (eig.min(), eig.max());
    if lo > 0.0 {
        (hi / lo).sqrt()
    } else {
        f64::INFINITY
    }
}

/// Levenberg–Marquardt on the geometric residual, normalised coordinates.
fn refine(p: &[Vector3<f64>], shape: Shape, start: SphereMap) -> Result<Refined, FitFailure> {
    let mut x = to_params(&start, shape);
    debug_assert_eq!(x.len(), 3 + shape.matrix_params());
    let (mut jtj, mut jtr, mut cost) = normal_equations(p, shape, &x);
    let mut lambda = 1e-3;
    for _ in 0..100 {
        let mut a = jtj.clone();
        for i in 0..a.nrows() {
            a[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
        }
        let Some(step) = a.cholesky().map(|c| c.solve(&(-&jtr))) else {
            lambda *= 10.0;
            continue;
        };
        let trial = &x + &step;
        let (tjtj, tjtr, tcost) = normal_equations(p, shape, &trial);
        if tcost.is_finite() && tcost <= cost {
            let converged = cost - tcost <= 1e-14 * cost.max(1e-300) || step.norm() < 1e-13;
            (x, jtj, jtr, cost, lambda) = (trial, tjtj, tjtr, tcost, (lambda / 3.0).max(1e-12));
            if converged {
                break;
            }
        } else {
            lambda *= 4.0;
            if lambda > 1e12 {
                break;
            }
        }
    }
    if !x.iter().all(|v| v.is_finite()) {
        return Err("refinement diverged");
    }
    Ok(Refined {
        map: from_params(&x, shape),
        condition: condition_number(&jtj),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on an exact ellipsoid `A·s + b` for unit vectors `s` on a Fibonacci lattice.
    fn ellipsoid(a: &Matrix3<f64>, b: &Vector3<f64>, n: usize) -> Vec<Vector3<f64>> {
        (0..n)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let phi = i as f64 * 2.399_963_229_728_653;
                let r = (1.0 - z * z).sqrt();
                a * Vector3::new(r * phi.cos(), r * phi.sin(), z) + b
            })
            .collect()
    }

    /// Noise-free data: the map must send every point to the unit sphere (1e-9) and recover
    /// the offset to 1e-9 relative to the field size.
    #[test]
    fn exact_ellipsoid_is_recovered() {
        let a = Matrix3::new(48.0, 3.0, -2.0, 1.0, 55.0, 4.0, -3.0, 2.0, 41.0);
        let b = Vector3::new(12.0, -30.0, 7.0);
        let pts = ellipsoid(&a, &b, 400);
        let fit = fit(&pts, Shape::Symmetric, None).expect("fit");
        assert!((fit.map.offset - b).norm() < 1e-9 * 50.0);
        for u in &pts {
            assert!(((fit.map.matrix * (u - fit.map.offset)).norm() - 1.0).abs() < 1e-9);
        }
        assert!(fit.condition < 20.0, "condition {}", fit.condition);
    }

    /// Points on a circle (one rotation axis): the condition number must be huge.
    #[test]
    fn circle_is_ill_conditioned() {
        let pts: Vec<_> = (0..200)
            .map(|i| {
                let t = i as f64 * 0.0314;
                Vector3::new(40.0 * t.cos() + 5.0, 40.0 * t.sin(), 20.0)
            })
            .collect();
        let c = fit(&pts, Shape::Sphere, None).map(|f| f.condition);
        assert!(c.is_err() || c.is_ok_and(|c| c > 1e6), "{c:?}");
    }
}
