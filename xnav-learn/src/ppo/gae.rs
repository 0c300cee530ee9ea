//! Generalised advantage estimation (Schulman et al. 2016), as rsl_rl computes it: a timeout
//! is not a terminal state, so its reward is bootstrapped with the value of the state it ended in
//! (folded into the reward by the caller); any episode end stops the recursion.

/// Advantages and returns of a rollout stored step-major (`[step][env]`).
///
/// `dones[t][e]` says the episode of env `e` ended at step `t`; `last_values` are the values of
/// the observations after the final step.
pub fn gae(
    rewards: &[Vec<f64>],
    values: &[Vec<f64>],
    dones: &[Vec<bool>],
    last_values: &[f64],
    gamma: f64,
    lambda: f64,
) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let steps = rewards.len();
    let envs = last_values.len();
    let mut advantages = vec![vec![0.0; envs]; steps];
    let mut running = vec![0.0; envs];
    for t in (0..steps).rev() {
        for e in 0..envs {
            let next_value = if t + 1 < steps { values[t + 1][e] } else { last_values[e] };
            let not_done = if dones[t][e] { 0.0 } else { 1.0 };
            let delta = rewards[t][e] + not_done * gamma * next_value - values[t][e];
            running[e] = delta + not_done * gamma * lambda * running[e];
            advantages[t][e] = running[e];
        }
    }
    let returns = advantages.iter().zip(values).map(|(a, v)| a.iter().zip(v).map(|(a, v)| a + v).collect()).collect();
    (advantages, returns)
}

/// Mean and (population) standard deviation.
pub fn mean_std(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = values.clone().count().max(1) as f64;
    let mean = values.clone().sum::<f64>() / n;
    let var = values.map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_is_the_td_error() {
        let (a, r) = gae(&[vec![1.0]], &[vec![0.5]], &[vec![false]], &[2.0], 0.9, 0.95);
        assert!((a[0][0] - (1.0 + 0.9 * 2.0 - 0.5)).abs() < 1e-12);
        assert!((r[0][0] - (1.0 + 0.9 * 2.0)).abs() < 1e-12);
    }

    #[test]
    fn hand_computed_two_steps_with_lambda() {
        // δ1 = 1 + 0.5·3 − 2 = 0.5; δ0 = 0 + 0.5·2 − 1 = 0; A0 = δ0 + 0.5·0.5·δ1 = 0.125.
        let (a, _) =
            gae(&[vec![0.0], vec![1.0]], &[vec![1.0], vec![2.0]], &[vec![false], vec![false]], &[3.0], 0.5, 0.5);
        assert!((a[1][0] - 0.5).abs() < 1e-12);
        assert!((a[0][0] - 0.125).abs() < 1e-12);
    }

    #[test]
    fn an_episode_end_cuts_bootstrapping_and_the_recursion() {
        // Step 0 ends an episode: its advantage is r − V, whatever follows.
        let (a, _) =
            gae(&[vec![1.0], vec![100.0]], &[vec![0.25], vec![7.0]], &[vec![true], vec![false]], &[9.0], 0.99, 0.95);
        assert!((a[0][0] - 0.75).abs() < 1e-12);
    }

    #[test]
    fn envs_are_independent() {
        let (a, _) = gae(&[vec![1.0, 0.0]], &[vec![0.0, 0.0]], &[vec![false, true]], &[1.0, 5.0], 1.0, 1.0);
        assert_eq!(a[0], vec![2.0, 0.0]);
    }
}
