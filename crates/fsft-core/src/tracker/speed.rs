//! The speed adaptation's share of the orchestration (config `speed`, switch
//! `ablation.speed_adaptation`): the window, noise and reach for the packet, the start of a fast
//! target, and the measurement's lead.

use super::Tracker;
use crate::config::SpeedAdapted;
use crate::fast_path::{Measurement, Prior};

impl Tracker {
    /// Before the template is first built, with the speed adaptation: when the events at the
    /// box already move fast enough for a shorter window (a target that crosses its size in
    /// milliseconds), the window is shortened before the template is cut from it and the
    /// Kalman filter starts at the events' velocity, with a velocity uncertainty of half its
    /// speed (a slow target starts at rest, as without it).
    ///
    /// The initial box stands for the first packet's start; [`Start::Moving`] carries where
    /// the events' velocity took it since, while that is within `speed.max_reach_px` of it
    /// (the farthest the search can reach).
    pub(super) fn start_moving(&mut self, prior: &Prior) -> Start {
        if !self.config.ablation.speed_adaptation {
            return Start::AtRest;
        }
        let Some((vx, vy)) = self.fast.event_velocity() else {
            return Start::AtRest;
        };
        let adapted = self.speed_adapted(prior.dt_secs);
        if adapted.window_micros >= self.config.fast_path.window_micros {
            return Start::AtRest;
        }
        self.fast
            .adapt(adapted.window_micros, adapted.max_radius_px);
        self.fast.fill_region(prior.predicted, prior.now_micros);
        if self.config.ablation.kalman {
            let mut stds = self.config.kalman.initial_stds();
            stds[1] = stds[1].max(0.5 * vx.hypot(vy));
            self.kalman.reset_moving(prior.predicted, (vx, vy), &stds);
        }
        self.diagnostics.window_micros = adapted.window_micros;
        let reach = self.config.speed.max_reach_px;
        let carried = self
            .initial
            .filter(|_| self.config.ablation.kalman)
            .and_then(|(t0, (x0, y0))| {
                let secs = (prior.now_micros - t0) as f32 * 1e-6;
                (secs > 0.0 && vx.hypot(vy) * secs <= reach)
                    .then_some((x0 + vx * secs, y0 + vy * secs))
            });
        Start::Moving { carried }
    }

    /// With the speed adaptation and a window it shortened: the measurement moved forward by
    /// the predicted velocity over half the window. The window's on pixels stand for its middle
    /// time, so the measurement lags by `speed × window / 2`; the shortened window holds that
    /// lead to a quarter of the box side (`speed.window_blur_box_sides / 2`), so it cannot run
    /// away with the velocity (the constant 12 ms window's lead could, see `Refinement`).
    pub(super) fn lead(&self, m: Measurement, prior: &Prior) -> Measurement {
        let (dx, dy) = self.lead_px(prior);
        Measurement {
            position: (m.position.0 + dx, m.position.1 + dy),
            ..m
        }
    }

    /// The lead [`Self::lead`] adds, px (zero unless the speed adaptation shortened the window).
    pub(super) fn lead_px(&self, prior: &Prior) -> (f32, f32) {
        if !self.window_shortened() {
            return (0.0, 0.0);
        }
        let window = self.fast.window_micros();
        let Some((vx, vy)) = prior.velocity else {
            return (0.0, 0.0);
        };
        let half = 0.5e-6 * window as f32;
        (vx * half, vy * half)
    }

    /// With no measurement this packet: when the start at the events' velocity
    /// ([`Self::start_moving`] with the first template) moved the prediction past the box in
    /// one packet and found nothing there, the events that gave it were not the target's (a
    /// background that moved): the filter returns to rest where it began. Returns whether it
    /// did.
    pub(super) fn undo_leapt_start(&mut self, prior: &Prior) -> bool {
        let side = self.box_size.0.max(self.box_size.1);
        let leapt = |&(_, v): &((f32, f32), (f32, f32))| v.0.hypot(v.1) * prior.dt_secs >= side;
        let Some((start, _)) = self.moving_start.take().filter(leapt) else {
            return false;
        };
        let k = &self.config.kalman;
        self.kalman.reset(start, &k.initial_stds());
        self.observed_speed_px_per_sec = 0.0;
        self.position = start;
        self.keep_on_sensor();
        true
    }

    /// For a fast target (the speed adaptation shortened the window): how far its motion
    /// smears events gathered over `span_micros` along each axis, px (the Kalman velocity's
    /// components over the span; zero for a slow target, whose blur over the constant window
    /// is a small part of its size, and without the speed adaptation).
    pub(super) fn blur_px(&self, span_micros: i64) -> (f32, f32) {
        if !self.window_shortened() {
            return (0.0, 0.0);
        }
        let (vx, vy) = self.velocity();
        let secs = span_micros as f32 * 1e-6;
        (secs * vx.abs(), secs * vy.abs())
    }

    /// Whether the speed adaptation shortened this packet's window (a fast target).
    pub(super) fn window_shortened(&self) -> bool {
        self.config.ablation.speed_adaptation
            && self.fast.window_micros() < self.config.fast_path.window_micros
    }

    /// Whether the Kalman speed alone makes the target fast: fast enough for the speed
    /// adaptation to shorten the window (the events' speed may say so for a packet when
    /// another object passes through the neighbourhood; the filter's speed is the target's).
    pub(super) fn kalman_says_fast(&self) -> bool {
        let (vx, vy) = self.velocity();
        let side = self.box_size.0.max(self.box_size.1);
        let f = &self.config.fast_path;
        self.config.ablation.speed_adaptation
            && vx.hypot(vy) * f.window_micros as f32 * 1e-6
                > self.config.speed.window_blur_box_sides * side
    }

    /// The speed adaptation for a packet of `dt_secs`: from the larger of the Kalman speed and
    /// the speed of the last packet's events near the target, which once the template is built
    /// counts up to `speed.max_event_speed_ratio` times the Kalman speed (the constants
    /// without it). While the target goes unobserved the Kalman speed is at least the one of
    /// the last accepted measurement: the coasting velocity decays
    /// (`fast_path.coast_velocity_tau_micros`), and with it the window would lengthen back to
    /// a slow target's, and the reach shrink, within a tenth of a second, so a fast target
    /// missed for a few packets could never be matched again.
    pub(super) fn speed_adapted(&self, dt_secs: f32) -> SpeedAdapted {
        let f = &self.config.fast_path;
        if !self.config.ablation.speed_adaptation {
            return SpeedAdapted {
                window_micros: f.window_micros,
                noise_scale: 1.0,
                min_radius_px: 0.0,
                max_radius_px: f.max_search_radius_px,
            };
        }
        let (vx, vy) = self.velocity();
        let mut kalman = vx.hypot(vy);
        if self.misses > 0 {
            kalman = kalman.max(self.observed_speed_px_per_sec);
        }
        let mut events = self.fast.event_velocity().map_or(0.0, |(x, y)| x.hypot(y));
        // The cap holds when the last packet's neighbourhood held something besides the
        // target's blob, or could not say (a lone target's events are its own).
        if self.fast.is_initialized() && self.fast.other_near() != Some(false) {
            events = events.min(self.config.speed.max_event_speed_ratio * kalman);
        }
        let speed = kalman.max(events);
        let side = self.box_size.0.max(self.box_size.1);
        self.config.speed.adapt(
            speed,
            side,
            dt_secs,
            (
                f.window_micros,
                self.config.kalman.acceleration_std_px_per_s2,
                f.max_search_radius_px,
            ),
        )
    }
}

/// How [`Tracker::start_moving`] started the filter before the first template.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Start {
    /// At rest at the box (a slow target, or no velocity from the events).
    AtRest,
    /// At the events' velocity from the box; `carried`: where that velocity took the initial
    /// box since the first packet's start, when within reach (and with the Kalman filter).
    Moving { carried: Option<(f32, f32)> },
}
