//! Converters between `.ray` and other scene formats (planned).
//!
//! Each format will be a folder with a front end (reading into the one
//! [`crate::scene`] model) and/or a back end (writing the model), chosen by
//! file extension: `converters/{rayshade,gltf,obj}/{front,back}.rs`. Nothing
//! is implemented yet; `rayshade convert` does not exist.
