//! Putting sessions: the closed loop of find cup, aim, stroke, track, learn.
