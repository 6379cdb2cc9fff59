#pragma once
// A generic, self-describing parameter table over one aggregate parameter struct P: the
// schema sent to clients, JSON get/set and batch validation all come from one list of
// fields, which is itself generated from the structs' `visit` functions (see
// server_params.hpp). Runs on the lws thread and at start-up; never in the control step.

#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "server/params/format_number.hpp"

namespace safenav::server {

/// What a client sees of one parameter.
struct ParamSpec {
  std::string name;
  std::string unit;  ///< SI unit, "" for dimensionless
  double min{0.0};
  double max{0.0};
  double default_value{0.0};
  std::string doc;
  bool integer{false};  ///< value must be a whole number
};

/// Outcome of a batch update: empty message means accepted.
struct ParamUpdate {
  bool ok{false};
  std::string message;               ///< why it was refused, naming field, value, unit and rule
  std::vector<std::string> changed;  ///< names whose value differs from before
};

template <class P>
class ParamTable {
 public:
  using Get = std::function<double(const P&)>;
  using Set = std::function<void(P&, double)>;
  using CrossCheck = std::function<std::string(const P&)>;  ///< "" when valid

  /// Adds one field, read and written through `get` / `set`.
  void add(ParamSpec spec, Get get, Set set) {
    if (!(spec.min <= spec.max) || !std::isfinite(spec.min) || !std::isfinite(spec.max)) {
      throw std::invalid_argument("parameter " + spec.name + ": range [" + format_number(spec.min) +
                                  ", " + format_number(spec.max) +
                                  "] is invalid: min must be <= max, both finite");
    }
    for (const auto& f : fields_) {
      if (f.spec.name == spec.name) {
        throw std::invalid_argument("parameter " + spec.name + " is declared twice");
      }
    }
    fields_.push_back({std::move(spec), std::move(get), std::move(set)});
  }
  /// Adds a whole-struct rule checked after the per-field ranges (e.g. min < max pairs).
  void add_cross_check(CrossCheck check) { cross_checks_.push_back(std::move(check)); }

  const std::vector<ParamSpec> specs() const {
    std::vector<ParamSpec> out;
    for (const auto& f : fields_) out.push_back(f.spec);
    return out;
  }
  std::size_t size() const { return fields_.size(); }
  bool contains(const std::string& name) const { return find(name) != nullptr; }

  /// {"name": value, ...} for every field.
  nlohmann::json values(const P& params) const {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& f : fields_) {
      const double v = f.get(params);
      if (f.spec.integer) {
        out[f.spec.name] = static_cast<long long>(v);
      } else {
        out[f.spec.name] = v;
      }
    }
    return out;
  }

  /// The schema of API v1 hello.params_schema, with current values.
  nlohmann::json schema(const P& params) const {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& f : fields_) {
      out.push_back({{"name", f.spec.name},
                     {"unit", f.spec.unit},
                     {"min", f.spec.min},
                     {"max", f.spec.max},
                     {"default", f.spec.default_value},
                     {"value", f.get(params)},
                     {"integer", f.spec.integer},
                     {"doc", f.spec.doc}});
    }
    return out;
  }

  /// Validates every entry of `values` (a JSON object) against `current`; applies all of them
  /// to `*out` only if every one (and every cross check) passes.
  ParamUpdate apply(const P& current, const nlohmann::json& values, P* out) const {
    ParamUpdate result;
    if (!values.is_object() || values.empty()) {
      result.message = "values must be a non-empty object of {name: number}";
      return result;
    }
    P next = current;
    for (const auto& [name, value] : values.items()) {
      const Field* f = find(name);
      if (f == nullptr) {
        result.message = "unknown parameter '" + truncate(name) + "'";
        return result;
      }
      if (!value.is_number()) {
        result.message = name + " must be a number, got " + truncate(value.dump());
        return result;
      }
      const double v = value.template get<double>();
      const std::string unit = f->spec.unit.empty() ? "" : " " + f->spec.unit;
      if (!std::isfinite(v)) {
        result.message = name + " = " + format_number(v) + unit + " is invalid: must be finite";
        return result;
      }
      // Not a physical quantity: a subnormal (z_safe = 1e-320 m) or a negative zero. Both
      // passed the range check and reached the controller (issue #16).
      if (std::fpclassify(v) == FP_SUBNORMAL || (v == 0.0 && std::signbit(v))) {
        result.message = name + " = " + format_number(v) + unit +
                         " is invalid: subnormal numbers and -0 are not physical values";
        return result;
      }
      if (v < f->spec.min) {
        result.message = name + " = " + format_number(v) + unit +
                         " is invalid: must be >= " + format_number(f->spec.min) + unit;
        return result;
      }
      if (v > f->spec.max) {
        result.message = name + " = " + format_number(v) + unit +
                         " is invalid: must be <= " + format_number(f->spec.max) + unit;
        return result;
      }
      if (f->spec.integer && v != std::floor(v)) {
        result.message = name + " = " + format_number(v) + " is invalid: must be a whole number";
        return result;
      }
      f->set(next, v);
    }
    for (const auto& check : cross_checks_) {
      std::string why = check(next);
      if (!why.empty()) {
        result.message = std::move(why);
        return result;
      }
    }
    for (const auto& f : fields_) {
      if (f.get(current) != f.get(next)) result.changed.push_back(f.spec.name);
    }
    *out = next;
    result.ok = true;
    return result;
  }

 private:
  struct Field {
    ParamSpec spec;
    Get get;
    Set set;
  };
  const Field* find(const std::string& name) const {
    for (const auto& f : fields_) {
      if (f.spec.name == name) return &f;
    }
    return nullptr;
  }
  static std::string truncate(std::string s) {
    constexpr std::size_t kMax = 64;
    if (s.size() > kMax) s = s.substr(0, kMax) + "...";
    return s;
  }

  std::vector<Field> fields_;
  std::vector<CrossCheck> cross_checks_;
};

}  // namespace safenav::server
