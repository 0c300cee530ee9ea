//! The burn device by name. Only `flex` is built by default; `cuda` and `wgpu` need the cargo
//! features of the same names (`cargo build --release --features xnav-bench/cuda`).

use burn::prelude::Device;

use crate::error::LearnError;

/// The backends compiled into this build.
pub const COMPILED: &[&str] = &[
    "flex",
    #[cfg(feature = "cuda")]
    "cuda",
    #[cfg(feature = "wgpu")]
    "wgpu",
];

/// The burn device of backend `name` (`flex`, or `cuda`/`wgpu` where compiled).
pub fn device(name: &str) -> Result<Device, LearnError> {
    match name {
        "flex" | "cpu" => Ok(Device::flex()),
        #[cfg(feature = "cuda")]
        "cuda" => Ok(Device::cuda(0)),
        #[cfg(feature = "wgpu")]
        "wgpu" => Ok(Device::wgpu(burn::prelude::DeviceKind::default())),
        other => Err(LearnError::Backend(format!("backend {other:?} is not compiled into this build (compiled: {}); GPU backends need `--features cuda` or `--features wgpu`", COMPILED.join(", ")))),
    }
}

/// Creates a module with the device's random stream seeded to `seed`, every parameter drawn.
///
/// burn draws initial weights from one random stream per device, shared by the whole process,
/// and draws them lazily, at a parameter's first use. Two models used at the same time on two
/// threads would interleave their draws, and the weights would depend on timing (a test that
/// trains two runs side by side saw exactly this). The lock makes seeding and drawing every
/// parameter one step; every creation of parameters in xnav goes through it.
pub fn seeded<M: burn::module::Module>(device: &Device, seed: u64, init: impl FnOnce() -> M) -> M {
    struct Draw;
    impl burn::module::ModuleVisitor for Draw {
        fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<burn::tensor::Tensor<D>>) {
            let _ = param.val();
        }
    }
    static INIT: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _guard = INIT.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    device.seed(seed);
    let module = init();
    module.visit(&mut Draw);
    module
}

/// `module` with its parameters numbered 1, 2, … in the order the module visits them. burn
/// gives every parameter a random id, and a saved file records it: two runs that learn the same
/// weights would write policy files that differ in those bytes alone, and a file's hash could
/// not tell whether a rerun gave the same policy. Only for files no optimiser state refers to.
pub fn with_stable_ids<M: burn::module::Module>(module: M) -> M {
    struct Renumber(u64);
    impl burn::module::ModuleMapper for Renumber {
        fn map_float<const D: usize>(&mut self, param: burn::module::Param<burn::tensor::Tensor<D>>) -> burn::module::Param<burn::tensor::Tensor<D>> {
            self.0 += 1;
            let (_, value, _) = param.consume();
            burn::module::Param::initialized(burn::module::ParamId::from(self.0), value)
        }
    }
    module.map(&mut Renumber(0))
}

/// Loads a module's burnpack file fully into memory. burn's `load_file` reads tensors from the
/// file lazily, on first use: a policy loaded that way fails, or reads other weights, if its file
/// is removed or replaced afterwards (seen in a test here).
pub fn load_module<M: burn::module::Module>(fresh: M, path: &std::path::Path) -> Result<M, LearnError> {
    let bytes = std::fs::read(path).map_err(|e| LearnError::file(path, e))?;
    let record = burn::store::ModuleRecord::from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes)).map_err(|e| LearnError::file(path, e))?;
    fresh.try_load_record(record).map_err(|e| LearnError::file(path, e))
}
