#include "hrc/render/plot.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "hrc/twin/human.h"
#include "hrc/twin/process.h"
#include "subprocess.h"

namespace hrc {
namespace {

// returns `s` as a gnuplot single-quoted string
std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

// the format the calling thread's plots draw (ScopedPlotFormat)
thread_local PlotFormat current_format = PlotFormat::kPng;

// the terminal, output and colours every plot shares; gnuplot draws into OUTPUT.part, which
// RunGnuplot moves into place only when the plot succeeded
std::string Header(const std::string& output, int width, int height) {
  std::ostringstream s;
  s << "set terminal " << (current_format == PlotFormat::kSvg ? "svg" : "pngcairo")
    << " noenhanced size " << width << "," << height << " font 'DejaVu Sans,11'\n"
    << "set output " << Quote(output + ".part") << "\n"
    << "set grid lc rgb '#d8d8d8'\n"
    << "set border lc rgb '#404040'\n";
  // one colour per action / task index, colour-blind friendly (Okabe-Ito plus greys)
  const char* colours[] = {"#0072B2", "#56B4E9", "#D55E00", "#E69F00", "#009E73",
                           "#CC79A7", "#F0E442", "#000000", "#B0B0B0", "#808080"};
  for (int i = 0; i < 10; ++i) {
    s << "set linetype " << i + 1 << " lc rgb '" << colours[i] << "' lw 2\n";
  }
  return s.str();
}

std::string Number(double v, int digits = 6) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

// the columns of a CSV file by name, as numbers
std::map<std::string, std::vector<double>> ReadCsvColumns(const std::string& path,
                                                          const std::vector<std::string>& need) {
  std::ifstream in(path);
  if (!in) throw PlotError(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw PlotError(path + ": empty file (no header)");
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string cell; std::getline(hs, cell, ',');) header.push_back(cell);
  std::map<std::string, int> index;
  for (const std::string& n : need) {
    auto it = std::find(header.begin(), header.end(), n);
    if (it == header.end()) throw PlotError(path + ": no column '" + n + "'");
    index[n] = static_cast<int>(it - header.begin());
  }
  std::map<std::string, std::vector<double>> columns;
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) cells.push_back(cell);
    for (const auto& [name, i] : index) {
      char* end = nullptr;
      double v = i < static_cast<int>(cells.size()) ? std::strtod(cells[i].c_str(), &end) : 0;
      if (i >= static_cast<int>(cells.size()) || end == cells[i].c_str()) {
        throw PlotError(path + ": line " + std::to_string(row) + ", column '" + name +
                        "': not a number");
      }
      columns[name].push_back(v);
    }
  }
  return columns;
}

// runs of a constant integer value over time, as boxxyerror rows (x y xlow xhigh ylow yhigh c)
template <typename Value, typename Shade>
std::string Segments(const Timeline& tl, Value value, Shade shade) {
  std::ostringstream s;
  const auto& v = tl.samples;
  for (size_t i = 0; i < v.size();) {
    size_t j = i;
    while (j + 1 < v.size() && value(v[j + 1]) == value(v[i]) && shade(v[j + 1]) == shade(v[i])) {
      ++j;
    }
    double t0 = v[i].t / 60, t1 = (j + 1 < v.size() ? v[j + 1].t : v[j].t) / 60;
    int y = value(v[i]);
    s << Number((t0 + t1) / 2) << " " << y << " " << Number(t0) << " " << Number(t1) << " "
      << y - 0.4 << " " << y + 0.4 << " " << (shade(v[i]) ? y + 1 : 9) << "\n";
    i = j + 1;
  }
  return s.str();
}

}  // namespace

bool GnuplotAvailable() { return ProgramInPath("gnuplot"); }

ScopedPlotFormat::ScopedPlotFormat(PlotFormat format) : previous_(current_format) {
  current_format = format;
}

ScopedPlotFormat::~ScopedPlotFormat() { current_format = previous_; }

void RunGnuplot(const std::string& script, const std::string& png) {
  std::filesystem::path parent = std::filesystem::path(png).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) {
    throw PlotError("plot " + png + ": folder " + parent.string() + " does not exist");
  }
  const std::string part = png + ".part";
  std::error_code ec;
  std::filesystem::remove(part, ec);
  int status;
  std::string failure;
  try {
    Subprocess gnuplot({"gnuplot"}, "apt-get install -y gnuplot-nox");
    bool ok = gnuplot.Write(script.data(), script.size());
    status = gnuplot.Finish();
    if (!ok && status == 0) status = -1;
    failure = gnuplot.FailureMessage(status);
    // gnuplot reports script errors on stderr but may still exit 0 on some of them
    std::string tail = gnuplot.LogTail();
    if (status == 0 && tail.find("error") != std::string::npos) {
      status = 1;
      failure = "gnuplot: " + tail;
    }
  } catch (const std::exception& e) {
    std::filesystem::remove(part, ec);
    throw PlotError("plot " + png + ": " + e.what());
  }
  if (status == 0 && (!std::filesystem::exists(part) || std::filesystem::file_size(part) == 0)) {
    status = 1;
    failure = "gnuplot wrote no image";
  }
  if (status == 0) std::filesystem::rename(part, png, ec);
  if (status == 0 && ec) {
    status = 1;
    failure = "cannot move it into place: " + ec.message();
  }
  if (status != 0) {
    std::filesystem::remove(part, ec);
    throw PlotError("plot " + png + ": " + failure);
  }
}

void PlotLearningCurves(const std::vector<LearningRun>& runs, const std::string& png,
                        const std::string& title) {
  if (runs.empty()) throw PlotError("plot " + png + ": no runs to plot");
  const std::vector<std::string> cols = {"timesteps", "ep_reward_mean", "ep_length_mean",
                                         "ep_halts_mean", "ep_cycle_time_min_mean"};
  std::ostringstream s;
  s << Header(png, 1200, 800);
  for (size_t r = 0; r < runs.size(); ++r) {
    auto c = ReadCsvColumns(runs[r].metrics_csv, cols);
    if (c["timesteps"].empty()) throw PlotError(runs[r].metrics_csv + ": no rows");
    s << "$run" << r << " << EOD\n";
    for (size_t i = 0; i < c["timesteps"].size(); ++i) {
      s << Number(c["timesteps"][i] / 1e6) << " " << Number(c["ep_reward_mean"][i]) << " "
        << Number(c["ep_length_mean"][i]) << " " << Number(c["ep_halts_mean"][i]) << " "
        << Number(c["ep_cycle_time_min_mean"][i]) << "\n";
    }
    s << "EOD\n";
  }
  s << "set multiplot layout 2,2 title " << Quote(title) << "\n"
    << "set xlabel 'timesteps (millions)'\nset key top left\n";
  const char* ylabels[] = {"mean episode reward", "mean episode length (decisions)",
                           "mean halts per episode", "mean cycle time (min)"};
  for (int panel = 0; panel < 4; ++panel) {
    s << "set ylabel '" << ylabels[panel] << "'\nplot ";
    for (size_t r = 0; r < runs.size(); ++r) {
      s << (r ? ", " : "") << "$run" << r << " using 1:" << panel + 2 << " with lines lt " << r + 1
        << " title " << Quote(runs[r].label);
    }
    s << "\n";
  }
  s << "unset multiplot\n";
  RunGnuplot(s.str(), png);
}

void PlotTimeline(const Timeline& tl, const std::string& png, const std::string& title) {
  if (tl.samples.size() < 2) throw PlotError("plot " + png + ": the timeline has no samples");
  std::ostringstream s;
  s << Header(png, 1400, 900);
  s << "$robot << EOD\n"
    << Segments(
           tl, [](const TimelineSample& x) { return x.action; },
           [](const TimelineSample&) { return true; })
    << "EOD\n";
  s << "$human << EOD\n"
    << Segments(
           tl, [](const TimelineSample& x) { return x.human_task; },
           [](const TimelineSample& x) { return !x.human_walking; })
    << "EOD\n";
  s << "$ssm << EOD\n";
  for (const TimelineSample& x : tl.samples) {
    s << Number(x.t / 60) << " " << Number(x.speed_override, 4) << " "
      << Number(std::min(x.separation, 5.0), 4) << "\n";
  }
  s << "EOD\n$halts << EOD\n";
  int halts = 0;
  for (const TimelineSample& x : tl.samples) {
    if (x.halts > halts) s << Number(x.t / 60) << " 0\n";
    halts = x.halts;
  }
  s << "0 -1\nEOD\n";  // keeps the block non-empty; off the plotted range
  double t_end = tl.samples.back().t / 60;
  s << "set multiplot title " << Quote(title) << "\n"
    << "set xrange [0:" << Number(t_end) << "]\nset lmargin 14\nset rmargin 10\n"
    << "unset key\nset format x ''\nset style fill solid 0.9 noborder\n";
  // robot actions
  s << "set size 1,0.36\nset origin 0,0.58\nset ylabel 'robot action'\nset ytics (";
  const int actions = static_cast<int>(tl.actions.size());
  const int tasks = static_cast<int>(tl.tasks.size());
  for (int a = 0; a < actions; ++a) s << (a ? ", " : "") << Quote(tl.ActionName(a)) << " " << a;
  s << ")\nset yrange [-0.6:" << actions - 0.4 << "]\n"
    << "plot $robot using 1:2:3:4:5:6:7 with boxxyerror lc variable\n";
  // human tasks (walking shown grey)
  s << "set size 1,0.28\nset origin 0,0.31\nset ylabel 'human task'\nset ytics (";
  for (int h = 0; h < tasks; ++h) s << (h ? ", " : "") << Quote(tl.TaskName(h)) << " " << h;
  s << ")\nset yrange [-0.6:" << tasks - 0.4 << "]\n"
    << "plot $human using 1:2:3:4:5:6:7 with boxxyerror lc variable\n";
  // override and separation
  s << "set size 1,0.31\nset origin 0,0.0\nset format x '%g'\nset xlabel 'time (min)'\n"
    << "set ylabel 'speed override'\nset ytics 0, 0.25, 1 nomirror\nset yrange [-0.05:1.45]\n"
    << "set y2label 'separation (m)'\nset y2tics 0.5 nomirror\nset y2range [0:3.6]\n"
    << "set key top left horizontal opaque\n"
    << "plot $ssm using 1:2 with lines lt 1 lw 1 title 'override', "
    << "$ssm using 1:3 axes x1y2 with lines lw 1 lc rgb '#707070' title 'separation', "
    << Number(tl.protective_distance) << " axes x1y2 with lines lt 3 dt 2 title 'S_p', "
    << Number(tl.slow_distance) << " axes x1y2 with lines lt 4 dt 2 title 'slowing', "
    << "$halts using 1:2 with points pt 9 ps 1.6 lc rgb '#D00000' title 'halt'\n"
    << "unset multiplot\n";
  RunGnuplot(s.str(), png);
}

void PlotTradeoff(const std::vector<TradeoffPoint>& points, const std::string& png,
                  const std::string& title) {
  if (points.empty()) throw PlotError("plot " + png + ": no points to plot");
  std::vector<std::string> policies;
  for (const TradeoffPoint& p : points) {
    if (std::find(policies.begin(), policies.end(), p.policy) == policies.end()) {
      policies.push_back(p.policy);
    }
  }
  std::ostringstream s;
  s << Header(png, 1100, 750);
  for (size_t k = 0; k < policies.size(); ++k) {
    s << "$p" << k << " << EOD\n";
    for (const TradeoffPoint& p : points) {
      if (p.policy != policies[k]) continue;
      s << Number(p.halts) << " " << Number(p.cycle_time_min) << " " << Number(p.halts_ci) << " "
        << Number(p.cycle_time_ci) << " \"" << p.label << "\"\n";
    }
    s << "EOD\n";
  }
  s << "$pareto << EOD\n";
  for (const TradeoffPoint& p : points) {
    if (p.pareto) s << Number(p.halts) << " " << Number(p.cycle_time_min) << "\n";
  }
  s << "EOD\n";
  s << "set title " << Quote(title) << "\nset xlabel 'halts per episode'\n"
    << "set ylabel 'cycle time (min)'\nset key top right opaque box\nset offsets graph 0.05, "
       "graph 0.05, graph 0.05, graph 0.05\nset xrange [0:*]\nplot ";
  for (size_t k = 0; k < policies.size(); ++k) {
    // every other colour (far apart) while that gives each line its own
    int lt = static_cast<int>(policies.size() <= 4 ? 2 * k % 8 : k % 8) + 1;
    s << "$p" << k << " using 1:2:3:4 with xyerrorbars lt " << lt << " lw 1 notitle, "
      << "$p" << k << " using 1:2 with linespoints lt " << lt << " pt 7 title "
      << Quote(policies[k]) << ", "
      << "$p" << k << " using 1:2:5 with labels offset char 0.8,0.6 left font ',9' tc lt " << lt
      << " notitle, ";
  }
  bool any_pareto =
      std::any_of(points.begin(), points.end(), [](const TradeoffPoint& p) { return p.pareto; });
  if (any_pareto) {
    s << "$pareto using 1:2 with points pt 6 ps 2.5 lc rgb '#000000' title 'Pareto front'\n";
  } else {
    s << "NaN notitle\n";
  }
  RunGnuplot(s.str(), png);
}

void PlotIntentAccuracy(const std::vector<IntentCurve>& curves, const std::string& png,
                        const std::string& title) {
  if (curves.empty()) throw PlotError("plot " + png + ": no curves to plot");
  std::ostringstream s;
  s << Header(png, 1000, 650);
  for (size_t k = 0; k < curves.size(); ++k) {
    const IntentCurve& c = curves[k];
    s << "$c" << k << " << EOD\n";
    for (size_t i = 0; i < c.seconds.size(); ++i) {
      s << Number(c.seconds[i]) << " " << Number(c.top1[i]) << " " << Number(c.posterior[i])
        << "\n";
    }
    s << "EOD\n";
  }
  s << "set title " << Quote(title)
    << "\nset xlabel 'seconds before the human reaches its target'\n"
    << "set ylabel 'accuracy'\nset yrange [0:1.05]\nset xrange [0:*]\n"
    << "set key bottom left opaque box\nplot ";
  for (size_t k = 0; k < curves.size(); ++k) {
    const int lt = static_cast<int>(k % 8) + 1;
    s << "$c" << k << " using 1:2 with linespoints lt " << lt << " pt 7 title "
      << Quote(curves[k].label + ": top-1") << ", $c" << k << " using 1:3 with linespoints lt "
      << lt << " dt 2 pt 6 title " << Quote(curves[k].label + ": posterior of the true zone")
      << (k + 1 < curves.size() ? ", " : "\n");
  }
  RunGnuplot(s.str(), png);
}

void PlotCalibration(const std::vector<CalibrationCurve>& curves, const std::string& png,
                     const std::string& title) {
  if (curves.empty()) throw PlotError("plot " + png + ": no curves to plot");
  std::ostringstream s;
  s << Header(png, 1500, 520);
  using Pairs = std::vector<std::array<double, 2>>;
  const Pairs CalibrationCurve::*panels[] = {
      &CalibrationCurve::reliability, &CalibrationCurve::arrival, &CalibrationCurve::departure};
  for (size_t k = 0; k < curves.size(); ++k) {
    for (int p = 0; p < 3; ++p) {
      s << "$c" << k << "p" << p << " << EOD\n";
      for (const auto& xy : curves[k].*panels[p])
        s << Number(xy[0]) << " " << Number(xy[1]) << "\n";
      s << "\n-1 -1\nEOD\n";  // keeps the block non-empty; off the range, not joined
    }
  }
  const char* titles[] = {"zone posterior while walking", "seconds to arrival (walking)",
                          "seconds to leaving (working)"};
  const char* xlabels[] = {"stated probability", "predicted (s)", "predicted (s)"};
  const char* ylabels[] = {"observed frequency", "observed (s)", "observed (s)"};
  s << "set multiplot layout 1,3 title " << Quote(title) << "\nset key top left opaque box\n";
  for (int p = 0; p < 3; ++p) {
    s << "set title " << Quote(titles[p]) << "\nset xlabel " << Quote(xlabels[p]) << "\nset ylabel "
      << Quote(ylabels[p]) << "\n";
    // both axes alike, so that the diagonal is the diagonal
    double top = 1;
    for (const CalibrationCurve& c : curves) {
      for (const auto& xy : c.*panels[p]) top = std::max({top, xy[0], xy[1]});
    }
    if (p > 0) top *= 1.05;
    s << "set xrange [0:" << Number(top) << "]\nset yrange [0:" << Number(top) << "]\n";
    s << "plot x with lines lc rgb '#909090' dt 2 title 'calibrated'";
    for (size_t k = 0; k < curves.size(); ++k) {
      s << ", $c" << k << "p" << p << " using 1:2 with linespoints lt " << k % 8 + 1
        << " pt 7 title " << Quote(curves[k].label);
    }
    s << "\n";
  }
  s << "unset multiplot\n";
  RunGnuplot(s.str(), png);
}

void PlotStopping(const std::vector<StopMeasurement>& rows, const std::string& png,
                  const std::string& title) {
  if (rows.empty()) throw PlotError("plot " + png + ": no stops to plot");
  std::ostringstream s;
  s << Header(png, 1100, 500);
  std::vector<Payload> payloads;
  for (Payload p : kPayloads) {
    // per speed share, the largest distance and time over axes and extensions
    std::map<double, std::pair<double, double>> worst;
    for (const StopMeasurement& r : rows) {
      if (r.payload != p) continue;
      auto& w = worst[r.speed_share];
      w.first = std::max(w.first, r.worst_distance);
      w.second = std::max(w.second, r.stop_time_s);
    }
    if (worst.empty()) continue;
    s << "$p" << payloads.size() << " << EOD\n";
    for (const auto& [share, w] : worst) {
      s << Number(100 * share) << " " << Number(w.first) << " " << Number(w.second) << "\n";
    }
    s << "EOD\n";
    payloads.push_back(p);
  }
  s << "set multiplot layout 1,2 title " << Quote(title) << "\n"
    << "set xlabel 'speed (% of the axis limit)'\nset key top left\nset xrange [0:*]\n"
    << "set yrange [0:*]\n";
  for (int panel = 0; panel < 2; ++panel) {
    s << "set ylabel "
      << (panel == 0 ? "'worst point stopping distance (m)'" : "'stopping time (s)'") << "\nplot ";
    for (size_t k = 0; k < payloads.size(); ++k) {
      s << (k ? ", " : "") << "$p" << k << " using 1:" << (panel + 2) << " with linespoints lt "
        << k + 1 << " pt 7 title " << Quote(PayloadName(payloads[k]));
    }
    s << "\n";
  }
  s << "unset multiplot\n";
  RunGnuplot(s.str(), png);
}

}  // namespace hrc
