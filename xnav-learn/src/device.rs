//! The burn device by name. Only `flex` is built by default; `cuda` and `wgpu` need the cargo
//! features of the same names (`cargo build --release --features xnav-bench/cuda`).

use burn::prelude::Device;

pub const COMPILED: &[&str] = &[
    "flex",
    #[cfg(feature = "cuda")]
    "cuda",
    #[cfg(feature = "wgpu")]
    "wgpu",
];

pub fn device(name: &str) -> Result<Device, String> {
    match name {
        "flex" | "cpu" => Ok(Device::flex()),
        #[cfg(feature = "cuda")]
        "cuda" => Ok(Device::cuda(0)),
        #[cfg(feature = "wgpu")]
        "wgpu" => Ok(Device::wgpu(burn::prelude::DeviceKind::default())),
        other => Err(format!(
            "backend {other:?} is not compiled into this build (compiled: {}); GPU backends need `--features cuda` or `--features wgpu`",
            COMPILED.join(", ")
        )),
    }
}
