#pragma once
// Runs a mission file against a live safenav over API v1 (docs/api.md § "Headless missions"):
// each goal step is one `goal` op, waits are waited out on the client's clock, parameter steps
// are `set_params`. The per-goal report is measured from the state stream (subscribed at the
// server's full rate) and the server's events; the run stops at the first failed goal, refused
// command, emergency stop or lost connection.

#include <string>

#include "server/mission/api_client.hpp"
#include "server/mission/mission.hpp"

namespace safenav::server {

struct LiveOptions {
  std::string token;              ///< sent with {"op":"auth"} if the server asks for one
  double reply_timeout{10.0};     ///< [s] for hello, ack/error replies
  double roadmap_timeout{120.0};  ///< [s] waiting for the server's roadmap (start, rebuilds)
  double rate_hz{50.0};           ///< [Hz] state subscription (the loop publishes at 40 Hz)
};

/// Runs `mission` through `link` (connected, nothing received yet). Mission::initial_pose is
/// sent as set_pose_estimate before the first step; Mission::map is offline-only and ignored. Never
/// throws for what the server does: the outcome is MissionReport::end and the per-goal rows.
MissionReport run_live(const Mission& mission, ApiLink& link, const LiveOptions& options);

}  // namespace safenav::server
