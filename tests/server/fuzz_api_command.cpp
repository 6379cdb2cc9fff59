// libFuzzer target `api_command`: any bytes as one client message. parse_command must never
// crash or throw, and whatever it accepts must satisfy the documented invariants; set_params
// values additionally go through the parameter table.

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "server/params/server_params.hpp"
#include "server/protocol/command.hpp"

namespace {
bool finite(const safenav::Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace safenav::server;
  static const auto table = make_param_table();
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const ParseResult result = parse_command(text);
  if (const auto* cmd = std::get_if<Command>(&result)) {
    if (!finite(cmd->pose)) std::abort();
    for (const auto& g : cmd->goals) {
      if (!finite(g)) std::abort();
    }
    if (cmd->goals.size() > protocol::kMaxMissionGoals) std::abort();
    if (cmd->reason.size() > protocol::kMaxReasonLength) std::abort();
    if (!(cmd->rate_hz >= protocol::kMinRateHz && cmd->rate_hz <= protocol::kMaxRateHz))
      std::abort();
    if (cmd->op == Op::SetParams) {
      const ServerParams before;
      ServerParams after = before;
      const ParamUpdate update = table.apply(before, cmd->values, &after);
      if (update.ok && !safenav::controller::validation_errors(after.controller).empty())
        std::abort();
      if (!update.ok && update.message.empty()) std::abort();
    }
  } else if (std::get<CommandError>(result).message.empty()) {
    std::abort();
  }
  return 0;
}
