//! An expert that navigates on its group's learned locomotion (Isaac Lab's hierarchical
//! navigation, `experts.groups[].learned_locomotion`): its outputs are a forward speed and a yaw
//! rate, and the group's locomotion policy, frozen, turns each into the 12 joint targets the
//! robot steps with. Every place that executes an expert's actions goes through [`joint_commands`],
//! so training, its evaluation, the demonstrations, the on-policy labels and the trials execute
//! the same composition.

use xnav_core::task::env::VecEnv;

use super::checkpoint::ExpertPolicy;

/// The joint targets that `locomotion` gives each of `venv`'s robots for its `[forward, yaw]`
/// command.
pub fn walk_commands(locomotion: &ExpertPolicy, venv: &VecEnv, commands: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut observations = Vec::new();
    venv.walk_observations_into(commands, &mut observations);
    locomotion.act(&observations)
}

/// What the robots of `venv` execute for their experts' raw outputs `raw`: each environment's
/// [`xnav_core::task::env::NavEnv::expert_command`], walked by `locomotion` where the experts
/// command a learned locomotion.
///
/// # Panics
/// If the environments walk on a learned locomotion and `locomotion` is `None`: the setups that
/// build such environments load the policy first ([`super::setup::ExpertSetup::locomotion`]).
pub fn joint_commands(venv: &mut VecEnv, raw: &[Vec<f64>], locomotion: Option<&ExpertPolicy>) -> Vec<Vec<f64>> {
    let commands = venv.expert_commands(raw);
    walked(venv, commands, locomotion)
}

/// `commands` (an expert's or its controller's, as [`xnav_core::task::env::NavEnv::expert_command`]
/// gives them) walked by `locomotion` where `venv`'s robots walk on one, else as they are.
///
/// # Panics
/// As [`joint_commands`].
pub fn walked(venv: &VecEnv, commands: Vec<Vec<f64>>, locomotion: Option<&ExpertPolicy>) -> Vec<Vec<f64>> {
    if !venv.walks_on_locomotion() {
        return commands;
    }
    let locomotion = locomotion.expect("an expert on learned locomotion is set up with its locomotion policy");
    walk_commands(locomotion, venv, &commands)
}
