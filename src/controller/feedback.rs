//! Contact feedback into the CPG: an addition beyond the paper (off by
//! default, `contactFeedback`), after Righetti & Ijspeert, "Pattern generators
//! with sensory feedback for the control of quadruped locomotion", ICRA 2008,
//! sec. III-B, applied to this project's oscillator (eqs. 1-3 with the
//! errata; z > 0 stance, z < 0 swing, x drives the hip).
//!
//! The switches of a leg's cycle are where z changes sign: **lift-off**
//! (stance to swing, z from > 0 to < 0, at the posterior extreme x = −A) and
//! **touch-down** (swing to stance, z from < 0 to > 0, at the anterior extreme
//! x = +A). With the leg's measured normal foot force F and `loadThreshold`
//! F_th, the leg is *loaded* when F > F_th, and:
//!
//! 1. **Hold at lift-off while loaded** (Righetti & Ijspeert 2008: the stance
//!    to swing transition is stopped as long as the leg still carries load,
//!    i.e. until the other legs have taken it over).
//! 2. **Hold at touch-down until loaded** (ibid.: the swing to stance
//!    transition is stopped as long as the foot has not touched the ground).
//!    This hold is armed only once the leg has been loaded at least once, so
//!    that an FMU with no force connected (all forces 0) is never held.
//! 3. **Fast transition to stance on early contact** (ibid.: u = −sign(y)·F,
//!    a large push toward stance when the foot touches the ground during
//!    swing): in the second half of swing (z < 0, x > 0) a loaded leg gets
//!    ż += `touchdownRate`.
//!
//! A hold switches off the held oscillator's rotation and coupling, so that
//! ẋ = α(μ − r²)x, ż = α(μ − r²)z: its phase stays where it is, one internal
//! step before the switch, while its radius keeps converging (Righetti &
//! Ijspeert cancel the rotation and coupling terms of ż, u = −ωx − Σ_j k_ij y_j,
//! which near the switch, z ≈ 0, is the same hold). The other legs run on
//! and their coupling to the held leg slows them, which is how the gait
//! waits. No hold lasts longer than `maxHoldTime` (an addition: the leg is
//! then released and passes the switch), so that the CPG never freezes,
//! whatever the force signal.
//!
//! With feedback on and no force ever above the threshold, none of the three
//! rules acts: the outputs are those of the paper's CPG, bit for bit.

use nalgebra::Vector2;

/// A switch of a leg's cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Switch {
    /// Stance to swing: z from > 0 to ≤ 0.
    LiftOff,
    /// Swing to stance: z from < 0 to ≥ 0.
    TouchDown,
}

impl Switch {
    /// The switch crossed when z goes from `z0` to `z1`, if any.
    #[must_use]
    pub fn crossed(z0: f64, z1: f64) -> Option<Self> {
        if z0 > 0.0 && z1 <= 0.0 {
            Some(Self::LiftOff)
        } else if z0 < 0.0 && z1 >= 0.0 {
            Some(Self::TouchDown)
        } else {
            None
        }
    }

    /// The next switch of an oscillator at z (a held one sits just before it).
    #[must_use]
    pub fn ahead(z: f64) -> Self {
        if z > 0.0 {
            Self::LiftOff
        } else {
            Self::TouchDown
        }
    }

    /// Whether a leg is held at this switch: rule 1 (lift-off while loaded)
    /// and rule 2 (touch-down while not loaded, once the leg has been loaded).
    #[must_use]
    pub fn holds(self, loaded: bool, loaded_once: bool) -> bool {
        match self {
            Self::LiftOff => loaded,
            Self::TouchDown => !loaded && loaded_once,
        }
    }
}

/// The contact feedback's state of one leg.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Hold {
    /// The oscillator is held at a switch.
    pub held: bool,
    /// How long it has been held at this switch, s (reset when it passes a switch).
    pub held_s: f64,
    /// The leg has been loaded at least once (arms the touch-down hold).
    pub loaded_once: bool,
}

/// What the feedback does to one oscillator over an internal step.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Gate {
    /// Rotation and coupling off (a hold).
    pub hold: bool,
    /// Added to ż, rad/s (rule 3).
    pub push: f64,
}

/// Rule 3: the push toward stance of a loaded leg in the second half of
/// swing (z < 0, x > 0), rad/s.
#[must_use]
pub fn push(q: &Vector2<f64>, loaded: bool, touchdown_rate: f64) -> f64 {
    if loaded && q.y < 0.0 && q.x > 0.0 {
        touchdown_rate
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn switches_and_their_holds() {
        assert_eq!(Switch::crossed(0.01, -0.01), Some(Switch::LiftOff));
        assert_eq!(Switch::crossed(-0.01, 0.0), Some(Switch::TouchDown));
        assert_eq!(Switch::crossed(0.01, 0.02), None);
        assert!(Switch::LiftOff.holds(true, false));
        assert!(!Switch::LiftOff.holds(false, true));
        assert!(Switch::TouchDown.holds(false, true));
        assert!(
            !Switch::TouchDown.holds(false, false),
            "not armed without any load"
        );
        assert!(!Switch::TouchDown.holds(true, true));
        assert_eq!(push(&Vector2::new(0.1, -0.05), true, 2.0), 2.0);
        assert_eq!(
            push(&Vector2::new(-0.1, -0.05), true, 2.0),
            0.0,
            "first half of swing"
        );
        assert_eq!(push(&Vector2::new(0.1, -0.05), false, 2.0), 0.0);
    }
}
