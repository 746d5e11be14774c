//! Eric Haines' Neutral File Format (NFF): the reader (`read`).

pub mod read;
