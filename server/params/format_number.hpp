#pragma once
// Number formatting for operator-facing messages.

#include <cstdio>
#include <string>

namespace safenav::server {

/// Formats a number compactly: "0.3", "-0.1", "5000", "inf", "nan".
inline std::string format_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

}  // namespace safenav::server
