//! Ball tracking: per-camera splines over time, synchronized stereo pairs, the 3D path.
