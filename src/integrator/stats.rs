//! Counters of what the integrators traced and what they skipped, summed over tiles (each tile
//! counts privately, so the hot loop has no atomics).

use serde::Serialize;

/// Rays traced by kind, and work skipped with the reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Stats {
    pub camera_rays: u64,
    /// Packets of camera rays: `camera_rays` over W of them is the lanes' occupancy.
    pub camera_packets: u64,
    /// Camera rays that hit nothing (the pixel sample stops at once).
    pub camera_misses: u64,
    /// Occlusion rays towards sampled light points.
    pub shadow_rays: u64,
    /// Closest-hit rays of the direction estimators (grid, Fibonacci, uniform, cosine).
    pub direction_rays: u64,
    /// Closest-hit rays that continue a path (BSDF sampling).
    pub bounce_rays: u64,
    /// Light samples whose emitter faces away from the receiver.
    pub skipped_emitter_facing_away: u64,
    /// Light samples below the receiver's horizon.
    pub skipped_receiver_facing_away: u64,
    /// Light samples on the receiver's own triangle (the point is the emitter itself).
    pub skipped_self: u64,
    /// Light samples whose L_e · f_r is zero (black emitter channel product or black BSDF).
    pub skipped_zero_contribution: u64,
    /// Shading points where no estimator work was done: black BSDF, or no light in the scene.
    pub skipped_shading_points: u64,
    /// Paths ended at a black BSDF.
    pub paths_ended_black: u64,
    /// Paths ended because the sampled direction carried nothing (below the surface, f = 0).
    pub paths_ended_zero_throughput: u64,
    /// Paths ended by Russian roulette.
    pub paths_ended_roulette: u64,
}

impl Stats {
    /// All rays traced.
    pub fn rays(&self) -> u64 {
        self.camera_rays + self.shadow_rays + self.direction_rays + self.bounce_rays
    }

    /// Adds another tile's counters.
    pub fn add(&mut self, o: &Stats) {
        self.camera_rays += o.camera_rays;
        self.camera_packets += o.camera_packets;
        self.camera_misses += o.camera_misses;
        self.shadow_rays += o.shadow_rays;
        self.direction_rays += o.direction_rays;
        self.bounce_rays += o.bounce_rays;
        self.skipped_emitter_facing_away += o.skipped_emitter_facing_away;
        self.skipped_receiver_facing_away += o.skipped_receiver_facing_away;
        self.skipped_self += o.skipped_self;
        self.skipped_zero_contribution += o.skipped_zero_contribution;
        self.skipped_shading_points += o.skipped_shading_points;
        self.paths_ended_black += o.paths_ended_black;
        self.paths_ended_zero_throughput += o.paths_ended_zero_throughput;
        self.paths_ended_roulette += o.paths_ended_roulette;
    }
}
