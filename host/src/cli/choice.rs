//! The command line's named choices (`--strategy`, `--green`, `--sim-rig`): clap value enums
//! that map onto the library's own types, so no library type carries a clap derive.

use clap::builder::{PossibleValue, TypedValueParser};
use clap::error::ErrorKind;
use clap::ValueEnum;

use crate::session::Policy;
#[cfg(feature = "sim")]
use crate::sim::{GreenPreset, SimRigKind};

/// `--strategy`: how the session chooses its next putt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Strategy {
    /// The seed's heuristics: half-difference angle, roll correction, strategy change.
    Arnie,
    /// Every try the same as the first: the baseline feedback is measured against.
    NoFeedback,
    /// Plan every putt on the simulator's true green with the true scatter (simulated rigs).
    Oracle,
    /// Plan every putt on a green model learned from the session's own tracked putts.
    Learned,
}

impl From<Strategy> for Policy {
    fn from(s: Strategy) -> Policy {
        match s {
            Strategy::Arnie => Policy::Arnie,
            Strategy::NoFeedback => Policy::NoFeedback,
            Strategy::Oracle => Policy::Oracle,
            Strategy::Learned => Policy::Learned,
        }
    }
}

/// `--green`: a named simulated green (see [`GreenPreset`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Green {
    /// The simulator's default world: a lab green that reproduces the seed's rates.
    Default,
    /// A strongly breaking outdoor green and a rigidly clamped putter.
    Rough,
    /// A tour green: Stimp 11.5 ft, 1–3 % slopes, a tier and a false front; rigid putter.
    Tour,
    /// A flat green, with the standard strike and base errors.
    Flat,
    /// Flat and noise-free: perfect strikes, exact turns, noise-free cameras.
    #[value(alias = "flat-ideal")]
    Ideal,
}

#[cfg(feature = "sim")]
impl From<Green> for GreenPreset {
    fn from(g: Green) -> GreenPreset {
        match g {
            Green::Default => GreenPreset::Default,
            Green::Rough => GreenPreset::Rough,
            Green::Tour => GreenPreset::Tour,
            Green::Flat => GreenPreset::Flat,
            Green::Ideal => GreenPreset::Ideal,
        }
    }
}

/// `--sim-rig`: which in-process simulated rig plays the holes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SimRig {
    /// The controller firmware behind the wire protocol, rendered frames and the vision.
    Rendered,
    /// The true cup and ball projected into the cameras with pixel noise.
    Fast,
}

#[cfg(feature = "sim")]
impl From<SimRig> for SimRigKind {
    fn from(r: SimRig) -> SimRigKind {
        match r {
            SimRig::Rendered => SimRigKind::Rendered,
            SimRig::Fast => SimRigKind::Fast,
        }
    }
}

/// A value parser for a value enum whose error lists the known names (`invalid value 'mars' for
/// '--green <GREEN>': known: default, rough, flat, ideal`), as `arnie sim` has always said, and
/// whose help lists them too. `ignore_case` keeps `arnie sim --strategy` case-blind as before.
#[derive(Debug, Clone, Copy)]
pub struct Known<T> {
    ignore_case: bool,
    kind: std::marker::PhantomData<fn() -> T>,
}

impl<T> Known<T> {
    pub fn exact() -> Self {
        Known {
            ignore_case: false,
            kind: std::marker::PhantomData,
        }
    }

    pub fn ignore_case() -> Self {
        Known {
            ignore_case: true,
            kind: std::marker::PhantomData,
        }
    }
}

impl<T: ValueEnum + Clone + Send + Sync + 'static> TypedValueParser for Known<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<T, clap::Error> {
        let text = value.to_string_lossy();
        T::from_str(&text, self.ignore_case).map_err(|_| {
            let names: Vec<String> = T::value_variants()
                .iter()
                .filter_map(|v| v.to_possible_value())
                .map(|p| p.get_name().to_string())
                .collect();
            let flag = arg.map_or_else(|| "value".to_string(), |a| a.to_string());
            clap::Error::raw(
                ErrorKind::InvalidValue,
                format!(
                    "invalid value '{text}' for '{flag}': known: {}\n",
                    names.join(", ")
                ),
            )
            .with_cmd(cmd)
        })
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        Some(Box::new(
            T::value_variants()
                .iter()
                .filter_map(|v| v.to_possible_value()),
        ))
    }
}
