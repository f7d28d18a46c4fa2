//! Step 2 of the orchestration: the one pass over a packet's events that feeds every stage's
//! share.

use super::Tracker;
use crate::config::EgoMotionSource;
use crate::fast_path::Prior;
use crate::fast_path::direction::PlaneFit;
use crate::packet::EventPacket;
use crate::region::{PixelRegion, RegionScan, SCAN_BLOCK};

impl Tracker {
    /// Step 2: the one pass over the packet's events, over the union of the regions the two
    /// pathways' shares need; past `max_events_near_target` events in it, one in `s` of them
    /// (an even subsample, counted). Returns the plane fit, when the direction is estimated so.
    pub(super) fn scan_packet(
        &mut self,
        packet: &EventPacket<'_>,
        prior: &Prior,
    ) -> Option<PlaneFit> {
        let target = self.target_state();
        let imu = self.imu_velocity(packet, prior.predicted);
        let initialized = self.fast.is_initialized();
        let mut slow = self
            .slow
            .begin_scan(packet, initialized, prior.predicted, &target);
        let mut fast = self.fast.begin_scan(packet, prior);
        let union = slow.region().union(fast.region());
        let mut ego = self.config.ablation.ego_motion.then(|| {
            let side = self.box_size.0.max(self.box_size.1);
            let exclude = PixelRegion::around(
                prior.predicted.0,
                prior.predicted.1,
                0.5 * self.config.ego_motion.exclusion_box_scale * side,
                self.sensor,
            );
            let secs = (packet.end_micros() - packet.start_micros()) as f32 * 1e-6;
            let use_events = self.config.ego_motion.source != EgoMotionSource::Imu;
            self.ego.begin_scan(imu, use_events, exclude, union, secs)
        });
        let (xs, ys, ts) = (packet.x(), packet.y(), packet.timestamp_micros());
        let ps = packet.polarity();
        let budget = self.config.fast_path.max_events_near_target;
        let (stride, skipped) = if xs.len() > budget {
            let near = RegionScan::count_inside(xs, ys, union);
            let stride = near.div_ceil(budget).max(1);
            (stride, near - near.div_ceil(stride))
        } else {
            (1, 0)
        };
        // Block by block, each share narrows the block's indices to its own regions without a
        // branch, then runs on those: the regions overlap in no pattern a predictor could learn.
        self.scan
            .for_each_block_inside_every(xs, ys, union, stride, |base, inside, spare| {
                let end = (base + SCAN_BLOCK).min(xs.len());
                let block = (&xs[base..end], &ys[base..end], &ts[base..end]);
                let inside = match &mut ego {
                    Some(ego) => ego.take(block, inside),
                    None => inside,
                };
                slow.take(block, inside, spare);
                fast.take(block, &ps[base..end], inside, spare);
            });
        let (stats, fit, event_velocity) = fast.finish(xs.len(), skipped);
        self.fast.set_event_velocity(event_velocity);
        self.diagnostics.filter = stats;
        if let Some(ego) = ego {
            self.diagnostics.ego_motion = ego.finish();
        }
        fit
    }
}
