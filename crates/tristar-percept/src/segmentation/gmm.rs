//! A one-dimensional Gaussian mixture fitted by expectation–maximisation from a seeded k-means++ start, as CGAL's
//! segmentation clusters SDF values (several starts, the most likely fit kept).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{PerceptError, Result};

/// Parameters of the fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GmmParams {
    /// k-means++ starts; the fit with the highest likelihood is kept. Default 5.
    pub starts: usize,
    /// EM iterations per start, at most. Default 100.
    pub max_iterations: usize,
    /// Stop when the mean log-likelihood improves by less than this. Default 1e-7.
    pub tolerance: f64,
    /// Seed of the k-means++ starts.
    pub seed: u64,
}

impl Default for GmmParams {
    fn default() -> Self {
        Self { starts: 5, max_iterations: 100, tolerance: 1e-7, seed: 0 }
    }
}

/// A fitted mixture, components sorted by mean.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gmm {
    /// Component weights (sum 1).
    pub weights: Vec<f64>,
    /// Means.
    pub means: Vec<f64>,
    /// Variances (floored at 1e-8).
    pub variances: Vec<f64>,
    /// Mean log-likelihood of the data.
    pub log_likelihood: f64,
}

const VAR_FLOOR: f64 = 1e-8;

fn density(x: f64, m: f64, v: f64) -> f64 {
    (-(x - m).powi(2) / (2.0 * v)).exp() / (2.0 * std::f64::consts::PI * v).sqrt()
}

impl Gmm {
    /// The posterior probability of each component for `x`.
    pub fn probabilities(&self, x: f64) -> Vec<f64> {
        let p: Vec<f64> =
            (0..self.means.len()).map(|c| self.weights[c] * density(x, self.means[c], self.variances[c])).collect();
        let s: f64 = p.iter().sum();
        if s > 0.0 && s.is_finite() {
            p.into_iter().map(|q| q / s).collect()
        } else {
            // Far from every component: the nearest mean.
            let best = (0..self.means.len())
                .min_by(|&a, &b| (x - self.means[a]).abs().total_cmp(&(x - self.means[b]).abs()))
                .unwrap_or(0);
            (0..self.means.len()).map(|c| if c == best { 1.0 } else { 0.0 }).collect()
        }
    }
}

fn kmeanspp(x: &[f64], k: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let mut centres = vec![x[rng.random_range(0..x.len())]];
    let mut d2: Vec<f64> = x.iter().map(|v| (v - centres[0]).powi(2)).collect();
    while centres.len() < k {
        let total: f64 = d2.iter().sum();
        let next = if total > 0.0 {
            let u = rng.random::<f64>() * total;
            let mut acc = 0.0;
            let mut pick = x.len() - 1;
            for (i, d) in d2.iter().enumerate() {
                acc += d;
                if acc >= u {
                    pick = i;
                    break;
                }
            }
            x[pick]
        } else {
            x[rng.random_range(0..x.len())]
        };
        centres.push(next);
        for (i, v) in x.iter().enumerate() {
            d2[i] = d2[i].min((v - next).powi(2));
        }
    }
    centres
}

fn em(x: &[f64], wx: &[f64], mut means: Vec<f64>, params: &GmmParams) -> Gmm {
    let k = means.len();
    let n: f64 = wx.iter().sum();
    // Start: hard assignment to the nearest centre.
    let mut resp = vec![0.0; x.len() * k];
    for (i, v) in x.iter().enumerate() {
        let c = (0..k).min_by(|&a, &b| (v - means[a]).abs().total_cmp(&(v - means[b]).abs())).unwrap_or(0);
        resp[i * k + c] = 1.0;
    }
    let mut weights = vec![1.0 / k as f64; k];
    let mut vars = vec![VAR_FLOOR; k];
    let mut ll_prev = f64::NEG_INFINITY;
    let mut ll = f64::NEG_INFINITY;
    for it in 0..=params.max_iterations {
        // M step.
        for c in 0..k {
            let nc: f64 = (0..x.len()).map(|i| wx[i] * resp[i * k + c]).sum();
            if nc < 1e-12 {
                weights[c] = 1e-12;
                vars[c] = 1.0;
                continue;
            }
            weights[c] = nc / n;
            means[c] = (0..x.len()).map(|i| wx[i] * resp[i * k + c] * x[i]).sum::<f64>() / nc;
            vars[c] = ((0..x.len()).map(|i| wx[i] * resp[i * k + c] * (x[i] - means[c]).powi(2)).sum::<f64>() / nc)
                .max(VAR_FLOOR);
        }
        if it == params.max_iterations {
            break;
        }
        // E step.
        ll = 0.0;
        for (i, v) in x.iter().enumerate() {
            let mut s = 0.0;
            for c in 0..k {
                let p = weights[c] * density(*v, means[c], vars[c]);
                resp[i * k + c] = p;
                s += p;
            }
            if s > 0.0 {
                for c in 0..k {
                    resp[i * k + c] /= s;
                }
                ll += wx[i] * s.ln();
            } else {
                ll += -745.0 * wx[i];
            }
        }
        ll /= n;
        if (ll - ll_prev).abs() < params.tolerance {
            break;
        }
        ll_prev = ll;
    }
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| means[a].total_cmp(&means[b]).then(a.cmp(&b)));
    Gmm {
        weights: order.iter().map(|&c| weights[c]).collect(),
        means: order.iter().map(|&c| means[c]).collect(),
        variances: order.iter().map(|&c| vars[c]).collect(),
        log_likelihood: ll,
    }
}

/// Bins of the EM: the values' range cut into this many equal bins.
const BINS: usize = 1024;

/// The values gathered into [`BINS`] bins over their range: each non-empty bin as (mean of its values, count). EM
/// on these weighted bin means costs per bin, not per value (20,992 faces → at most 1,024 bins); the bins are
/// 1/1024 of the range wide, far below any component's spread, so the fit is that of the values. Fewer values than
/// bins are used as they are.
fn bins(x: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (lo, hi) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    if x.len() <= BINS || hi <= lo {
        return (x.to_vec(), vec![1.0; x.len()]);
    }
    let mut sum = vec![0.0; BINS];
    let mut count = vec![0.0; BINS];
    for &v in x {
        let b = (((v - lo) / (hi - lo)) * BINS as f64) as usize;
        let b = b.min(BINS - 1);
        sum[b] += v;
        count[b] += 1.0;
    }
    (0..BINS).filter(|&b| count[b] > 0.0).map(|b| (sum[b] / count[b], count[b])).unzip()
}

/// Fits a `k`-component mixture to the values. Same values and seed, same fit.
pub fn fit_gmm(x: &[f64], k: usize, params: &GmmParams) -> Result<Gmm> {
    if k == 0 || params.starts == 0 {
        return Err(PerceptError::InvalidParameter { name: "k", message: "at least one cluster and one start".into() });
    }
    if x.len() < k {
        return Err(PerceptError::TooFewPoints { what: "Gaussian mixture", needed: k, got: x.len() });
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(PerceptError::InvalidParameter { name: "values", message: "a non-finite value".into() });
    }
    let (bx, bw) = bins(x);
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let mut best: Option<Gmm> = None;
    for _ in 0..params.starts {
        let g = em(&bx, &bw, kmeanspp(x, k, &mut rng), params);
        if best.as_ref().is_none_or(|b| g.log_likelihood > b.log_likelihood) {
            best = Some(g);
        }
    }
    Ok(best.expect("at least one start"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_separated_clusters_are_found() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let x: Vec<f64> = (0..600)
            .map(|i| {
                if i % 3 == 0 {
                    0.8 + 0.02 * (rng.random::<f64>() - 0.5)
                } else {
                    0.2 + 0.04 * (rng.random::<f64>() - 0.5)
                }
            })
            .collect();
        let g = fit_gmm(&x, 2, &GmmParams::default()).unwrap();
        assert!((g.means[0] - 0.2).abs() < 0.01 && (g.means[1] - 0.8).abs() < 0.01, "{:?}", g.means);
        assert!((g.weights[0] - 2.0 / 3.0).abs() < 0.01);
        assert!(g.probabilities(0.21)[0] > 0.99 && g.probabilities(0.79)[1] > 0.99);
        assert_eq!(g, fit_gmm(&x, 2, &GmmParams::default()).unwrap());
    }
}
