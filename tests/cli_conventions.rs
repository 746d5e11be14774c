//! The conventions of command-line tools: mistyped subcommands, version,
//! help with examples, shell completions, manual pages, colour.
