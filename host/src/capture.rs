//! The one capture path: two cameras, one 8-bit frame buffer, set_camera / vmask / snap.
