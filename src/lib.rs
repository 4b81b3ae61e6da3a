//! The Sporadic app: egui state and panels (`app`) and the job runner (`runner`), shared by
//! the desktop binary, the web build and the Web Worker. Numerics live in `sporadic-core`;
//! nothing here computes.

pub mod app;
pub mod runner;

pub use app::SporadicApp;
