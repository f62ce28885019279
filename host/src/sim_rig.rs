//! The simulated rig in-process: the world, both controllers and the cameras on a virtual clock.
