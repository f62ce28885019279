//! The camera model of Kak (C, a, H, V), calibration of a camera from known 3D points, and
//! binocular stereo triangulation. Knows nothing of robots: points are millimetres in whatever
//! frame the calibration points were measured in (ARNIE uses the robot-base frame).
