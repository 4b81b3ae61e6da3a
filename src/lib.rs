//! The Sporadic app: egui state and panels (`app`), shared by the desktop binary and the web
//! build. Numerics live in `sporadic-core`; nothing here computes.

pub mod app;

pub use app::SporadicApp;
