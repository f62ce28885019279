//! ARNIE's wire contract: the messages both controllers understand, how they are framed on a
//! serial line, and the link state machine that makes every command run exactly once, in order.
//! The byte layout is specified in `SPEC.md` beside this crate.
#![no_std]
