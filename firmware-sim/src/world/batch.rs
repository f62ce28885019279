//! Many candidate putts from one address, for planners: rest points, closest approach to the
//! cup and holed flags, written into a slice the caller owns.
//!
//! Nothing here allocates or spawns: a planner that wants two cores splits its slices across
//! its own threads, sharing one [`PuttRoller`] (it is `Sync`: a shared green and copies).

use super::roll::{PuttResult, PuttRoller};

/// One candidate putt: the ball's launch speed and direction on the green.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Launch speed, mm/s (the ball leaves the face sliding without spin).
    pub speed_mm_s: f64,
    /// World frame, radians from +X towards +Y.
    pub direction_rad: f64,
}

/// A batch that cannot be rolled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum BatchError {
    #[error("{candidates} candidate putts but room for {results} results")]
    LengthMismatch { candidates: usize, results: usize },
    #[error("candidate putt {index} has a non-finite speed or direction")]
    NotFinite { index: usize },
    #[error("the address is not a finite point on the green")]
    BadAddress,
}

impl PuttRoller<'_> {
    /// Roll every candidate from `from_mm` with the fast integrator, result `i` for candidate
    /// `i`. Checks every input before rolling any, so on error `results` is untouched.
    pub fn roll_batch(
        &self,
        from_mm: [f64; 2],
        candidates: &[Candidate],
        results: &mut [PuttResult],
    ) -> Result<(), BatchError> {
        if candidates.len() != results.len() {
            return Err(BatchError::LengthMismatch {
                candidates: candidates.len(),
                results: results.len(),
            });
        }
        if !(from_mm[0].is_finite() && from_mm[1].is_finite()) {
            return Err(BatchError::BadAddress);
        }
        if let Some(index) = candidates
            .iter()
            .position(|c| !(c.speed_mm_s.is_finite() && c.direction_rad.is_finite()))
        {
            return Err(BatchError::NotFinite { index });
        }
        for (c, r) in candidates.iter().zip(results.iter_mut()) {
            *r = self.roll(from_mm, c.speed_mm_s, c.direction_rad);
        }
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::world::ball::{BallConfig, Hole};
    use crate::world::cup::CupConfig;
    use crate::world::green::{Green, GreenConfig};

    fn empty() -> PuttResult {
        PuttResult::EMPTY
    }

    fn hole_at(c: [f64; 2]) -> Hole {
        Hole {
            centre_mm: c,
            config: CupConfig::default(),
        }
    }

    #[test]
    fn batch_agrees_with_single_putts_and_splits_across_threads() {
        let green = Green::generate(&GreenConfig::default(), 1).unwrap();
        let roller =
            PuttRoller::new(&green, Some(hole_at([0.0, 3_000.0])), BallConfig::default()).unwrap();
        // Six speeds from short to long, ten lines from 8 cm left to 8 cm right at the cup.
        let cands: Vec<Candidate> = (0..60)
            .map(|i| Candidate {
                speed_mm_s: 2_000.0 + 200.0 * f64::from(i % 6),
                direction_rad: std::f64::consts::FRAC_PI_2 + 0.006 * (f64::from(i / 6) - 4.5),
            })
            .collect();
        let mut out = vec![empty(); cands.len()];
        roller.roll_batch([0.0, 0.0], &cands, &mut out).unwrap();
        for (c, r) in cands.iter().zip(&out) {
            assert_eq!(*r, roller.roll([0.0, 0.0], c.speed_mm_s, c.direction_rad));
        }
        assert!(out.iter().any(|r| r.holed) && out.iter().any(|r| !r.holed));
        // And with the reference integrator's closest approaches and outcomes.
        for (c, r) in cands.iter().zip(&out) {
            let reference = roller.roll_reference([0.0, 0.0], c.speed_mm_s, c.direction_rad);
            assert_eq!(r.holed, reference.holed, "{c:?}");
            assert!((r.closest_mm - reference.closest_mm).abs() < 0.5, "{c:?}");
        }
        // The same batch split over two threads of the caller's gives the same results.
        let mut split = vec![empty(); cands.len()];
        let (ca, cb) = cands.split_at(17);
        let (oa, ob) = split.split_at_mut(17);
        std::thread::scope(|s| {
            s.spawn(|| roller.roll_batch([0.0, 0.0], ca, oa).unwrap());
            s.spawn(|| roller.roll_batch([0.0, 0.0], cb, ob).unwrap());
        });
        assert_eq!(split, out);
    }

    #[test]
    fn closest_approach_is_the_miss_distance_on_a_flat_green() {
        // Straight along +Y from the origin, the cup 80 mm to the side of the line at 2 m: the
        // closest approach is 80 mm, and the ball must roll past it.
        let green = Green::generate(&GreenConfig::flat(), 1).unwrap();
        let roller = PuttRoller::new(
            &green,
            Some(hole_at([80.0, 2_000.0])),
            BallConfig::default(),
        )
        .unwrap();
        let mut out = [empty(); 1];
        let c = [Candidate {
            speed_mm_s: 2_200.0,
            direction_rad: std::f64::consts::FRAC_PI_2,
        }];
        roller.roll_batch([0.0, 0.0], &c, &mut out).unwrap();
        let r = out[0];
        assert!(!r.holed && r.settled && r.rest_mm[1] > 2_100.0, "{r:?}");
        assert!((r.closest_mm - 80.0).abs() < 1e-6, "{r:?}");
        assert!(r.rest_mm[0].abs() < 1e-9, "{r:?}");
        // Too short: the closest approach is from where it stopped.
        let short = [Candidate {
            speed_mm_s: 1_200.0,
            ..c[0]
        }];
        roller.roll_batch([0.0, 0.0], &short, &mut out).unwrap();
        let r = out[0];
        let expect = (r.rest_mm[0] - 80.0).hypot(r.rest_mm[1] - 2_000.0);
        assert!(
            r.rest_mm[1] < 1_900.0 && (r.closest_mm - expect).abs() < 1e-9,
            "{r:?}"
        );
        // Holed dead straight: the closest approach is at most the cup radius.
        let roller =
            PuttRoller::new(&green, Some(hole_at([0.0, 2_000.0])), BallConfig::default()).unwrap();
        roller.roll_batch([0.0, 0.0], &c, &mut out).unwrap();
        assert!(
            out[0].holed && out[0].closest_mm <= 54.0 + 1e-9,
            "{:?}",
            out[0]
        );
    }

    #[test]
    fn bad_batches_are_refused_before_rolling() {
        let green = Green::generate(&GreenConfig::flat(), 1).unwrap();
        let roller = PuttRoller::new(&green, None, BallConfig::default()).unwrap();
        let c = [Candidate {
            speed_mm_s: f64::NAN,
            direction_rad: 0.0,
        }];
        let mut out = [empty(); 1];
        assert_eq!(
            roller.roll_batch([0.0, 0.0], &c, &mut out),
            Err(BatchError::NotFinite { index: 0 })
        );
        assert_eq!(
            roller.roll_batch([0.0, 0.0], &c, &mut []),
            Err(BatchError::LengthMismatch {
                candidates: 1,
                results: 0
            })
        );
        assert_eq!(
            roller.roll_batch([f64::INFINITY, 0.0], &c, &mut out),
            Err(BatchError::BadAddress)
        );
        assert_eq!(out[0], empty());
    }
}
