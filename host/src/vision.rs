//! Finding the cup and the ball in grey frames.
