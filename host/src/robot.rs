//! Host-side drivers for the arm and base controllers over a byte transport.
