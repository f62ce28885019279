//! The putt log: one JSON Lines record per putt, appended and fsynced, and its robust reader.
