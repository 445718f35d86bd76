//! Run summaries as the paper reports them.

/// Mean and sample standard deviation (n − 1; 0 for a single value) of the last
/// `fraction` of `values` (at least one value), e.g. the last 20% of evaluation epochs.
/// `None` when `values` is empty.
pub fn tail_mean_std(values: &[f64], fraction: f64) -> Option<(f64, f64)> {
    if values.is_empty() {
        return None;
    }
    let n = ((values.len() as f64 * fraction).ceil() as usize).clamp(1, values.len());
    let tail = &values[values.len() - n..];
    let mean = tail.iter().sum::<f64>() / n as f64;
    let std = if n > 1 {
        (tail.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    Some((mean, std))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn last_20_percent() {
        // 10 epochs → the last 2: 0.2 and 0.4 → mean 0.3, std √0.02.
        let v = [0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 0.2, 0.4];
        let (m, s) = tail_mean_std(&v, 0.2).unwrap();
        assert!(
            (m - 0.3).abs() < 1e-12 && (s - 0.02f64.sqrt()).abs() < 1e-12,
            "{m} {s}"
        );
        // 7 epochs → ceil(1.4) = 2.
        assert_eq!(
            tail_mean_std(&[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 3.0], 0.2)
                .unwrap()
                .0,
            2.0
        );
        assert_eq!(tail_mean_std(&[5.0], 0.2), Some((5.0, 0.0)));
        assert_eq!(tail_mean_std(&[], 0.2), None);
    }
}
