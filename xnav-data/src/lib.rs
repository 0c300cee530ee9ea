//! Data on disk through polars: demonstration datasets (Parquet + JSON metadata), trial records
//! (Parquet) and the SR/SPL tables (CSV, Markdown, LaTeX).

#![warn(missing_docs)]

pub mod demos;
pub mod paper;
pub mod tables;
pub mod trials;
