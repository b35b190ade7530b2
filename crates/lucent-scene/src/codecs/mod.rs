//! The decoders of the extensions that store a model's data compressed or in another
//! format: one module per extension. Decoding is not GPU work, so it lives here; the GPU
//! crates read what these modules hand out.

pub mod meshopt;
