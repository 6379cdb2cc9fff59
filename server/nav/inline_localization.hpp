#pragma once
// The localization port run synchronously: offer() updates the filter at once and try_latest()
// always has the result. For the offline mission runner and tests, where simulated time must
// not race a thread (deterministic runs); the live server uses LocalizationWorker instead.

#include <cstdint>

#include "server/nav/localization_core.hpp"
#include "server/nav/localization_port.hpp"

namespace safenav::server {

class InlineLocalization final : public LocalizationPort {
 public:
  explicit InlineLocalization(localization::LocalizationParams params = {}, std::uint64_t seed = 1)
      : core_(params, seed) {}

  bool offer(const LocalizationInput& input) override {
    core_.use(input);
    return true;
  }
  bool try_latest(std::uint64_t* seen, LocalizationOutput* out) const override {
    if (core_.output().sequence == *seen) return false;
    *out = core_.output();
    *seen = out->sequence;
    return true;
  }
  const localization::LocalizationParams& params() const override { return core_.params(); }

  LocalizationCore& core() { return core_; }
  const LocalizationCore& core() const { return core_; }

 private:
  LocalizationCore core_;
};

}  // namespace safenav::server
