//! Data on disk through polars: demonstration datasets (Parquet + JSON metadata), trial records
//! (Parquet), the SR/SPL tables (CSV, Markdown, LaTeX), what the trials did (failures, SR by
//! geodesic band) and the cells over replicates.

#![warn(missing_docs)]

pub mod demos;
pub mod diagnostics;
pub mod paper;
pub mod replicates;
pub mod tables;
pub mod trials;
