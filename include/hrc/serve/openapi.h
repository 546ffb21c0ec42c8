// hrc_serve's endpoints in one table, and the OpenAPI 3.1 document generated from it, the
// observation table and the request schemas (GET /v1/openapi.json, docs/serving.md).
#ifndef HRC_SERVE_OPENAPI_H_
#define HRC_SERVE_OPENAPI_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/twin/cell.h"

namespace hrc {

// One endpoint: its path, its one method and what it does.
struct Endpoint {
  const char* path;
  const char* method;
  const char* summary;
};

// Returns every endpoint hrc_serve answers, in the order the docs list them.
const std::vector<Endpoint>& Endpoints();

// Returns the endpoint at `path` (nullptr if there is none).
const Endpoint* FindEndpoint(const std::string& path);

// Returns the OpenAPI 3.1 document of a server of `cell` and `mode`'s observation layout serving
// `policy_id` with bodies up to `max_body_bytes`; `token`: whether requests need a bearer token.
// Its schemas are JSON Schema 2020-12: the cell state's fields, sizes and ranges come from the
// observation table, the action mask's length from the action table.
nlohmann::json OpenApiDocument(const Cell& cell, PerceptionMode mode, const std::string& policy_id,
                               size_t max_body_bytes, bool token);

}  // namespace hrc

#endif  // HRC_SERVE_OPENAPI_H_
