//! The subcommands: each file parses its arguments, calls the library and prints.

pub mod bench;
pub mod copy;
pub mod demo;
pub mod evaluate;
pub mod features;
pub mod live;
pub mod live_status;
pub mod mimic;
pub mod motion;
pub mod options;
pub mod progress;
pub mod recognize;
pub mod report;
pub mod serve;
pub mod spotting;
pub mod synth;
pub mod track;
pub mod train;
