//! What a run hands its outputs (the recording, the progress bar, tests) at every output
//! frame: the frame itself and a read-only view of the state it was made from.

use crate::fluid::Fluid;
use crate::particles::Particles;
use crate::scene::Scene;
use crate::summary::Frame;

/// The state behind a frame.
#[derive(Clone, Copy)]
pub struct View<'a> {
    pub scene: &'a Scene,
    /// `None` without particles.
    pub particles: Option<&'a Particles>,
    /// `None` without a fluid.
    pub fluid: Option<&'a Fluid>,
    /// Steps taken so far.
    pub steps: u64,
}

/// Receives every output frame as it is made.
pub trait FrameSink {
    fn frame(&mut self, view: &View, frame: &Frame);
}
