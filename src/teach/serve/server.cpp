#include "teach/serve/server.h"

#include "teach/core/plugin.h"

namespace teach::serve {

int run_server(Service& service) {
#if TEACH_PLUGINS
  static const ServeBackend* b = reinterpret_cast<const ServeBackend* (*)()>(
      plugin_symbol("teach_serve", "teach_serve_backend_v1", "teach serve, needs cpp-httplib"))();
#else
  static const ServeBackend* b = teach_serve_backend_v1();
#endif
  return b->run(service);
}

}  // namespace teach::serve
