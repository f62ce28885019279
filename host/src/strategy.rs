//! Aim, stroke planning from the putter table, and feedback after a miss.
