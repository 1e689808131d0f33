//! Uncertainty and observability of the extrinsic from the normal equations.

use nalgebra::{DMatrix, Matrix6, SymmetricEigen};

use super::problem::Slot;

/// Names of the extrinsic axes.
pub const AXES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// The extrinsic's covariance (6x6, zero rows/columns for held axes) from
/// the full parameter covariance.
pub fn extrinsic_covariance(free: &[Slot], covariance: &DMatrix<f64>) -> Matrix6<f64> {
    let mut out = Matrix6::zeros();
    let cols: Vec<(usize, usize)> = free
        .iter()
        .enumerate()
        .filter_map(|(k, s)| match s {
            Slot::Extrinsic(i) => Some((k, *i)),
            _ => None,
        })
        .collect();
    for &(k, i) in &cols {
        for &(l, j) in &cols {
            out[(i, j)] = covariance[(k, l)];
        }
    }
    out
}

/// Correlation matrix of a covariance (zero where a variance is zero).
pub fn correlation(cov: &Matrix6<f64>) -> Matrix6<f64> {
    let mut out = Matrix6::zeros();
    for i in 0..6 {
        for j in 0..6 {
            let d = (cov[(i, i)] * cov[(j, j)]).sqrt();
            out[(i, j)] = if d > 0.0 { cov[(i, j)] / d } else { 0.0 };
        }
    }
    out
}

/// The most correlated pair of estimated axes `(i, j, ρ)`.
pub fn strongest_correlation(
    corr: &Matrix6<f64>,
    estimated: &[bool; 6],
) -> Option<(usize, usize, f64)> {
    let mut best: Option<(usize, usize, f64)> = None;
    for i in 0..6 {
        for j in (i + 1)..6 {
            if !(estimated[i] && estimated[j]) {
                continue;
            }
            let r = corr[(i, j)];
            if best.is_none_or(|b| r.abs() > b.2.abs()) {
                best = Some((i, j, r));
            }
        }
    }
    best
}

/// How well the data pin the estimated extrinsic axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Observability {
    /// Ratio of the largest to the smallest eigenvalue of the extrinsic's
    /// marginal information (1 m ↔ 1 rad).
    pub condition_number: f64,
    /// The least-determined direction as axis weights (unit vector over the
    /// estimated axes, zero for held ones).
    pub weakest_direction: [f64; 6],
    /// Whether some direction is not determined at all.
    pub rank_deficient: bool,
}

/// Observability from the (unscaled) information of the free extrinsic axes,
/// i.e. the inverse of their marginal covariance.
pub fn observability(cov: &Matrix6<f64>, estimated: &[bool; 6]) -> Observability {
    let idx: Vec<usize> = (0..6).filter(|&i| estimated[i]).collect();
    let n = idx.len();
    let mut weakest_direction = [0.0; 6];
    if n == 0 {
        return Observability {
            condition_number: f64::NAN,
            weakest_direction,
            rank_deficient: false,
        };
    }
    let sub = DMatrix::from_fn(n, n, |r, c| cov[(idx[r], idx[c])]);
    // Eigenvalues of the covariance: the largest one is the weakest direction.
    let eig = SymmetricEigen::new(sub);
    let (mut max_k, mut max_v, mut min_v) = (0, f64::NEG_INFINITY, f64::INFINITY);
    for (k, v) in eig.eigenvalues.iter().enumerate() {
        if *v > max_v {
            max_v = *v;
            max_k = k;
        }
        min_v = min_v.min(*v);
    }
    for (r, &i) in idx.iter().enumerate() {
        weakest_direction[i] = eig.eigenvectors[(r, max_k)];
    }
    let condition_number = if min_v > 0.0 {
        max_v / min_v
    } else {
        f64::INFINITY
    };
    Observability {
        condition_number,
        weakest_direction,
        rank_deficient: !(condition_number < 1e12) || !max_v.is_finite(),
    }
}

/// The weakest direction in words, e.g. "x with pitch".
pub fn direction_words(direction: &[f64; 6]) -> String {
    let mut parts: Vec<(f64, &str)> = direction
        .iter()
        .zip(AXES)
        .filter(|(v, _)| v.abs() > 0.3)
        .map(|(v, n)| (v.abs(), n))
        .collect();
    parts.sort_by(|a, b| b.0.total_cmp(&a.0));
    parts.iter().map(|p| p.1).collect::<Vec<_>>().join(" with ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn correlation_and_weakest_direction() {
        let mut cov = Matrix6::identity() * 1e-6;
        cov[(0, 0)] = 4e-4;
        cov[(4, 4)] = 4e-4;
        cov[(0, 4)] = 3.6e-4;
        cov[(4, 0)] = 3.6e-4;
        let est = [true, true, false, true, true, true];
        cov[(2, 2)] = 0.0;
        let corr = correlation(&cov);
        assert!((corr[(0, 4)] - 0.9).abs() < 1e-12);
        let (i, j, r) = strongest_correlation(&corr, &est).unwrap();
        assert_eq!((i, j), (0, 4));
        assert!(r > 0.89);
        let obs = observability(&cov, &est);
        assert!(obs.condition_number > 100.0);
        let words = direction_words(&obs.weakest_direction);
        assert!(words.contains('x') && words.contains("pitch"), "{words}");
        assert!(!obs.rank_deficient);
    }
}
