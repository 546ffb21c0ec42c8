#include "hrc/frontier.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "hrc/sweep.h"

namespace hrc {
namespace {

std::string Fixed(double v, int digits) { return FormatFixed(v, digits); }

}  // namespace

std::string FrontierSpec::SettingLabel() const {
  std::string label;
  for (const auto& [key, value] : settings) {
    if (!label.empty()) label += ' ';
    label += ShortKey(key) + '=' + value;
  }
  return label;
}

FrontierSpec ParseFrontierSpec(const std::string& text, const Config& base) {
  const std::string where = "--point '" + text + "'";
  FrontierSpec spec;
  std::string rest = text;
  if (size_t bar = rest.find('|'); bar != std::string::npos) {
    spec.name = rest.substr(0, bar);
    rest = rest.substr(bar + 1);
    if (spec.name.empty()) throw ConfigError(where + ": empty name before '|'");
  }
  std::vector<std::string> parts;
  std::stringstream in(rest);
  for (std::string part; std::getline(in, part, '@');) parts.push_back(part);
  if (parts.empty() || parts[0].empty()) {
    throw ConfigError(where +
                      ": expected [NAME|]POLICY[@key=value...], e.g. rollout@reward.lambda=0.01");
  }
  spec.policy = parts[0];
  for (size_t i = 1; i < parts.size(); ++i) {
    size_t eq = parts[i].find('=');
    if (eq == std::string::npos || eq == 0) {
      throw ConfigError(where + ": setting '" + parts[i] + "' is not key=value");
    }
    spec.settings.emplace_back(parts[i].substr(0, eq), parts[i].substr(eq + 1));
  }
  ApplySpec(base, spec);  // names the key and its range
  return spec;
}

Config ApplySpec(const Config& base, const FrontierSpec& spec) {
  Config c = base;
  for (const auto& [key, value] : spec.settings) SetConfigKey("--point", key, value, &c);
  Validate(c);
  return c;
}

void MarkFrontier(const std::string& bound_policy, std::vector<FrontierRow>* rows) {
  for (FrontierRow& a : *rows) a.bound = a.spec.policy == bound_policy;
  MarkFront(rows);
}

void MarkFront(std::vector<FrontierRow>* rows) {
  double best_success = 0;
  for (const FrontierRow& r : *rows) best_success = std::max(best_success, r.result.success_rate);
  auto candidate = [&](const FrontierRow& r) {
    return r.result.success_rate >= best_success - 1e-12;
  };
  for (FrontierRow& a : *rows) {
    a.front = candidate(a);
    const double ca = a.result.cycle_time_min.mean, ha = a.result.halts.mean;
    for (const FrontierRow& b : *rows) {
      if (!a.front) break;
      if (&a == &b || !candidate(b)) continue;
      const double cb = b.result.cycle_time_min.mean, hb = b.result.halts.mean;
      if (cb <= ca && hb <= ha && (cb < ca || hb < ha)) a.front = false;
    }
  }
  for (FrontierRow& a : *rows) {
    a.bound_min.reset();
    for (const FrontierRow& b : *rows) {
      if (!b.bound || b.result.halts.mean > a.result.halts.mean + 1e-12 ||
          b.result.success_rate < a.result.success_rate - 1e-12) {
        continue;
      }
      const double c = b.result.cycle_time_min.mean;
      if (!a.bound_min || c < *a.bound_min) a.bound_min = c;
    }
  }
}

std::string FrontierMarkdown(const std::vector<FrontierRow>& rows) {
  std::ostringstream s;
  s << "| policy | setting | cycle time (min) | halts / episode | success | front | bound at <= "
       "halts (min) | gap to the bound |\n|---|---|---|---|---|---|---|---|\n";
  for (const FrontierRow& r : rows) {
    const EvalResult& e = r.result;
    s << "| " << r.label << " | " << (r.spec.settings.empty() ? "-" : r.spec.SettingLabel())
      << " | " << Fixed(e.cycle_time_min.mean, 2) << " ± " << Fixed(e.cycle_time_min.ci95, 2)
      << " | " << Fixed(e.halts.mean, 2) << " ± " << Fixed(e.halts.ci95, 2) << " | "
      << Fixed(100 * e.success_rate, 0) << "% | " << (r.front ? "front" : "") << " | ";
    if (r.bound_min) {
      const double gap = e.cycle_time_min.mean - *r.bound_min;
      s << Fixed(*r.bound_min, 2) << " | " << (gap >= 0 ? "+" : "") << Fixed(gap, 2) << " min ("
        << (gap >= 0 ? "+" : "") << Fixed(100 * gap / *r.bound_min, 1) << "%) |\n";
    } else {
      s << "- | none: the bound halts more |\n";
    }
  }
  return s.str();
}

std::string FrontierCsv(const std::vector<FrontierRow>& rows) {
  std::ostringstream s;
  s << "policy,setting,physics,episodes,cycle_time_min_mean,cycle_time_min_ci95,halts_mean,"
       "halts_ci95,success_rate,front,bound,bound_min,gap_min\n";
  for (const FrontierRow& r : rows) {
    const EvalResult& e = r.result;
    s << r.label << "," << r.spec.SettingLabel() << "," << e.physics << "," << e.episodes.size()
      << "," << FormatSignificant(e.cycle_time_min.mean, 10) << ","
      << FormatSignificant(e.cycle_time_min.ci95, 10) << "," << FormatSignificant(e.halts.mean, 10)
      << "," << FormatSignificant(e.halts.ci95, 10) << "," << FormatSignificant(e.success_rate, 10)
      << "," << (r.front ? 1 : 0) << "," << (r.bound ? 1 : 0) << ",";
    if (r.bound_min) {
      s << FormatSignificant(*r.bound_min, 10) << ","
        << FormatSignificant(e.cycle_time_min.mean - *r.bound_min, 10);
    } else {
      s << ",";
    }
    s << "\n";
  }
  return s.str();
}

std::vector<FrontierRow> ReadFrontierCsv(const std::string& text, const std::string& source) {
  std::vector<FrontierRow> rows;
  std::stringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (number == 1) continue;  // the header
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) f.push_back(cell);
    if (!line.empty() && line.back() == ',') f.push_back("");
    const std::string where = source + ":" + std::to_string(number) + ": ";
    if (f.size() != 13) {
      throw ConfigError(where + std::to_string(f.size()) + " columns, expected 13");
    }
    FrontierRow r;
    r.label = f[0];
    r.spec.policy = f[0];
    std::stringstream settings(f[1]);
    for (std::string s; settings >> s;) {
      const size_t eq = s.find('=');
      if (eq == std::string::npos) throw ConfigError(where + "setting '" + s + "'");
      r.spec.settings.emplace_back(s.substr(0, eq), s.substr(eq + 1));
    }
    r.result.policy = f[0];
    r.result.physics = f[2];
    try {
      r.result.episodes.resize(std::stoi(f[3]));
      r.result.cycle_time_min.mean = std::stod(f[4]);
      r.result.cycle_time_min.ci95 = std::stod(f[5]);
      r.result.halts.mean = std::stod(f[6]);
      r.result.halts.ci95 = std::stod(f[7]);
      r.result.success_rate = std::stod(f[8]);
      r.front = f[9] == "1";
      r.bound = f[10] == "1";
      if (!f[11].empty()) r.bound_min = std::stod(f[11]);
    } catch (const std::logic_error&) {
      throw ConfigError(where + "a number column does not hold a number");
    }
    rows.push_back(std::move(r));
  }
  if (rows.empty()) throw ConfigError(source + ": no rows");
  return rows;
}

}  // namespace hrc
