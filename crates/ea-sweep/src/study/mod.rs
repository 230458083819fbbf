//! Questions as values: one [`Study`] answers every (question × mission × draws).
//!
//! A front end converts its arguments into a [`crate::request::Request`] (what to fly) and a
//! [`Question`] (what to ask of it), resolves the request, and hands both, with the Monte Carlo
//! draws if any, to [`Study::new`], which states every "applies only to" rule once and refuses
//! with one line. [`Study::run`] holds the one match on (question, mission kind, draws) and
//! returns an [`Answer`]: the headline in words, named typed tables, the bands, the warnings and
//! the figure's data, which the CLI and Python render generically. So a question or a mission
//! is added here once, and both front ends get it with the same words and numbers.
//!
//! | question | full discharge | fixed leg | segments |
//! |---|---|---|---|
//! | [`Question::Lifetime`] | cycle history; bands of each life | flight history; bands | flight history (voltage, resistance); bands, end-reason odds |
//! | [`Question::Sweep`] over speed | lives per speed (× capacities); bands per row | flights per speed; bands per row | lives per speed; bands per row |
//! | [`Question::Sweep`] over power scale | refused | refused | lives per scale; bands per row |
//! | [`Question::Optimize`] | most range / endurance (Brent); bands of the optimum | most flights over a grid, best battery per speed, crossovers; bands | the same, over the cruise speed of the segments that take the study speed; bands |
//!
//! The engine room (missions at many speeds, lives of every fade law, the checks and warnings
//! their lives call for) is [`engine`], re-exported here.

mod answer;
pub mod engine;
mod question;
mod run;
mod text;

pub use answer::{Answer, Bands, Content, Figure, PythonView, Section, TextRole};
pub use engine::*;
pub use question::{Axis, Question, Speeds};
pub use run::{CLOSED_FORM_WORK, MARCHED_FLIGHT_WORK, MAX_DRAW_WORK, Study};
