#include "server/api/static_files.hpp"

#include <array>

namespace safenav::server {

bool is_ui_file(std::string_view uri) {
  if (const auto q = uri.find('?'); q != std::string_view::npos) uri = uri.substr(0, q);
  if (uri.find("..") != std::string_view::npos) return false;
  static constexpr std::array<std::string_view, 4> kFiles = {"/", "/index.html", "/favicon.svg",
                                                             "/style.css"};
  for (const auto f : kFiles) {
    if (uri == f) return true;
  }
  if (uri.starts_with("/js/") && uri.ends_with(".js")) return true;
  return uri.starts_with("/vendor/uplot/") && uri.size() > 14;
}

}  // namespace safenav::server
