#include "hrc/eval/frontier.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "hrc/eval/sweep.h"

namespace hrc {
namespace {

std::string Fixed(double v, int digits) { return FormatFixed(v, digits); }

std::string Number(double v) { return FormatSignificant(v, 10); }

// the CSV columns of the headline metrics: a mean's mean and ci95, a rate's or sum's number
std::vector<std::string> MetricColumns() {
  std::vector<std::string> columns;
  for (const EpisodeMetric* m : MetricsIn(kHeadlineView)) {
    if (m->aggregate == Aggregate::kMean) {
      columns.push_back(std::string(m->key) + "_mean");
      columns.push_back(std::string(m->key) + "_ci95");
    } else {
      columns.push_back(m->key);
    }
  }
  return columns;
}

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

void MarkFrontier(const std::string& bound, std::vector<FrontierRow>* rows) {
  for (FrontierRow& a : *rows) a.bound = a.spec.policy == bound || a.label == bound;
  MarkFront(rows);
}

void MarkFront(std::vector<FrontierRow>* rows) {
  const size_t n = rows->size();
  std::vector<OperatingPoint> points(n);
  for (size_t i = 0; i < n; ++i) points[i] = OperatingPointOf((*rows)[i].result);
  const std::vector<bool> front = ParetoFront(points);
  for (size_t i = 0; i < n; ++i) (*rows)[i].front = front[i];
  for (size_t i = 0; i < n; ++i) {
    FrontierRow& a = (*rows)[i];
    a.bound_min.reset();
    for (size_t k = 0; k < n; ++k) {
      const OperatingPoint& b = points[k];
      if (!(*rows)[k].bound || b.halts > points[i].halts + 1e-12 ||
          b.success_rate < points[i].success_rate - 1e-12) {
        continue;
      }
      if (!a.bound_min || b.cycle_time_min < *a.bound_min) a.bound_min = b.cycle_time_min;
    }
  }
}

std::string FrontierMarkdown(const std::vector<FrontierRow>& rows) {
  const std::vector<const EpisodeMetric*> columns = MetricsIn(kHeadlineView);
  std::ostringstream s;
  s << MetricTableHeader({"policy", "setting"}, columns,
                         {"front", "bound at <= halts (min)", "gap to the bound"});
  for (const FrontierRow& r : rows) {
    const EvalResult& e = r.result;
    s << "| " << r.label << " | " << (r.spec.settings.empty() ? "-" : r.spec.SettingLabel())
      << " |";
    for (const EpisodeMetric* m : columns) s << " " << MetricCell(*m, e.Metric(m->key)) << " |";
    s << " " << (r.front ? "front" : "") << " | ";
    if (r.bound_min) {
      const double gap = e.Value(kCycleTimeMetric) - *r.bound_min;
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
  s << "policy,setting,physics,episodes";
  for (const std::string& c : MetricColumns()) s << "," << c;
  s << ",front,bound,bound_min,gap_min\n";
  for (const FrontierRow& r : rows) {
    const EvalResult& e = r.result;
    s << r.label << "," << r.spec.SettingLabel() << "," << e.physics << "," << e.episodes.size();
    for (const EpisodeMetric* m : MetricsIn(kHeadlineView)) {
      const Summary& v = e.Metric(m->key);
      if (m->aggregate == Aggregate::kMean) {
        s << "," << Number(v.mean) << "," << Number(v.ci95);
      } else {
        s << "," << Number(MetricValue(*m, v));
      }
    }
    s << "," << (r.front ? 1 : 0) << "," << (r.bound ? 1 : 0) << ",";
    if (r.bound_min) {
      s << Number(*r.bound_min) << "," << Number(e.Value(kCycleTimeMetric) - *r.bound_min);
    } else {
      s << ",";
    }
    s << "\n";
  }
  return s.str();
}

std::vector<FrontierRow> ReadFrontierCsv(const std::string& text, const std::string& source) {
  // policy, setting, physics, episodes, the metrics, front, bound, bound_min, gap_min
  const size_t expected = 4 + MetricColumns().size() + 4;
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
    if (f.size() != expected) {
      throw ConfigError(where + std::to_string(f.size()) + " columns, expected " +
                        std::to_string(expected));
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
      size_t c = 4;
      for (const EpisodeMetric* m : MetricsIn(kHeadlineView)) {
        Summary& v = r.result.Metric(m->key);
        if (m->aggregate == Aggregate::kMean) {
          v.mean = std::stod(f[c++]);
          v.ci95 = std::stod(f[c++]);
        } else {
          SetMetricValue(*m, std::stod(f[c++]), &v);
        }
      }
      r.front = f[c] == "1";
      r.bound = f[c + 1] == "1";
      if (!f[c + 2].empty()) r.bound_min = std::stod(f[c + 2]);
    } catch (const std::logic_error&) {
      throw ConfigError(where + "a number column does not hold a number");
    }
    rows.push_back(std::move(r));
  }
  if (rows.empty()) throw ConfigError(source + ": no rows");
  return rows;
}

}  // namespace hrc
