// Runs a Service over HTTP until SIGTERM or SIGINT, through cpp-httplib in the teach_serve
// plugin (teach/core/plugin.h), so that commands other than teach serve never load it.
#pragma once

#include "teach/serve/service.h"

namespace teach::serve {

// Binds cfg.host:cfg.port, serves until a SIGTERM/SIGINT, then stops accepting, lets the
// requests in flight finish and returns 0. A one-line teach::Error if it cannot bind.
int run_server(Service& service);

// What the plugin exports (teach_serve_backend_v1).
struct ServeBackend {
  decltype(&run_server) run;
};

}  // namespace teach::serve

extern "C" const teach::serve::ServeBackend* teach_serve_backend_v1();
