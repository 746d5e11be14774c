//! Reading `.ray` text: preprocessor, lexer, syntax tree, parser.

pub mod ast;
pub mod lexer;
pub mod number;
pub mod parser;
pub mod parts;
pub mod preprocess;
pub mod token;
