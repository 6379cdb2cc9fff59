#include "server/runtime/runtime_config.hpp"

#include <arpa/inet.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <stdexcept>

#include "server/params/format_number.hpp"

namespace safenav::server {
namespace {

std::string after_prefix(const std::string& text, const std::string& prefix) {
  return text.substr(prefix.size());
}

}  // namespace

BaseSpec parse_base_spec(const std::string& text) {
  BaseSpec spec;
  if (text == "sim") return spec;
  if (text.starts_with("rmp-serial:") && text.size() > 11) {
    spec.kind = BaseSpec::Kind::RmpSerial;
    spec.device = after_prefix(text, "rmp-serial:");
    return spec;
  }
  if (text.starts_with("rmp:") && text.size() > 4) {  // as safenav_device_emulator prints it
    spec.kind = BaseSpec::Kind::RmpSerial;
    spec.device = after_prefix(text, "rmp:");
    return spec;
  }
  if (text.starts_with("rmp-can:") && text.size() > 8) {
    spec.kind = BaseSpec::Kind::RmpCan;
    spec.device = after_prefix(text, "rmp-can:");
    return spec;
  }
  throw std::invalid_argument(
      "base = '" + text +
      "' is invalid: must be sim, rmp-serial:DEVICE (or rmp:DEVICE) or rmp-can:IFACE");
}

LaserSpec parse_laser_spec(const std::string& text) {
  LaserSpec spec;
  if (text == "sim") return spec;
  if (text.starts_with("scip-serial:") && text.size() > 12) {
    spec.kind = LaserSpec::Kind::ScipSerial;
    spec.device = after_prefix(text, "scip-serial:");
    return spec;
  }
  if (text.starts_with("scip:") && text.size() > 5) {  // emulator spelling for a SCIP pty
    spec.kind = LaserSpec::Kind::ScipSerial;
    spec.device = after_prefix(text, "scip:");
    return spec;
  }
  if (text.starts_with("scip-tcp:")) {
    const std::string rest = after_prefix(text, "scip-tcp:");
    const auto colon = rest.rfind(':');
    spec.kind = LaserSpec::Kind::ScipTcp;
    spec.host = colon == std::string::npos ? rest : rest.substr(0, colon);
    if (colon != std::string::npos) {
      const std::string port = rest.substr(colon + 1);
      char* end = nullptr;
      const long p = std::strtol(port.c_str(), &end, 10);
      if (port.empty() || *end != '\0' || p < 1 || p > 65535) {
        throw std::invalid_argument("laser = '" + text + "': port '" + port +
                                    "' is invalid: must be 1..65535");
      }
      spec.port = static_cast<int>(p);
    }
    if (!spec.host.empty()) return spec;
  }
  throw std::invalid_argument(
      "laser = '" + text + "' is invalid: must be sim, scip-tcp:HOST:PORT or scip-serial:DEVICE");
}

void apply_param_overrides(const std::vector<std::string>& overrides, ServerParams* params) {
  const auto table = make_param_table();
  nlohmann::json values = nlohmann::json::object();
  for (const std::string& o : overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw std::invalid_argument("--param '" + o + "' is invalid: must be NAME=VALUE");
    }
    const std::string name = o.substr(0, eq);
    const std::string text = o.substr(eq + 1);
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0') {
      throw std::invalid_argument("--param " + name + " = '" + text + "' is invalid: not a number");
    }
    values[name] = v;
  }
  if (values.empty()) return;
  const ParamUpdate update = table.apply(*params, values, params);
  if (!update.ok) throw std::invalid_argument("--param: " + update.message);
}

logging::RunLogConfig parse_log_config(const YAML::Node& section,
                                       const std::filesystem::path& base_dir) {
  if (!section.IsMap()) {
    throw std::invalid_argument("log must be a map {directory, max_file_mb, keep_files}");
  }
  logging::RunLogConfig log;
  bool have_directory = false;
  for (const auto& item : section) {
    const std::string key = item.first.as<std::string>();
    const YAML::Node& v = item.second;
    if (key == "directory") {
      if (!v.IsScalar() || v.as<std::string>().empty()) {
        throw std::invalid_argument("log.directory must be a non-empty path");
      }
      const std::filesystem::path dir(v.as<std::string>());
      log.directory = dir.is_absolute() ? dir : base_dir / dir;
      have_directory = true;
    } else if (key == "max_file_mb" || key == "keep_files") {
      double x = 0.0;
      try {
        x = v.as<double>();
      } catch (const std::exception&) {
        throw std::invalid_argument("log." + key + " must be a number");
      }
      if (key == "max_file_mb") {
        if (!std::isfinite(x) || x < 0.01 || x > 4096.0) {
          throw std::invalid_argument("log.max_file_mb = " + format_number(x) +
                                      " MB is invalid: must be in [0.01, 4096]");
        }
        log.max_file_bytes = static_cast<std::size_t>(x * 1024.0 * 1024.0);
      } else {
        if (!std::isfinite(x) || x < 1.0 || x > 10000.0 || x != std::floor(x)) {
          throw std::invalid_argument("log.keep_files = " + format_number(x) +
                                      " is invalid: must be a whole number in [1, 10000]");
        }
        log.keep_files = static_cast<std::size_t>(x);
      }
    } else {
      throw std::invalid_argument("log: unknown key '" + key + "'");
    }
  }
  if (!have_directory) throw std::invalid_argument("log.directory is missing");
  return log;
}

void load_config_file(const std::filesystem::path& file, RuntimeConfig* rc, NetworkConfig* nc) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const std::exception& e) {
    throw std::invalid_argument("config " + file.string() + ": " + e.what());
  }
  if (!root.IsMap()) throw std::invalid_argument("config " + file.string() + ": must be a map");
  const std::string where = "config " + file.string() + ": ";
  auto number = [&](const YAML::Node& node, const std::string& field) {
    try {
      const double v = node.as<double>();
      if (!std::isfinite(v)) throw std::invalid_argument("not finite");
      return v;
    } catch (const std::exception&) {
      throw std::invalid_argument(where + field + " must be a finite number");
    }
  };
  auto text = [&](const YAML::Node& node, const std::string& field) {
    if (!node.IsScalar()) throw std::invalid_argument(where + field + " must be a string");
    return node.as<std::string>();
  };
  auto flag = [&](const YAML::Node& node, const std::string& field) {
    try {
      return node.as<bool>();
    } catch (const std::exception&) {
      throw std::invalid_argument(where + field + " must be true or false");
    }
  };
  auto pose = [&](const YAML::Node& node, const std::string& field) {
    if (!node.IsMap()) throw std::invalid_argument(where + field + " must be {x, y, yaw}");
    Pose2 p;
    p.x = number(node["x"], field + ".x");
    p.y = number(node["y"], field + ".y");
    p.yaw = node["yaw"] ? number(node["yaw"], field + ".yaw") : 0.0;
    return p;
  };
  const auto base_dir = file.parent_path();
  auto resolve = [&](const std::string& p) {
    std::filesystem::path path(p);
    return path.is_absolute() ? path : base_dir / path;
  };
  for (const auto& item : root) {
    const std::string key = item.first.as<std::string>();
    const YAML::Node& v = item.second;
    if (key == "map") {
      rc->map_yaml = resolve(text(v, key));
    } else if (key == "zones") {
      rc->zones_yaml = resolve(text(v, key));
    } else if (key == "maps_root") {
      rc->maps_root = resolve(text(v, key));
    } else if (key == "base") {
      rc->base = parse_base_spec(text(v, key));
    } else if (key == "laser") {
      rc->laser = parse_laser_spec(text(v, key));
    } else if (key == "laser_model") {
      rc->laser_model = text(v, key);
    } else if (key == "rate") {
      rc->rate_hz = number(v, key);
    } else if (key == "realtime") {
      // realtime: true | {enabled: true, priority: 80, lock_memory: true}
      if (v.IsScalar()) {
        rc->realtime.enabled = flag(v, key);
      } else if (v.IsMap()) {
        rc->realtime.enabled = true;
        for (const auto& f : v) {
          const std::string name = f.first.as<std::string>();
          const std::string field = "realtime." + name;
          if (name == "enabled") {
            rc->realtime.enabled = flag(f.second, field);
          } else if (name == "priority") {
            const double p = number(f.second, field);
            if (p != std::floor(p) || p < 1 || p > 99) {
              throw std::invalid_argument(where + field + " = " + format_number(p) +
                                          " is invalid: must be an integer in 1..99");
            }
            rc->realtime.priority = static_cast<int>(p);
          } else if (name == "lock_memory") {
            rc->realtime.lock_memory = flag(f.second, field);
          } else {
            throw std::invalid_argument(where + "unknown key '" + field + "'");
          }
        }
      } else {
        throw std::invalid_argument(where + key + " must be true, false or a map");
      }
    } else if (key == "seed") {
      rc->seed = static_cast<unsigned>(number(v, key));
    } else if (key == "initial_pose") {
      rc->initial_pose = pose(v, key);
    } else if (key == "localization") {
      rc->localization = flag(v, key);
    } else if (key == "laser_mount") {
      rc->laser_mount = pose(v, key);
    } else if (key == "listen") {
      nc->listen = text(v, key);
    } else if (key == "port") {
      nc->port = static_cast<int>(number(v, key));
    } else if (key == "web_root") {
      nc->web_root = resolve(text(v, key));
    } else if (key == "security") {
      nc->security = security::parse_security_config(v, base_dir);
    } else if (key == "log") {
      nc->log = parse_log_config(v, base_dir);
    } else if (key == "params") {
      if (!v.IsMap()) throw std::invalid_argument(where + "params must be a map name: value");
      nlohmann::json values = nlohmann::json::object();
      for (const auto& p : v) {
        const std::string name = p.first.as<std::string>();
        values[name] = number(p.second, "params." + name);
      }
      const auto update = make_param_table().apply(rc->params, values, &rc->params);
      if (!update.ok) throw std::invalid_argument(where + "params: " + update.message);
    } else {
      throw std::invalid_argument(where + "unknown key '" + key + "'");
    }
  }
}

std::string resolve_listen_address(std::string_view listen) {
  std::string text(listen);
  if (text.size() >= 2 && text.front() == '[' && text.back() == ']') {
    text = text.substr(1, text.size() - 2);
  }
  if (text.empty()) return text;
  std::string lower = text;
  for (char& c : lower) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  if (lower == "localhost") return "127.0.0.1";
  in_addr v4{};
  in6_addr v6{};
  if (inet_pton(AF_INET, text.c_str(), &v4) == 1 || inet_pton(AF_INET6, text.c_str(), &v6) == 1) {
    return text;
  }
  throw std::invalid_argument("listen address '" + std::string(listen) +
                              "' is invalid: must be a numeric IP address (127.0.0.1, ::1, an "
                              "interface's address, 0.0.0.0 for all) or localhost");
}

}  // namespace safenav::server
