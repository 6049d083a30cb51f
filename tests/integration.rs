//! The integration tests, one module a file, in one test binary: one link instead of twenty, and
//! the files' tests share the test threads instead of running one binary after another.
//! `cargo test --release --test integration live_cli::` runs one file's tests. The browser tests
//! are a binary of their own (`--test serve_browser`): they run alone, since a loaded machine
//! drops the fake camera's frames.

mod common;
mod serve_common;
#[path = "live/streams.rs"]
mod streams;

mod classifiers;
mod cli;
mod copy;
mod egogestar;
mod features_oracle;
mod hmm_oracle;
mod holistic;
mod learned;
mod live;
mod live_cli;
mod live_signs;
mod parsers;
mod recognize;
mod report;
mod robot;
mod serve;
mod serve_load;
mod source;
mod spotting;
mod synth;
mod timeseries;
mod track;
