//! A hand-written reference controller: turn towards the goal, dodge what is in front.
//!
//! It is the yardstick a learned policy should beat (it cannot plan detours), and the
//! controller of the demo before a trained model is at hand.

/// "Turn to goal, dodge" on the standard observation layout (sectors, then goal distance,
/// heading error, v, ω). Returns an action in `[-1, 1]²`.
pub fn goal_seeker(obs: &[f64], sectors: usize) -> [f64; 2] {
    let s = &obs[..sectors];
    let heading = obs[sectors + 1];
    let mid = sectors / 2;
    let band = (sectors / 5).max(1);
    let front = s[mid.saturating_sub(band)..(mid + band).min(sectors)]
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let right = s[..mid].iter().copied().fold(f64::INFINITY, f64::min);
    let left = s[mid..].iter().copied().fold(f64::INFINITY, f64::min);
    let mut w = (1.5 * heading).clamp(-1.0, 1.0);
    let mut v = if heading.abs() > 1.0 {
        0.0
    } else {
        1.0 - heading.abs()
    };
    if front < 0.9 {
        // Something ahead: slow down and turn to the more open side.
        v = v.min(((front - 0.45) / 0.9).clamp(0.0, 1.0));
        w = if left > right { 1.0 } else { -1.0 };
    }
    [2.0 * v - 1.0, w]
}
