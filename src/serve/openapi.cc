#include "hrc/serve/openapi.h"

#include <cstring>

#include "hrc/env/observation.h"
#include "hrc/perception/tracker.h"
#include "hrc/serve/track_session.h"
#include "hrc/twin/cell.h"

namespace hrc {
namespace {

using Json = nlohmann::json;

Json Ref(const std::string& name) { return {{"$ref", "#/components/schemas/" + name}}; }

// a list of exactly `n` items of `item`
Json ListOf(const Json& item, int n) {
  return {{"type", "array"}, {"items", item}, {"minItems", n}, {"maxItems", n}};
}

Json Number(double bound) { return {{"type", "number"}, {"minimum", -bound}, {"maximum", bound}}; }

// the fields of `mode`'s table that `take` selects, as an object schema with every one required
template <class Take>
Json FieldsObject(const Cell& cell, PerceptionMode mode, Take take,
                  const std::string& description) {
  Json properties = Json::object(), required = Json::array();
  for (const ObsField& f : ObservationTable(cell, mode)) {
    if (!take(f)) continue;
    Json item = {{"type", "number"}};
    if (!f.clipped) {
      item["minimum"] = f.lo;
      item["maximum"] = f.hi;
    }
    Json field = ListOf(item, f.size);
    field["description"] = std::string(f.doc) + (f.clipped ? " (clipped to its range)" : "");
    properties[f.name] = std::move(field);
    required.push_back(f.name);
  }
  return {{"type", "object"},
          {"description", description},
          {"properties", properties},
          {"required", required},
          {"additionalProperties", false}};
}

Json JsonBody(const Json& schema) {
  return {{"content", {{"application/json", {{"schema", schema}}}}}};
}

Json Answer(const std::string& description, const Json& schema) {
  Json a = JsonBody(schema);
  a["description"] = description;
  return a;
}

// the answers every endpoint may give besides its own
void AddErrors(Json& responses, bool token, bool body) {
  const Json error = Ref("Error");
  if (token) responses["401"] = Answer("missing or wrong bearer token", error);
  responses["405"] = Answer("another method than this one (the Allow header names it)", error);
  responses["408"] = Answer("the request did not arrive whole within --read-timeout", error);
  responses["431"] = Answer("request line and header fields over the limit", error);
  responses["503"] = Answer("--max-connections connections are open", error);
  if (body) {
    responses["400"] = Answer("malformed JSON or HTTP framing", error);
    responses["411"] = Answer("no Content-Length and not chunked", error);
    responses["413"] = Answer("body over --max-body", error);
    responses["415"] = Answer("a form-encoded body (send application/json)", error);
    responses["422"] = Answer("a field that breaks its rule (the message names it)", error);
  }
}

Json Schemas(const Cell& cell, PerceptionMode mode) {
  const int actions = cell.num_actions();
  Json s = Json::object();
  s["Error"] = {{"type", "object"},
                {"properties", {{"error", {{"type", "string"}}}}},
                {"required", {"error"}}};
  s["CellState"] = FieldsObject(
      cell, mode, [mode](const ObsField& f) { return !IsPerceived(mode, f); },
      "The cell state in physical units, by observation field (layout '" +
          ObservationLayoutName(mode) + "'); perceived fields are the server's own.");
  s["LineState"] = FieldsObject(
      cell, PerceptionMode::kOracle, [](const ObsField& f) { return f.group == kLineGroup; },
      "The line fields of the cell state (group 'line'): whole counts and flags.");
  Json names = Json::array();
  for (const ActionDef& a : cell.actions()) names.push_back(a.name);
  s["ActionMask"] = ListOf({{"anyOf", {{{"type", "boolean"}}, {{"enum", {0, 1}}}}}}, actions);
  s["ActionMask"]["contains"] = {{"enum", {true, 1}}};
  s["ActionMask"]["description"] =
      "One entry per action, in the order of GET /v1/schema's actions; at least one valid.";
  Json session = {{"type", "string"},
                  {"minLength", 1},
                  {"maxLength", kMaxSessionNameLength},
                  {"description", "the cell's session name (POST /v1/track)"}};
  Json act = {
      {"type", "object"},
      {"properties",
       {{"state", Ref("CellState")}, {"action_mask", Ref("ActionMask")}, {"session", session}}},
      {"required", {"state", "action_mask"}},
      {"additionalProperties", false}};
  if (mode == PerceptionMode::kTracked) act["required"].push_back("session");
  s["ActRequest"] = act;
  s["ActReply"] = {
      {"type", "object"},
      {"properties",
       {{"action", {{"type", "integer"}, {"minimum", 0}, {"maximum", actions - 1}}},
        {"action_name", {{"enum", names}}},
        {"probabilities", ListOf({{"type", "number"}, {"minimum", 0}, {"maximum", 1}}, actions)},
        {"value", {{"type", {"number", "null"}}}},
        {"policy", {{"type", "string"}}},
        {"server_time_ms", {{"type", "number"}, {"minimum", 0}}}}},
      {"required",
       {"action", "action_name", "probabilities", "value", "policy", "server_time_ms"}}};
  const Json position = ListOf(Number(kMaxTrackCoordinate), 2);
  const Json time = Number(kMaxTrackTime);
  s["TrackRequest"] = {
      {"type", "object"},
      {"properties",
       {{"session", session},
        {"start",
         {{"type", "object"},
          {"properties", {{"t", time}, {"position", position}, {"line", Ref("LineState")}}},
          {"required", {"t", "position", "line"}},
          {"additionalProperties", false}}},
        {"ticks",
         {{"type", "array"},
          {"items",
           {{"type", "object"},
            {"properties",
             {{"t", time},
              {"arrived",
               {{"type", "array"},
                {"maxItems", kVelocityHistory},
                {"items",
                 {{"type", "object"},
                  {"properties", {{"t", time}, {"position", position}}},
                  {"required", {"t", "position"}},
                  {"additionalProperties", false}}}}},
              {"line", Ref("LineState")}}},
            {"required", {"t"}},
            {"additionalProperties", false}}}}},
        {"end", {{"type", "boolean"}}}}},
      {"required", {"session"}},
      {"additionalProperties", false}};
  s["Object"] = {{"type", "object"}};
  s["ReloadRequest"] = {{"type", "object"},
                        {"properties", {{"policy", {{"type", "string"}}}}},
                        {"additionalProperties", false}};
  s["Live"] = {{"type", "object"},
               {"properties", {{"live", {{"type", "boolean"}}}}},
               {"required", {"live"}}};
  s["Ready"] = {{"type", "object"},
                {"properties", {{"ready", {{"type", "boolean"}}}}},
                {"required", {"ready"}}};
  return s;
}

// the request body schema of each endpoint that takes one, and its answer's schema
struct Shapes {
  const char* path;
  const char* request;  // nullptr: no body
  const char* reply;
  const char* content_type;
};
constexpr Shapes kShapes[] = {
    {"/v1/act", "ActRequest", "ActReply", "application/json"},
    {"/v1/track", "TrackRequest", "Object", "application/json"},
    {"/v1/schema", nullptr, "Object", "application/json"},
    {"/v1/health", nullptr, "Object", "application/json"},
    {"/v1/metrics", nullptr, nullptr, "text/plain; version=0.0.4"},
    {"/v1/reload", "ReloadRequest", "Object", "application/json"},
    {"/v1/openapi.json", nullptr, "Object", "application/json"},
    {"/v2/health/live", nullptr, "Live", "application/json"},
    {"/v2/health/ready", nullptr, "Ready", "application/json"},
};

}  // namespace

const std::vector<Endpoint>& Endpoints() {
  static const std::vector<Endpoint> endpoints = {
      {"/v1/act", "POST", "The action the policy takes in a cell state."},
      {"/v1/track", "POST",
       "Tracked mode: a cell session's measurements for its goal filter (409 otherwise)."},
      {"/v1/schema", "GET", "The observation layout's fields and the actions."},
      {"/v1/health", "GET", "The policy served, its layout and (tracked mode) the sessions."},
      {"/v1/metrics", "GET", "Prometheus text: requests, act latency histogram, reloads, memory."},
      {"/v1/reload", "POST", "Swaps in a policy (the same one re-read from disk, or another)."},
      {"/v1/openapi.json", "GET", "This document."},
      {"/v2/health/live", "GET", "Liveness (KServe v2): the process answers."},
      {"/v2/health/ready", "GET",
       "Readiness (KServe v2): a policy is loaded and requests are taken."},
  };
  return endpoints;
}

const Endpoint* FindEndpoint(const std::string& path) {
  for (const Endpoint& e : Endpoints()) {
    if (path == e.path) return &e;
  }
  return nullptr;
}

nlohmann::json OpenApiDocument(const Cell& cell, PerceptionMode mode, const std::string& policy_id,
                               size_t max_body_bytes, bool token) {
  Json paths = Json::object();
  for (const Endpoint& e : Endpoints()) {
    const Shapes* shape = nullptr;
    for (const Shapes& s : kShapes) {
      if (std::strcmp(s.path, e.path) == 0) shape = &s;
    }
    Json op = {{"summary", e.summary}, {"operationId", std::string(e.path).substr(1)}};
    Json responses = Json::object();
    if (shape && shape->reply) {
      responses["200"] = Answer("success", Ref(shape->reply));
    } else {
      responses["200"] = {
          {"description", "success"},
          {"content",
           {{shape ? shape->content_type : "text/plain", {{"schema", {{"type", "string"}}}}}}}};
    }
    const bool body = shape && shape->request;
    if (body) {
      Json request = JsonBody(Ref(shape->request));
      request["required"] = std::strcmp(e.path, "/v1/reload") != 0;
      op["requestBody"] = std::move(request);
    }
    if (std::strcmp(e.path, "/v2/health/ready") == 0) {
      responses["503"] = Answer("stopping: no new requests", Ref("Ready"));
    }
    if (std::strcmp(e.path, "/v1/track") == 0) {
      responses["404"] = Answer("session unknown or expired", Ref("Error"));
      responses["409"] = Answer("the served policy is not tracked-mode", Ref("Error"));
      responses["429"] = Answer("--max-sessions sessions are live", Ref("Error"));
    }
    AddErrors(responses, token, body);
    op["responses"] = std::move(responses);
    std::string method = e.method;
    for (char& c : method) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    paths[e.path][method] = std::move(op);
  }
  Json doc = {
      {"openapi", "3.1.0"},
      {"jsonSchemaDialect", "https://json-schema.org/draft/2020-12/schema"},
      {"info",
       {{"title", "hrc_serve"},
        {"version", policy_id},
        {"description", "A trained HRC Twin scheduling policy for a cell controller (layout '" +
                            ObservationLayoutName(mode) + "'; bodies up to " +
                            std::to_string(max_body_bytes) + " bytes)."}}},
      {"paths", paths},
      {"components", {{"schemas", Schemas(cell, mode)}}}};
  if (token) {
    doc["components"]["securitySchemes"] = {{"bearer", {{"type", "http"}, {"scheme", "bearer"}}}};
    doc["security"] = Json::array({{{"bearer", Json::array()}}});
  }
  return doc;
}

}  // namespace hrc
