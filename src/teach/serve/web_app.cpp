#include "teach/serve/web_app.h"

#include "teach/core/error.h"

namespace teach::serve {
namespace {

void replace_once(std::string& s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  if (at == std::string::npos) throw Error("web app: the page has no " + from);
  s.replace(at, from.size(), to);
}

}  // namespace

std::string web_app_html(const nlohmann::json& init) {
  std::string page = kAppHtml;
  // Safe inside <script>: "<\/" is the same JSON string.
  std::string data = init.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  for (size_t p = data.find("</"); p != std::string::npos; p = data.find("</", p + 3)) data.replace(p, 2, "<\\/");
  // The data last, so that no text in it is taken for a placeholder.
  replace_once(page, "/*TEACH_APP_CSS*/", kAppCss);
  replace_once(page, "/*TEACH_APP_JS*/", kAppJs);
  replace_once(page, "TEACH_APP_INIT", data);
  return page;
}

}  // namespace teach::serve
