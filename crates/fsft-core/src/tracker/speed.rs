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
    pub(super) fn start_moving(&mut self, prior: &Prior) {
        if !self.config.ablation.speed_adaptation {
            return;
        }
        let Some((vx, vy)) = self.fast.event_velocity() else {
            return;
        };
        let adapted = self.speed_adapted(prior.dt_secs);
        if adapted.window_micros >= self.config.fast_path.window_micros {
            return;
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
    }

    /// With the speed adaptation and a window it shortened: the measurement moved forward by
    /// the predicted velocity over half the window. The window's on pixels stand for its middle
    /// time, so the measurement lags by `speed × window / 2`; the shortened window holds that
    /// lead to a quarter of the box side (`speed.window_blur_box_sides / 2`), so it cannot run
    /// away with the velocity (the constant 12 ms window's lead could, see `Refinement`).
    pub(super) fn lead(&self, m: Measurement, prior: &Prior) -> Measurement {
        let window = self.fast.window_micros();
        if !self.config.ablation.speed_adaptation || window >= self.config.fast_path.window_micros {
            return m;
        }
        let Some((vx, vy)) = prior.velocity else {
            return m;
        };
        let half = 0.5e-6 * window as f32;
        Measurement {
            position: (m.position.0 + vx * half, m.position.1 + vy * half),
            ..m
        }
    }

    /// The speed adaptation for a packet of `dt_secs`: from the larger of the Kalman speed and
    /// the speed of the last packet's events near the target (the constants without it).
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
        let events = self.fast.event_velocity().map_or(0.0, |(x, y)| x.hypot(y));
        let speed = vx.hypot(vy).max(events);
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
