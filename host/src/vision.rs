//! Finding the cup and the ball in grey frames (seed §7–8).
//!
//! The cup is matt black on a green: scan bottom-up (from the robot outward) for dark pixels,
//! threshold the neighbourhood of each candidate with its own histogram (the cup covers well
//! under 1 % of a frame and a real green is shaded, so a global threshold splits the green
//! itself; the seed's optimal threshold assumes a bimodal histogram, which only a window around
//! the cup has), follow the blob's border (Pavlidis), and accept it when its own evidence (dark
//! against the green beside it, solid, a near-horizontal ellipse, smooth) and its size fit a cup
//! at that image row: the row's expected cup (nominal mount or calibration) or, without a
//! calibration, a cup seen from some mount of a [`MountPrior`]. The ball is white: grey > 250.

pub mod ball;
pub mod border;
pub mod cup;
pub mod geometry;
pub mod ground;
pub mod histogram;
pub mod mount;
pub mod synth;

pub use ball::{
    find_ball, find_ball_in_rows, find_ball_where, row_max, trigger_crossing,
    trigger_crossing_band, BallDetection, BALL_LEVEL,
};
pub use cup::{CupDetection, CupFinder, CupFinderConfig, CupSearch, Rejected, Rejection};
pub use geometry::{CameraGeometry, ExpectedCup, ExpectedSizes, RowExtent};
pub use histogram::{
    binarise_bright, binarise_dark, optimal_threshold, otsu_threshold, Histogram, Rect, Threshold,
    ThresholdMethod,
};
pub use mount::{ImpliedMount, MountPrior, RowBounds};
