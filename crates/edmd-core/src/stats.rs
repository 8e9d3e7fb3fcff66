//! Statistics for validation: block averages give honest error bars for correlated series.

/// Mean and standard error of a series of block means (each block long compared with the
/// correlation time, so the blocks are nearly independent).
pub fn mean_and_error(blocks: &[f64]) -> (f64, f64) {
    let n = blocks.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = blocks.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, f64::NAN);
    }
    let var = blocks.iter().map(|b| (b - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (mean, (var / n as f64).sqrt())
}

/// Flyvbjerg–Petersen blocking of a correlated series: repeatedly averages neighbours in pairs and
/// returns the largest standard error seen while at least `min_blocks` blocks remain (the
/// plateau estimate).
pub fn blocking_error(series: &[f64], min_blocks: usize) -> f64 {
    let mut x = series.to_vec();
    let mut best = 0.0f64;
    while x.len() >= min_blocks.max(2) {
        let (_, err) = mean_and_error(&x);
        if err.is_finite() {
            best = best.max(err);
        }
        x = x.chunks_exact(2).map(|c| 0.5 * (c[0] + c[1])).collect();
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_error_of_independent_values_is_sigma_over_root_n() {
        let xs: Vec<f64> = (0..4).map(|k| k as f64).collect();
        let (m, e) = mean_and_error(&xs);
        assert_eq!(m, 1.5);
        let sd = (5.0f64 / 3.0).sqrt();
        assert!((e - sd / 2.0).abs() < 1e-15);
    }
}
