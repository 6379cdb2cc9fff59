#pragma once
// Which static files the server hands out: the operator UI and nothing else of web/. The web
// root also holds package.json, package-lock.json and node_modules/ (the UI tests' tooling,
// playwright-core included), which lws would otherwise serve to anyone (issue #16).

#include <string_view>

namespace safenav::server {

/// True if `uri` (the request path, query removed) is part of the UI: "/", /index.html,
/// /favicon.svg, /style.css, /js/**.js and /vendor/uplot/** (lws refuses ".." itself).
bool is_ui_file(std::string_view uri);

}  // namespace safenav::server
