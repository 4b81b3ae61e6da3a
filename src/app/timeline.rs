//! The shared time cursor: one instant every time plot marks and the block diagram reads.
//! Hovering a time plot scrubs it; Play animates one path through time (the whole horizon in
//! about fifteen seconds). The values at the cursor are read from the first displayed path
//! of the Monte-Carlo the plots show; nothing is computed here.

use sporadic_core::SimulationReport;

use super::diagram::Signals;

/// Seconds of wall time a played path takes, whatever its horizon.
pub const PLAY_SECONDS: f64 = 15.0;

#[derive(Clone, Debug, Default)]
pub struct Timeline {
    pub cursor: Option<f64>,
    pub playing: bool,
    /// The frame time of the last animation step.
    last: Option<f64>,
}

impl Timeline {
    /// Starts or stops playing; playing again after the end starts over.
    pub fn play(&mut self, on: bool, horizon: f64) {
        self.playing = on;
        self.last = None;
        if on && self.cursor.is_none_or(|t| t >= horizon) {
            self.cursor = Some(0.0);
        }
    }

    /// Moves the cursor (a scrub stops playing).
    pub fn scrub(&mut self, t: f64, horizon: f64) {
        self.playing = false;
        self.cursor = Some(t.clamp(0.0, horizon.max(0.0)));
    }

    /// Advances a playing cursor to the frame time `now`; true while it keeps playing.
    pub fn tick(&mut self, now: f64, horizon: f64) -> bool {
        if !self.playing || horizon <= 0.0 {
            return false;
        }
        let dt = self.last.map_or(0.0, |last| (now - last).clamp(0.0, 0.25));
        self.last = Some(now);
        let t = self.cursor.unwrap_or(0.0) + dt * horizon / PLAY_SECONDS;
        if t >= horizon {
            self.cursor = Some(horizon);
            self.playing = false;
            return false;
        }
        self.cursor = Some(t);
        true
    }
}

/// The signals of the first displayed path at time `t` (first output component).
pub fn signals_at(sim: &SimulationReport, t: Option<f64>) -> Signals {
    let Some(t) = t else {
        return Signals::default();
    };
    let Some(path) = sim.observer.displayed.first() else {
        return Signals::default();
    };
    let i = sim
        .time
        .partition_point(|x| *x < t)
        .min(sim.time.len().saturating_sub(1));
    let first = |rows: &[Vec<f64>]| rows.get(i).and_then(|r| r.first()).copied();
    let last_sample = path
        .jumps
        .iter()
        .take_while(|j| j.time <= t)
        .last()
        .and_then(|j| Some((j.time, *j.sampled_e_p.first()?)));
    let flash_window = (sim.horizon / 60.0).max(1e-9);
    Signals {
        time: Some(t),
        y_w: first(&path.y_w),
        y_p: first(&path.y_p),
        e_p: first(&path.e_p),
        e_p_hat: first(&path.e_p_hat),
        u: first(&path.u),
        last_sample,
        flash: last_sample.is_some_and(|(tk, _)| t - tk < flash_window),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn playing_runs_the_horizon_in_play_seconds_and_stops_at_the_end() {
        let mut tl = Timeline::default();
        tl.play(true, 20.0);
        assert_eq!(tl.cursor, Some(0.0));
        let mut now = 0.0;
        while tl.tick(now, 20.0) {
            now += 0.1;
            assert!(now < 2.0 * PLAY_SECONDS, "it ends");
        }
        assert_eq!(tl.cursor, Some(20.0));
        assert!((now - PLAY_SECONDS).abs() < 0.3, "{now}");
        tl.scrub(5.0, 20.0);
        assert!(!tl.playing);
        assert_eq!(tl.cursor, Some(5.0));
    }
}
