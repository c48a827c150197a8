// teach serve's web app (src/teach/serve/app/: HTML, CSS, JavaScript) and its OpenAPI document,
// compiled into the library by cmake/embed_text.cmake.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace teach::serve {

extern const char kAppHtml[];
extern const char kAppCss[];
extern const char kAppJs[];
extern const char kOpenApiJson[];

// The page with its stylesheet, code and `init` (models, vocabularies, limits) inlined.
std::string web_app_html(const nlohmann::json& init);

}  // namespace teach::serve
