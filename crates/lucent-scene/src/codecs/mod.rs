//! The decoders of the extensions that store a model's data compressed or in another
//! format, one module per extension, and the choice of the image a texture shows
//! (`texture`). Decoding is not GPU work, so it lives here; the GPU crates read what these
//! modules hand out.

pub mod basisu;
pub mod draco;
pub mod meshopt;
pub mod texture;
pub mod webp;
