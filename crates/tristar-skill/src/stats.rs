//! The two statistics of contact-pose learning (paper 2.2.1.2): the Kolmogorov–Smirnov test of angles against a
//! uniform distribution, and DBSCAN clustering (Ester et al. 1996) with any neighbourhood predicate (angles on the
//! circle, screw axes by angle).

/// The two-sided one-sample Kolmogorov–Smirnov test of `samples` against the uniform distribution on [0, 1]:
/// returns (D, p), the statistic and its exact p-value P(D_n ≥ D) (Marsaglia, Tsang and Wang 2003).
///
/// The caller maps its samples onto [0, 1]; values outside are clamped. `None` for an empty set or a NaN.
pub fn ks_uniform(samples: &[f64]) -> Option<(f64, f64)> {
    if samples.is_empty() || samples.iter().any(|x| x.is_nan()) {
        return None;
    }
    let mut u: Vec<f64> = samples.iter().map(|x| x.clamp(0.0, 1.0)).collect();
    u.sort_by(f64::total_cmp);
    let n = u.len() as f64;
    let d = u.iter().enumerate().map(|(i, &x)| ((i as f64 + 1.0) / n - x).max(x - i as f64 / n)).fold(0.0f64, f64::max);
    Some((d, (1.0 - kolmogorov_cdf(u.len(), d)).clamp(0.0, 1.0)))
}

/// P(D_n < d), the exact distribution of the Kolmogorov statistic for `n` samples (Marsaglia, Tsang and Wang,
/// "Evaluating Kolmogorov's distribution", J. Stat. Software 8(18), 2003), with their right-tail shortcut.
pub fn kolmogorov_cdf(n: usize, d: f64) -> f64 {
    if n == 0 || d <= 0.0 {
        return 0.0;
    }
    if d >= 1.0 {
        return 1.0;
    }
    let nf = n as f64;
    let s = d * d * nf;
    if s > 7.24 || (s > 3.76 && n > 99) {
        return 1.0 - 2.0 * (-(2.000071 + 0.331 / nf.sqrt() + 1.409 / nf) * s).exp();
    }
    let k = (nf * d) as usize + 1;
    let m = 2 * k - 1;
    let h = k as f64 - nf * d;
    let mut hm = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..m {
            hm[i * m + j] = if i + 1 >= j { 1.0 } else { 0.0 };
        }
    }
    for i in 0..m {
        hm[i * m] -= h.powi(i as i32 + 1);
        hm[(m - 1) * m + i] -= h.powi((m - i) as i32);
    }
    if 2.0 * h - 1.0 > 0.0 {
        hm[(m - 1) * m] += (2.0 * h - 1.0).powi(m as i32);
    }
    for i in 0..m {
        for j in 0..m {
            if i + 1 > j {
                for g in 1..=(i + 1 - j) {
                    hm[i * m + j] /= g as f64;
                }
            }
        }
    }
    let (q, mut e_q) = matrix_power(&hm, 0, m, n);
    let mut s = q[(k - 1) * m + k - 1];
    for i in 1..=n {
        s = s * i as f64 / nf;
        if s < 1e-140 {
            s *= 1e140;
            e_q -= 140;
        }
    }
    (s * 10f64.powi(e_q)).clamp(0.0, 1.0)
}

fn matrix_multiply(a: &[f64], b: &[f64], m: usize) -> Vec<f64> {
    let mut c = vec![0.0; m * m];
    for i in 0..m {
        for k in 0..m {
            let aik = a[i * m + k];
            if aik != 0.0 {
                for j in 0..m {
                    c[i * m + j] += aik * b[k * m + j];
                }
            }
        }
    }
    c
}

/// A^n with a decimal exponent kept apart to avoid overflow: returns (V, e) with A^n = V · 10^e.
fn matrix_power(a: &[f64], e_a: i32, m: usize, n: usize) -> (Vec<f64>, i32) {
    if n == 1 {
        return (a.to_vec(), e_a);
    }
    let (v, e_v) = matrix_power(a, e_a, m, n / 2);
    let b = matrix_multiply(&v, &v, m);
    let e_b = 2 * e_v;
    let (mut v, mut e_v) = if n.is_multiple_of(2) { (b, e_b) } else { (matrix_multiply(a, &b, m), e_a + e_b) };
    if v[(m / 2) * m + m / 2] > 1e140 {
        v.iter_mut().for_each(|x| *x *= 1e-140);
        e_v += 140;
    }
    (v, e_v)
}

/// DBSCAN over `n` items whose neighbourhood is `neighbours(i, j)` (symmetric, reflexive not needed): returns a
/// cluster label per item, `None` for noise. Clusters are numbered in the order their first core item appears,
/// so the result is deterministic.
pub fn dbscan(n: usize, min_points: usize, neighbours: impl Fn(usize, usize) -> bool) -> Vec<Option<usize>> {
    let near: Vec<Vec<usize>> = (0..n).map(|i| (0..n).filter(|&j| j == i || neighbours(i, j)).collect()).collect();
    let core: Vec<bool> = near.iter().map(|v| v.len() >= min_points.max(1)).collect();
    let mut label = vec![None; n];
    let mut next = 0;
    for start in 0..n {
        if label[start].is_some() || !core[start] {
            continue;
        }
        label[start] = Some(next);
        let mut stack = vec![start];
        while let Some(i) = stack.pop() {
            if !core[i] {
                continue;
            }
            for &j in &near[i] {
                if label[j].is_none() {
                    label[j] = Some(next);
                    stack.push(j);
                }
            }
        }
        next += 1;
    }
    label
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One sample: P(D_1 < d) = 2d − 1 for d ≥ ½.
    #[test]
    fn kolmogorov_of_one_sample() {
        for d in [0.55, 0.7, 0.9] {
            assert!((kolmogorov_cdf(1, d) - (2.0 * d - 1.0)).abs() < 1e-12);
        }
        assert_eq!(kolmogorov_cdf(1, 0.4), 0.0);
    }

    /// Published two-sided critical values at α = 0.05 (Massey 1951; Miller 1956): P(D_n < c) = 0.95.
    #[test]
    fn kolmogorov_critical_values() {
        for (n, c) in [(5, 0.56328), (10, 0.40925), (20, 0.29408), (30, 0.24170)] {
            let p = kolmogorov_cdf(n, c);
            assert!((p - 0.95).abs() < 2e-3, "n = {n}: {p}");
        }
        // α = 0.01 at n = 10: 0.48893.
        assert!((kolmogorov_cdf(10, 0.48893) - 0.99).abs() < 1e-3);
    }

    #[test]
    fn ks_separates_uniform_from_clustered() {
        let even: Vec<f64> = (0..20).map(|i| (i as f64 + 0.5) / 20.0).collect();
        let (d, p) = ks_uniform(&even).unwrap();
        assert!((d - 0.025).abs() < 1e-12);
        assert!(p > 0.99);
        let two_ends: Vec<f64> = (0..20).map(|i| if i % 2 == 0 { 0.0 } else { 1.0 }).collect();
        let (d, p) = ks_uniform(&two_ends).unwrap();
        assert!((d - 0.5).abs() < 1e-12);
        assert!(p < 1e-4, "{p}");
        assert!(ks_uniform(&[]).is_none());
    }

    #[test]
    fn dbscan_on_a_line() {
        let x = [0.0f64, 0.1, 0.2, 5.0, 5.1, 9.0];
        let labels = dbscan(x.len(), 2, |i, j| (x[i] - x[j]).abs() <= 0.15);
        assert_eq!(labels, vec![Some(0), Some(0), Some(0), Some(1), Some(1), None]);
        let single = dbscan(x.len(), 1, |i, j| (x[i] - x[j]).abs() <= 0.15);
        assert_eq!(single[5], Some(2));
    }
}
