//! Data on disk through polars: demonstration datasets (Parquet + JSON metadata).

pub mod demos;
