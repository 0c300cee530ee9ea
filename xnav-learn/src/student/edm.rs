//! The EDM formulation of diffusion (Karras et al. 2022, "Elucidating the design space of
//! diffusion-based generative models"), as Diffusion Policy uses it here: the noise schedule, the
//! preconditioning of the denoiser, the training noise levels and loss weight, and the
//! deterministic samplers (Euler; Heun = EDM Algorithm 1). Pure functions over plain vectors, so
//! they are tested against hand-computed values and a known target; the network plugs in as the
//! denoiser closure.

use xnav_core::config::method::{EdmSchedule, EdmSolver};

/// The preconditioning of EDM Table 1: D(x; σ) = c_skip x + c_out F(c_in x; c_noise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preconditioning {
    /// Weight of the noisy input in the denoised output.
    pub c_skip: f64,
    /// Weight of the network's output.
    pub c_out: f64,
    /// Scale of the network's input.
    pub c_in: f64,
    /// The noise level as the network sees it (ln σ / 4).
    pub c_noise: f64,
}

/// EDM's preconditioning at noise level `sigma` for data of standard deviation `sigma_data`.
pub fn preconditioning(sigma: f64, sigma_data: f64) -> Preconditioning {
    let total = sigma * sigma + sigma_data * sigma_data;
    Preconditioning {
        c_skip: sigma_data * sigma_data / total,
        c_out: sigma * sigma_data / total.sqrt(),
        c_in: 1.0 / total.sqrt(),
        c_noise: 0.25 * sigma.ln(),
    }
}

/// λ(σ) = (σ² + σ_data²) / (σ σ_data)²: the loss weight that makes the effective training target
/// of F unit-variance at every noise level.
pub fn loss_weight(sigma: f64, sigma_data: f64) -> f64 {
    (sigma * sigma + sigma_data * sigma_data) / (sigma * sigma_data).powi(2)
}

/// The `n` noise levels of EDM's sampling schedule, largest first, followed by 0:
/// σ_i = (σ_max^{1/ρ} + i/(n−1) (σ_min^{1/ρ} − σ_max^{1/ρ}))^ρ.
pub fn karras_sigmas(n: usize, schedule: &EdmSchedule) -> Vec<f64> {
    let (lo, hi) = (schedule.sigma_min.powf(1.0 / schedule.rho), schedule.sigma_max.powf(1.0 / schedule.rho));
    let mut sigmas: Vec<f64> = (0..n)
        .map(|i| {
            let t = if n > 1 { i as f64 / (n - 1) as f64 } else { 0.0 };
            (hi + t * (lo - hi)).powf(schedule.rho)
        })
        .collect();
    sigmas.push(0.0);
    sigmas
}

/// Network evaluations per sample for `steps` sampler steps.
pub fn evaluations(solver: EdmSolver, steps: usize) -> usize {
    match solver {
        EdmSolver::Euler => steps,
        // Heun's correction is skipped on the last step, which ends at σ = 0.
        EdmSolver::Heun => (2 * steps).saturating_sub(1),
    }
}

/// Integrates the probability-flow ODE from `x` (noise of standard deviation σ_0) down to σ = 0
/// along `sigmas` (as [`karras_sigmas`] gives them). `denoise(x, σ)` is D(x; σ) for every value
/// of `x`. Returns the sample and the number of denoiser evaluations.
pub fn sample(
    mut x: Vec<f64>,
    sigmas: &[f64],
    solver: EdmSolver,
    denoise: &mut dyn FnMut(&[f64], f64) -> Vec<f64>,
) -> (Vec<f64>, usize) {
    let mut evaluations = 0;
    for pair in sigmas.windows(2) {
        let (s, next) = (pair[0], pair[1]);
        let d = denoise(&x, s);
        evaluations += 1;
        let slope: Vec<f64> = x.iter().zip(&d).map(|(x, d)| (x - d) / s).collect();
        let euler: Vec<f64> = x.iter().zip(&slope).map(|(x, k)| x + (next - s) * k).collect();
        x = match solver {
            EdmSolver::Heun if next > 0.0 => {
                let d2 = denoise(&euler, next);
                evaluations += 1;
                x.iter()
                    .zip(&slope)
                    .zip(euler.iter().zip(&d2))
                    .map(|((x, k1), (e, d2))| x + (next - s) * 0.5 * (k1 + (e - d2) / next))
                    .collect()
            }
            _ => euler,
        };
    }
    (x, evaluations)
}

#[cfg(test)]
mod tests {
    use super::*;
    use xnav_core::rng::Rng;

    fn schedule() -> EdmSchedule {
        EdmSchedule { sigma_min: 0.002, sigma_max: 80.0, sigma_data: 0.5, rho: 7.0 }
    }

    #[test]
    fn preconditioning_matches_hand_computed_values() {
        // σ = 0.5 = σ_data: σ² + σ_d² = 0.5.
        let p = preconditioning(0.5, 0.5);
        assert!((p.c_skip - 0.5).abs() < 1e-12);
        assert!((p.c_out - 0.25 / 0.5f64.sqrt()).abs() < 1e-12);
        assert!((p.c_in - 1.0 / 0.5f64.sqrt()).abs() < 1e-12);
        assert!((p.c_noise - 0.25 * 0.5f64.ln()).abs() < 1e-12);
        // σ = 2, σ_d = 0.5: total 4.25.
        let p = preconditioning(2.0, 0.5);
        assert!((p.c_skip - 0.25 / 4.25).abs() < 1e-12);
        assert!((p.c_out - 1.0 / 4.25f64.sqrt()).abs() < 1e-12);
        assert!((loss_weight(2.0, 0.5) - 4.25).abs() < 1e-12);
        // The weighted target of F has unit variance at every level: c_out² λ = 1.
        for sigma in [0.01, 0.3, 5.0, 80.0] {
            let p = preconditioning(sigma, 0.5);
            assert!((p.c_out * p.c_out * loss_weight(sigma, 0.5) - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn the_schedule_runs_from_sigma_max_to_sigma_min_then_zero() {
        let s = karras_sigmas(10, &schedule());
        assert_eq!(s.len(), 11);
        assert!((s[0] - 80.0).abs() < 1e-9 && (s[9] - 0.002).abs() < 1e-12 && s[10] == 0.0);
        assert!(s.windows(2).all(|w| w[0] > w[1]));
        // ρ = 7 spends most steps at small σ: the middle level is far below the arithmetic mean.
        assert!(s[5] < 2.0, "{}", s[5]);
        assert_eq!((evaluations(EdmSolver::Euler, 10), evaluations(EdmSolver::Heun, 10)), (10, 19));
    }

    /// The exact denoiser of a mixture of two narrow Gaussians: E[x₀ | x] at noise level σ.
    fn mixture_denoiser(weights: [f64; 2], means: [f64; 2], spread: f64) -> impl FnMut(&[f64], f64) -> Vec<f64> {
        move |x: &[f64], sigma: f64| {
            let var = spread * spread + sigma * sigma;
            x.iter()
                .map(|&x| {
                    let like: Vec<f64> =
                        (0..2).map(|k| weights[k] * (-(x - means[k]).powi(2) / (2.0 * var)).exp()).collect();
                    let total: f64 = like.iter().sum::<f64>().max(1e-300);
                    (0..2).map(|k| like[k] / total * (means[k] + spread * spread / var * (x - means[k]))).sum()
                })
                .collect()
        }
    }

    #[test]
    fn the_sampler_reproduces_both_modes_in_their_proportions() {
        let s = schedule();
        let sigmas = karras_sigmas(10, &s);
        let mut rng = Rng::new(3);
        let noise: Vec<f64> = (0..4000).map(|_| rng.normal() * s.sigma_max).collect();
        for solver in [EdmSolver::Heun, EdmSolver::Euler] {
            let (x, evals) =
                sample(noise.clone(), &sigmas, solver, &mut mixture_denoiser([0.3, 0.7], [-1.0, 1.0], 0.05));
            assert_eq!(evals, evaluations(solver, 10));
            // Which mode a sample went to is its sign; both solvers must split 30 / 70.
            let right = x.iter().filter(|&&v| v > 0.0).count() as f64 / x.len() as f64;
            assert!((right - 0.7).abs() < 0.03, "{solver:?}: {right:.3} of the samples in the right mode");
            // And the samples must sit on the modes, not between them: Heun's second order
            // gets there in 10 steps; Euler's first order leaves a few per cent in between.
            let near = x.iter().filter(|&&v| (v.abs() - 1.0).abs() < 0.2).count() as f64 / x.len() as f64;
            let floor = if solver == EdmSolver::Heun { 0.98 } else { 0.9 };
            assert!(near > floor, "{solver:?}: {near:.3} within 0.2 of a mode");
        }
    }
}
