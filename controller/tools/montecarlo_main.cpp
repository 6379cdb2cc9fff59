// safenav_montecarlo: randomized closed-loop episodes (docs/controller.md §9).
// Run with --help for the options. Exit status 1 if any episode inside the stated bounds
// violated a clearance (1 mm tolerance), 2 on a usage error.

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "controller/tools/sim_world.hpp"

using namespace safenav::controller;

namespace {

/// One row of the table: a loop condition, how it is drawn per episode.
struct Condition {
  std::string name;
  bool within_bounds{true};  ///< violations here fail the run
  bool random{false};        ///< draw per episode within the bounds
  sim::LoopConditions fixed;
  double max_delay_param{-1.0};  ///< if >= 0, overrides max_actuation_delay
};

struct Tally {
  int episodes{0}, reached{0}, violations{0}, person_violations{0}, infeasible{0}, refused{0},
      stuck{0}, failed{0};
  // People, split by the people assumption (docs/controller.md §7, assumption 7).
  int people_within{0}, person_violations_within{0}, person_violations_within_creeping{0};
  int people_outside{0}, person_violations_outside{0}, contacts_outside{0},
      contacts_closing_outside{0};
  double worst_person_within{1e9};
  double worst{1e9}, worst_person{1e9};
  std::vector<double> times;
};

void add(Tally& t, const sim::Episode& ep, const sim::EpisodeResult& r) {
  ++t.episodes;
  t.reached += r.reached;
  t.violations += r.violated;
  t.person_violations += r.violated_person;
  t.infeasible += r.infeasible_steps > 0;
  t.refused += r.refused_steps > 0;
  t.stuck += r.stuck_steps > 0;
  t.failed += r.failed_steps > 0;
  t.worst = std::min(t.worst, r.min_clearance - r.z_reference);
  const double z_person = std::max(ep.params.z_safe, ep.params.z_safe_person);
  t.worst_person = std::min(t.worst_person, r.min_clearance_person - z_person);
  if (r.reached) t.times.push_back(r.time);
  const bool has_people = std::any_of(ep.circles.begin(), ep.circles.end(),
                                      [](const sim::Circle& c) { return c.person; });
  if (!has_people) return;
  if (r.person_assumption_held) {
    ++t.people_within;
    t.person_violations_within += r.violated_person_moving;
    t.person_violations_within_creeping += r.violated_person;
    t.worst_person_within =
        std::min(t.worst_person_within, r.min_clearance_person_moving - z_person);
  } else {
    ++t.people_outside;
    t.person_violations_outside += r.violated_person;
    t.contacts_outside += r.person_contact;
    t.contacts_closing_outside += r.person_contact_closing;
  }
}

std::string metres(double x) {
  if (x > 1e8) return "–";
  char b[32];
  std::snprintf(b, sizeof b, "%+.3f m", x);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Randomized closed-loop episodes of the CLF-CBF-QP controller (docs/controller.md §9).\n"
      "Prints a markdown table: one row per loop condition and law."};
  int episodes = 1000;
  std::uint64_t seed = 1;
  std::string heading = "tangent";
  int track = ControllerParams{}.track_obstacles;
  std::string scenario = "all";
  std::string suite = "bounds";
  bool baseline = true;
  bool verbose = false;
  std::string law_choice = "both";
  int only_row = -1;
  app.add_option("--episodes", episodes, "episodes per row (default 1000)")
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "first episode seed; episode e uses seed + e (default 1)");
  app.add_option("--heading", heading, "z2 heading")->check(CLI::IsMember({"tangent", "away"}));
  app.add_option("--track", track, "1: run the obstacle tracker (default 1)")
      ->check(CLI::Range(0, 1));
  std::vector<std::string> kinds{"all"};
  for (int k = 0; k < static_cast<int>(sim::Scenario::kCount); ++k) {
    kinds.push_back(sim::to_string(static_cast<sim::Scenario>(k)));
  }
  app.add_option("--scenario", scenario,
                 "episode kind, or all: episode e is kind e mod 7 (default all)")
      ->check(CLI::IsMember(kinds));
  app.add_option("--suite", suite,
                 "ideal: no delay only; bounds: ideal, random within the bounds, the worst "
                 "corner; outside: uninformed delays and delays beyond the bound (default "
                 "bounds)")
      ->check(CLI::IsMember({"ideal", "bounds", "outside", "delay_sweep", "full"}));
  app.add_flag("!--no-baseline", baseline, "skip the baseline rows (same as --law clf)");
  app.add_option("--law", law_choice, "which law to run (default both)")
      ->check(CLI::IsMember({"clf", "baseline", "both"}));
  app.add_option("--row", only_row, "run only this row of the suite (0-based; default all)");
  app.add_flag("--verbose", verbose, "print every violating episode");
  double max_person_speed = 2.0;
  app.add_option("--max-person-speed", max_person_speed,
                 "[m/s] people walk at 0.3 m/s to this (default 2.0)")
      ->check(CLI::Range(0.3, 5.0));
  double person_param = -1.0;
  app.add_option("--person-speed-param", person_param,
                 "[m/s] override the controller's person_speed_bound (0: the braking bound uses "
                 "the tracker's estimate alone, as before)")
      ->check(CLI::Range(0.0, 3.0));
  double person_speed_bound = sim::Episode{}.person_speed_bound;
  app.add_option("--person-speed-bound", person_speed_bound,
                 "[m/s] people assumption: person speed bound (default 1.0)")
      ->check(CLI::PositiveNumber);
  std::string laser_choice = "utm-30lx";
  app.add_option("--laser", laser_choice,
                 "utm-30lx (40 Hz, 270 deg) or urg-04lx (10 Hz, 240 deg, 4 m; scans every 4 "
                 "periods, max_scan_age_periods as configured) (default utm-30lx)")
      ->check(CLI::IsMember({"utm-30lx", "urg-04lx"}));
  CLI11_PARSE(app, argc, argv);

  std::vector<Condition> conditions;
  auto row = [&](std::string name, bool within, bool random, sim::LoopConditions fixed,
                 double max_delay_param = -1.0) {
    Condition c;
    c.name = std::move(name);
    c.within_bounds = within;
    c.random = random;
    c.fixed = fixed;
    c.max_delay_param = max_delay_param;
    conditions.push_back(c);
  };
  auto want = [&](const char* s) { return suite == s || suite == "full"; };
  if (want("ideal") || want("bounds")) row("no delay, fresh scans, exact speed", true, false, {});
  if (want("bounds")) {
    row("random within the bounds", true, true, {});
    row("100 ms delay, 50 ms lag, speed 10 % low, scan 75 ms old", true, false,
        {4, 0.05, -0.1, 3, true});
    row("100 ms delay, 50 ms lag, speed 10 % high, scan 75 ms old", true, false,
        {4, 0.05, 0.1, 3, true});
  }
  if (want("delay_sweep")) {
    // Violation size vs delay: the controller assumes the server's configured 50 ms (the
    // delay is wrong, the bound at its default), or is told the true delay with the bound
    // lifted to 0.5 s. The rest at the worst corner of the bounds.
    for (int k : {4, 6, 8, 12}) {
      sim::LoopConditions told_50ms{k, 0.05, -0.1, 3, false};
      told_50ms.assumed_delay = 0.05;
      row("delay " + std::to_string(25 * k) + " ms, controller assumes 50 ms", false, false,
          told_50ms);
      row("delay " + std::to_string(25 * k) + " ms told, bound lifted to 0.5 s", false, false,
          {k, 0.05, -0.1, 3, true}, 0.5);
    }
  }
  if (want("outside")) {
    for (int k : {1, 2, 4}) {
      row("delay " + std::to_string(25 * k) + " ms NOT passed to the controller", false, false,
          {k, 0.0, 0.0, 0, false});
    }
    for (int k : {6, 8, 12}) {
      row("delay " + std::to_string(25 * k) + " ms (beyond D = 100 ms, bound lifted)", false, false,
          {k, 0.05, -0.1, 3, true}, 0.5);
    }
  }

  std::printf(
      "| condition | law | episodes | goals reached | median time | clearance violations | "
      "worst (clearance − z_safe) | person violations (robot closing) | worst (clearance − "
      "z_safe_person) | episodes with Infeasible | with Stuck | refused |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  int bad = 0;
  std::vector<Tally> people;
  std::vector<std::string> people_names;
  if (!baseline) law_choice = "clf";
  for (std::size_t ci = 0; ci < conditions.size(); ++ci) {
    if (only_row >= 0 && static_cast<int>(ci) != only_row) continue;
    const Condition& cond = conditions[ci];
    for (int law = 0; law < 2; ++law) {
      if ((law == 0 && law_choice == "baseline") || (law == 1 && law_choice == "clf")) continue;
      Tally t;
      for (int e = 0; e < episodes; ++e) {
        const std::uint64_t s = seed + static_cast<std::uint64_t>(e);
        const auto kind =
            scenario == "all"
                ? static_cast<sim::Scenario>(e % static_cast<int>(sim::Scenario::kCount))
                : static_cast<sim::Scenario>(std::find(kinds.begin(), kinds.end(), scenario) -
                                             kinds.begin() - 1);
        sim::Episode ep = sim::scenario_episode(kind, s, max_person_speed);
        ep.params.avoid_heading = heading == "away" ? 0 : 1;
        ep.params.track_obstacles = track;
        ep.loop = cond.random ? sim::random_conditions(s, 4, 0.05, 0.1, 3) : cond.fixed;
        if (cond.max_delay_param >= 0.0) ep.params.max_actuation_delay = cond.max_delay_param;
        ep.baseline = law == 1;
        ep.person_speed_bound = person_speed_bound;
        if (person_param >= 0.0) ep.params.person_speed_bound = person_param;
        if (laser_choice == "urg-04lx") {
          // A 10 Hz scan every 4 periods, delivered up to 4 periods (100 ms) late: ages up to
          // 175 ms, within max_scan_age_periods (2) x 100 ms.
          ep.laser = sim::urg_04lx();
          if (cond.random) ep.loop = sim::random_conditions(s, 4, 0.05, 0.1, 4);
          if (!cond.random && ep.loop.scan_age_periods == 3) ep.loop.scan_age_periods = 4;
          ep.loop.scan_period_periods = 4;
        }
        const sim::EpisodeResult r = sim::run_episode(ep);
        add(t, ep, r);
        if (verbose && (r.violated || r.violated_person)) {
          std::printf(
              "VIOLATION %s %s seed=%llu kind=%s clearance-z=%.4f person-z=%.4f "
              "person_assumption=%d at t=%.2f s robot v=%.2f m/s contact=%d closing=%d\n",
              cond.name.c_str(), law ? "baseline" : "clf-cbf", static_cast<unsigned long long>(s),
              sim::to_string(kind), r.min_clearance - r.z_reference,
              r.min_clearance_person - std::max(ep.params.z_safe, ep.params.z_safe_person),
              r.person_assumption_held, r.person_violation_time, r.person_violation_speed,
              r.person_contact, r.person_contact_closing);
        }
      }
      std::sort(t.times.begin(), t.times.end());
      const double median = t.times.empty() ? 0.0 : t.times[t.times.size() / 2];
      std::printf("| %s | %s | %d | %d (%.1f %%) | %.1f s | %d | %s | %d | %s | %d | %d | %d |\n",
                  cond.name.c_str(), law ? "baseline (graceful + collision check)" : "CLF-CBF-QP",
                  t.episodes, t.reached, 100.0 * t.reached / std::max(1, t.episodes), median,
                  t.violations, metres(t.worst).c_str(), t.person_violations,
                  metres(t.worst_person).c_str(), t.infeasible, t.stuck, t.refused);
      std::fflush(stdout);
      people.push_back(t);
      people_names.push_back(cond.name + (law ? " (baseline)" : ""));
      if (law == 0 && cond.within_bounds)
        bad += t.violations + t.person_violations_within + t.failed;
    }
  }
  // People split by the assumption (speed <= bound, in view from the sight distance on).
  std::printf(
      "\npeople assumption: speed <= %.2f m/s, in view from a gap of %.2f m (default "
      "parameters)\n\n",
      person_speed_bound, sim::person_sight_distance(ControllerParams{}, person_speed_bound));
  std::printf(
      "| condition | people episodes within | person violations within (robot closing > 2 cm/s) "
      "| worst within | ... counting any closing > 1 mm/s | "
      "people episodes outside | person violations outside (robot closing) | contacts outside | "
      "contacts with the robot moving toward the person |\n|---|---|---|---|---|---|---|---|---|"
      "\n");
  for (std::size_t i = 0; i < people.size(); ++i) {
    const Tally& t = people[i];
    std::printf("| %s | %d | %d | %s | %d | %d | %d | %d | %d |\n", people_names[i].c_str(),
                t.people_within, t.person_violations_within, metres(t.worst_person_within).c_str(),
                t.person_violations_within_creeping, t.people_outside, t.person_violations_outside,
                t.contacts_outside, t.contacts_closing_outside);
  }
  std::printf("seed=%llu episodes=%d scenario=%s heading=%s track=%d suite=%s\n",
              static_cast<unsigned long long>(seed), episodes, scenario.c_str(), heading.c_str(),
              track, suite.c_str());
  return bad == 0 ? 0 : 1;
}
