//! How a student network's random parameters begin, and the normal rows its learned queries and
//! positions start from.

use burn::module::Param;
use burn::prelude::*;

/// How a network's random parameters begin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParameterStart {
    /// Drawn from the device's random stream as the network is built (inside
    /// [`crate::device::seeded`]).
    Drawn,
    /// Left for a saved file to fill ([`crate::device::load_module`]): nothing is drawn, so
    /// building the network needs no hold of the stream and never waits for a training that
    /// holds it.
    Unloaded,
}

/// A [rows, d] parameter of N(0, std²). A fresh network draws it at once, not lazily: fresh
/// networks have always drawn these before their lazily initialised layers, and the policies
/// trained so far are reproducible only while that order holds.
pub(crate) fn normal_rows(rows: usize, d: usize, std: f64, start: ParameterStart, device: &Device) -> Param<Tensor<2>> {
    match start {
        ParameterStart::Drawn => {
            Param::from_tensor(Tensor::random([rows, d], burn::tensor::Distribution::Normal(0.0, std), device))
        }
        ParameterStart::Unloaded => burn::nn::Initializer::Normal { mean: 0.0, std }.init([rows, d], device),
    }
}
