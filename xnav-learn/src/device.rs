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
        other => Err(LearnError::Backend(format!(
            "backend {other:?} is not compiled into this build (compiled: {}); GPU backends need `--features cuda` or \
                `--features wgpu`",
            COMPILED.join(", ")
        ))),
    }
}

/// The device's random stream, held by one thread until the guard drops.
///
/// burn draws random tensors (initial weights, dropout masks) from one stream per backend,
/// shared by the whole process. Another thread that seeds it or draws from it in between would
/// change what this one draws, and the weights would depend on timing: a test that trained two
/// runs side by side saw exactly this, and a runner that loads a policy for an evaluation while a
/// student trains would do the same. Every seeding of the stream in xnav goes through here.
#[must_use = "the stream is held only while the guard lives"]
pub struct StreamGuard(#[allow(dead_code)] std::sync::MutexGuard<'static, ()>);

/// Takes the device's random stream and seeds it to `seed`; it stays this thread's until the
/// guard drops. Not reentrant: code holding the stream must not call [`seeded`].
pub fn hold_stream(device: &Device, seed: u64) -> StreamGuard {
    static STREAM: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let guard = STREAM.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    device.seed(seed);
    StreamGuard(guard)
}

/// Creates a module with the device's random stream seeded to `seed`, every parameter drawn.
///
/// burn draws a parameter lazily, at its first use: the module's parameters are all drawn here,
/// while this thread holds the stream (see [`hold_stream`]).
pub fn seeded<M: burn::module::Module>(device: &Device, seed: u64, init: impl FnOnce() -> M) -> M {
    struct Draw;
    impl burn::module::ModuleVisitor for Draw {
        fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<burn::tensor::Tensor<D>>) {
            let _ = param.val();
        }
    }
    let _stream = hold_stream(device, seed);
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
        fn map_float<const D: usize>(
            &mut self,
            param: burn::module::Param<burn::tensor::Tensor<D>>,
        ) -> burn::module::Param<burn::tensor::Tensor<D>> {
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
    let record = burn::store::ModuleRecord::from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes))
        .map_err(|e| LearnError::file(path, e))?;
    fresh.try_load_record(record).map_err(|e| LearnError::file(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::LinearConfig;
    use burn::tensor::{Distribution, Tensor};

    fn weights(layer: &burn::nn::Linear) -> Vec<f32> {
        layer.weight.val().into_data().try_to_vec::<f32>().unwrap()
    }

    #[test]
    fn a_seeded_module_is_the_same_while_another_thread_seeds_and_draws() {
        let device = Device::flex();
        let make = || weights(&seeded(&device, 7, || LinearConfig::new(64, 64).init(&device)));
        let alone = make();
        let stop = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|s| {
            s.spawn(|| {
                let mut k = 0;
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    let _stream = hold_stream(&device, k);
                    let _ = Tensor::<2>::random([8, 8], Distribution::Default, &device).into_data();
                    k += 1;
                }
            });
            let same = (0..200).all(|_| make() == alone);
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
            assert!(same, "another thread's seeding changed a seeded module's weights");
        });
    }

    /// A matrix product larger than 64 × 64 (below that gemm's k block is a fixed 512) with an
    /// inner dimension of several k blocks, and a long sum, with the bits the patched kernels give
    /// (vendor/README.md): the same on every x86-64 CPU with AVX2 and FMA, whatever its caches or
    /// AVX-512. With the caches pinned to a 48 KiB 12-way L1 instead, the product's bits differ
    /// (measured). A failure here means the smoke snapshots and the tables will not reproduce on
    /// this machine either.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_flex_kernels_round_the_same_on_every_x86_64_cpu() {
        if !(std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")) {
            eprintln!("skipped: the pinned bits are those of x86-64 with AVX2 and FMA");
            return;
        }
        let device = Device::flex();
        let (m, k, n) = (128, 1500, 72);
        let values = |len: usize, phase: f32| (0..len).map(|i| (i as f32 * 0.37 + phase).sin()).collect::<Vec<f32>>();
        let lhs = Tensor::<2>::from_data(burn::tensor::TensorData::new(values(m * k, 0.0), [m, k]), &device);
        let rhs = Tensor::<2>::from_data(burn::tensor::TensorData::new(values(k * n, 1.0), [k, n]), &device);
        let product = lhs.clone().matmul(rhs).into_data().try_to_vec::<f32>().unwrap();
        let sum = lhs.sum().into_data().try_to_vec::<f32>().unwrap();
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
        assert_eq!(
            (bits(&product[..4]), bits(&sum)),
            (vec![3206823718, 3210239067, 3211818772, 3211068537], vec![1082334589]),
            "product {:?}, sum {:?}",
            &product[..4],
            sum
        );
    }
}
