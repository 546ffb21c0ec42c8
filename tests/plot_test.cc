// gnuplot plots: PNGs of the promised size are written, and what they show (titles, axis
// labels, legend entries, series, their colours and their data) is read from the same plot
// drawn as SVG (ScopedPlotFormat); bad inputs are named.
#include "hrc/render/plot.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "hrc/twin/cell.h"
#include "palletizing.h"

namespace hrc {
namespace {

std::string Temp(const std::string& name) { return testing::TempDir() + "/" + name; }

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// returns whether `path` is a PNG of `width` x `height`: the signature, then the IHDR chunk
// (length 13, type "IHDR", width and height big-endian)
bool IsPng(const std::string& path, int width, int height) {
  const std::string h = Slurp(path).substr(0, 24);
  if (h.size() < 24 || h.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0) return false;
  if (h.compare(8, 8, std::string("\0\0\0\x0dIHDR", 8)) != 0) return false;
  auto be32 = [&](int at) {
    return static_cast<int>(
        static_cast<unsigned char>(h[at]) << 24 | static_cast<unsigned char>(h[at + 1]) << 16 |
        static_cast<unsigned char>(h[at + 2]) << 8 | static_cast<unsigned char>(h[at + 3]));
  };
  return be32(16) == width && be32(20) == height;
}

// --- reading a gnuplot SVG -------------------------------------------------------------------

// the contents of every <text> element of `svg`, in drawing order
std::vector<std::string> Texts(const std::string& svg) {
  std::vector<std::string> out;
  for (size_t at = svg.find("<text>"); at != std::string::npos; at = svg.find("<text>", at)) {
    at += 6;
    out.push_back(svg.substr(at, svg.find("</text>", at) - at));
  }
  return out;
}

size_t Count(const std::vector<std::string>& texts, const std::string& text) {
  return std::count(texts.begin(), texts.end(), text);
}

// "rgb(  0, 114, 178)" without its blanks
std::string Colour(const std::string& attribute) {
  std::string c;
  for (char ch : attribute) {
    if (ch != ' ') c += ch;
  }
  return c;
}

// one drawing of a plot element: a <g id="gnuplot_plot_N[panel]"> group (gnuplot draws an
// element again for an opaque key: its legend entry then)
struct Series {
  std::string id;                  // "2a": the 2nd element of the 1st panel ("2" without panels)
  std::vector<std::string> texts;  // its legend entry and its labels
  std::string colour;              // of its first line or marker, "rgb(0,114,178)"
  // its lines' vertices, one vector per subpath (each M starts one)
  std::vector<std::vector<std::array<double, 2>>> lines;
  int markers = 0;  // point markers drawn
};

// the plot elements of `svg` in drawing order
std::vector<Series> SeriesOf(const std::string& svg) {
  std::vector<Series> out;
  const std::string open = "<g id=\"gnuplot_plot_";
  for (size_t at = svg.find(open); at != std::string::npos; at = svg.find(open, at + 1)) {
    Series s;
    const size_t id = at + open.size();
    s.id = svg.substr(id, svg.find('"', id) - id);
    // the group, up to its own </g>
    size_t end = at + 1;
    for (int depth = 1; depth > 0;) {
      const size_t g = svg.find("<g", end), close = svg.find("</g>", end);
      if (close == std::string::npos) break;
      if (g < close) {
        ++depth, end = g + 2;
      } else {
        --depth, end = close + 4;
      }
    }
    const std::string group = svg.substr(at, end - at);
    s.texts = Texts(group);
    for (size_t p = group.find("<path stroke='"); p != std::string::npos;
         p = group.find("<path stroke='", p + 1)) {
      if (s.colour.empty())
        s.colour = Colour(group.substr(p + 14, group.find('\'', p + 14) - p - 14));
      const size_t d = group.find("d='", p) + 3;
      std::istringstream path(group.substr(d, group.find('\'', d) - d));
      std::string token;
      while (path >> token) {
        if (token[0] != 'M' && token[0] != 'L') continue;
        std::array<double, 2> v{};
        if (std::sscanf(token.c_str() + 1, "%lf,%lf", &v[0], &v[1]) != 2) continue;
        if (token[0] == 'M' || s.lines.empty()) s.lines.emplace_back();
        s.lines.back().push_back(v);
      }
    }
    for (size_t u = group.find("<use xlink:href='#gpPt"); u != std::string::npos;
         u = group.find("<use xlink:href='#gpPt", u + 1)) {
      ++s.markers;
      const size_t c = group.find("color='", u);
      if (s.colour.empty() && c != std::string::npos) {
        s.colour = Colour(group.substr(c + 7, group.find('\'', c + 7) - c - 7));
      }
    }
    out.push_back(s);
  }
  return out;
}

// the distinct ids of `series`, sorted
std::set<std::string> Ids(const std::vector<Series>& series) {
  std::set<std::string> ids;
  for (const Series& s : series) ids.insert(s.id);
  return ids;
}

// the first drawing of element `id` (where its data is)
const Series& First(const std::vector<Series>& series, const std::string& id) {
  for (const Series& s : series) {
    if (s.id == id) return s;
  }
  static const Series none;
  ADD_FAILURE() << "no plot element " << id;
  return none;
}

// every text drawn with element `id` (its legend entry may come with the key's own drawing)
std::vector<std::string> TextsOf(const std::vector<Series>& series, const std::string& id) {
  std::vector<std::string> out;
  for (const Series& s : series) {
    if (s.id == id) out.insert(out.end(), s.texts.begin(), s.texts.end());
  }
  return out;
}

// the SVG's declared size
std::array<int, 2> SvgSize(const std::string& svg) {
  std::array<int, 2> size{-1, -1};
  std::sscanf(svg.c_str() + svg.find("width=\""), "width=\"%d\" height=\"%d\"", &size[0], &size[1]);
  return size;
}

// draws `plot` as SVG into `name` and returns the file's text
template <typename Plot>
std::string AsSvg(const std::string& name, Plot plot) {
  ScopedPlotFormat svg(PlotFormat::kSvg);
  const std::string path = Temp(name);
  plot(path);
  const std::string text = Slurp(path);
  EXPECT_EQ(text.rfind("<?xml", 0), 0u) << path;
  return text;
}

// colours of the plots' line types 1, 2, 3, ... (Okabe-Ito)
const char* const kLineColours[] = {"rgb(0,114,178)", "rgb(86,180,233)", "rgb(213,94,0)",
                                    "rgb(230,159,0)"};

// --- inputs --------------------------------------------------------------------------------------

// a metrics.csv of 20 updates: reward rising, length, halts and cycle time falling
std::string Metrics(const std::string& name, bool with_halts = true) {
  std::string path = Temp(name);
  std::ofstream out(path);
  out << "update,timesteps,ep_reward_mean,ep_length_mean," << (with_halts ? "ep_halts_mean," : "")
      << "ep_cycle_time_min_mean\n";
  for (int i = 1; i <= 20; ++i) {
    out << i << "," << i * 1000 << "," << -50 + 2 * i << "," << 300 - 5 * i << ","
        << (with_halts ? std::to_string(10 - 0.4 * i) + "," : "") << 60 - i << "\n";
  }
  return path;
}

// 60 s of a timeline: actions and tasks cycling, a halt every 10 s (5 in all)
Timeline SomeTimeline() {
  Timeline tl;
  tl.protective_distance = 0.84;
  tl.slow_distance = 1.19;
  for (const ActionDef& a : DefaultCell()->actions()) tl.actions.push_back(a.name);
  for (const TaskDef& t : DefaultCell()->tasks()) tl.tasks.push_back(t.name);
  for (int i = 0; i < 600; ++i) {
    TimelineSample s;
    s.t = 0.1 * i;
    s.action = (i / 50) % kNumActions;
    s.human_task = (i / 70) % kNumHumanTasks;
    s.human_walking = i % 70 < 20;
    s.separation = 0.5 + (i % 100) / 40.0;
    s.speed_override = s.separation < 0.84 ? 0 : 1;
    s.halts = i / 100;
    tl.samples.push_back(s);
  }
  return tl;
}

std::vector<TradeoffPoint> SomeTradeoff(bool pareto) {
  return {
      {"greedy", "v_human=1.2", 25, 0.5, 12, 1.5, false},
      {"greedy", "v_human=1.6", 26, 0.5, 16, 1.5, false},
      {"proactive-rule", "v_human=1.2", 30, 0.8, 5, 1, pareto},
      {"proactive-rule", "v_human=1.6", 32, 0.8, 6, 1, false},
  };
}

// --- tests ----------------------------------------------------------------------------------

TEST(PlotTest, GnuplotIsInstalled) { EXPECT_TRUE(GnuplotAvailable()); }

TEST(PlotTest, LearningCurvesOfTwoRuns) {
  const std::vector<LearningRun> runs = {{"a", Metrics("a.csv")}, {"b", Metrics("b.csv")}};
  std::string png = Temp("curves.png");
  PlotLearningCurves(runs, png, "test");
  EXPECT_TRUE(IsPng(png, 1200, 800));

  const std::string svg =
      AsSvg("curves.svg", [&](const std::string& path) { PlotLearningCurves(runs, path, "test"); });
  EXPECT_EQ(SvgSize(svg), (std::array<int, 2>{1200, 800}));
  const std::vector<std::string> texts = Texts(svg);
  EXPECT_EQ(Count(texts, "test"), 1u);
  EXPECT_EQ(Count(texts, "timesteps (millions)"), 4u);  // one per panel
  for (const char* y : {"mean episode reward", "mean episode length (decisions)",
                        "mean halts per episode", "mean cycle time (min)"}) {
    EXPECT_EQ(Count(texts, y), 1u) << y;
  }
  // four panels of two series, one per run, in the runs' colours with their labels
  const std::vector<Series> series = SeriesOf(svg);
  EXPECT_EQ(Ids(series), (std::set<std::string>{"1a", "2a", "1b", "2b", "1c", "2c", "1d", "2d"}));
  // each panel's series: its legend sample, then 20 points left to right; reward rises (up the
  // page: y falls), length, halts and cycle time fall
  const bool rising[] = {true, false, false, false};
  for (int panel = 0; panel < 4; ++panel) {
    for (int run = 0; run < 2; ++run) {
      const std::string id = std::to_string(run + 1) + static_cast<char>('a' + panel);
      const Series& s = First(series, id);
      EXPECT_EQ(s.texts, std::vector<std::string>{runs[run].label}) << id;
      EXPECT_EQ(s.colour, kLineColours[run]) << id;
      ASSERT_EQ(s.lines.size(), 2u) << id;
      const auto& data = s.lines[1];
      ASSERT_EQ(data.size(), 20u) << id;
      for (size_t i = 1; i < data.size(); ++i) {
        EXPECT_GT(data[i][0], data[i - 1][0]) << id << " point " << i;
        if (rising[panel]) {
          EXPECT_LT(data[i][1], data[i - 1][1]) << id << " point " << i;
        } else {
          EXPECT_GT(data[i][1], data[i - 1][1]) << id << " point " << i;
        }
      }
    }
  }
  // a third run is a third series in every panel, in the third colour
  const std::string three = AsSvg("curves3.svg", [&](const std::string& path) {
    PlotLearningCurves({runs[0], runs[1], {"c", Metrics("c3.csv")}}, path, "test");
  });
  const std::vector<Series> more = SeriesOf(three);
  EXPECT_EQ(Ids(more).size(), 12u);
  EXPECT_EQ(First(more, "3d").texts, std::vector<std::string>{"c"});
  EXPECT_EQ(First(more, "3d").colour, kLineColours[2]);
}

TEST(PlotTest, MissingColumnIsNamed) {
  std::string csv = Metrics("nohalts.csv", false);
  try {
    PlotLearningCurves({{"a", csv}}, Temp("x.png"), "test");
    ADD_FAILURE() << "accepted";
  } catch (const PlotError& e) {
    EXPECT_EQ(std::string(e.what()), csv + ": no column 'ep_halts_mean'");
  }
  EXPECT_THROW(PlotLearningCurves({{"a", "/nonexistent.csv"}}, Temp("x.png"), "t"), PlotError);
}

TEST(PlotTest, TimelineWithHalts) {
  const Timeline tl = SomeTimeline();
  std::string png = Temp("timeline.png");
  PlotTimeline(tl, png, "timeline");
  EXPECT_TRUE(IsPng(png, 1400, 900));
  EXPECT_THROW(PlotTimeline(Timeline{}, Temp("empty.png"), "t"), PlotError);

  const std::string svg =
      AsSvg("timeline.svg", [&](const std::string& path) { PlotTimeline(tl, path, "timeline"); });
  EXPECT_EQ(SvgSize(svg), (std::array<int, 2>{1400, 900}));
  const std::vector<std::string> texts = Texts(svg);
  EXPECT_EQ(Count(texts, "timeline"), 1u);
  for (const char* label :
       {"robot action", "human task", "speed override", "separation (m)", "time (min)"}) {
    EXPECT_EQ(Count(texts, label), 1u) << label;
  }
  // every action and every task named on its axis
  for (int a = 0; a < kNumActions; ++a) {
    EXPECT_EQ(Count(texts, DefaultCell()->ActionName(a)), 1u) << a;
  }
  for (int h = 0; h < kNumHumanTasks; ++h) {
    EXPECT_EQ(Count(texts, DefaultCell()->TaskName(h)), 1u) << h;
  }
  // three panels: the actions, the tasks, and five series of the SSM with their legend
  const std::vector<Series> series = SeriesOf(svg);
  EXPECT_EQ(Ids(series), (std::set<std::string>{"1a", "1b", "1c", "2c", "3c", "4c", "5c"}));
  const char* legend[] = {"override", "separation", "S_p", "slowing", "halt"};
  for (int k = 0; k < 5; ++k) {
    const std::string id = std::to_string(k + 1) + "c";
    EXPECT_EQ(TextsOf(series, id), std::vector<std::string>{legend[k]}) << id;
  }
  // the override and the separation: a line through every sample
  for (const char* id : {"1c", "2c"}) {
    size_t vertices = 0;
    for (const auto& line : First(series, id).lines) vertices += line.size();
    EXPECT_GE(vertices, tl.samples.size()) << id;
  }
  // one marker per halt (5), in red
  EXPECT_EQ(First(series, "5c").markers, 5);
  EXPECT_EQ(First(series, "5c").colour, "rgb(208,0,0)");
}

TEST(PlotTest, TradeoffWithParetoFront) {
  std::string png = Temp("tradeoff.png");
  PlotTradeoff(SomeTradeoff(true), png, "trade-off");
  EXPECT_TRUE(IsPng(png, 1100, 750));

  const std::string svg = AsSvg("tradeoff.svg", [&](const std::string& path) {
    PlotTradeoff(SomeTradeoff(true), path, "trade-off");
  });
  EXPECT_EQ(SvgSize(svg), (std::array<int, 2>{1100, 750}));
  const std::vector<std::string> texts = Texts(svg);
  for (const char* t : {"trade-off", "halts per episode", "cycle time (min)"}) {
    EXPECT_EQ(Count(texts, t), 1u) << t;
  }
  // per policy: error bars, a line through its points, their labels; then the Pareto circles
  const std::vector<Series> series = SeriesOf(svg);
  EXPECT_EQ(Ids(series), (std::set<std::string>{"1", "2", "3", "4", "5", "6", "7"}));
  EXPECT_EQ(TextsOf(series, "2"), std::vector<std::string>{"greedy"});
  EXPECT_EQ(TextsOf(series, "5"), std::vector<std::string>{"proactive-rule"});
  EXPECT_EQ(TextsOf(series, "7"), std::vector<std::string>{"Pareto front"});
  for (const char* labels : {"3", "6"}) {
    EXPECT_EQ(First(series, labels).texts, (std::vector<std::string>{"v_human=1.2", "v_human=1.6"}))
        << labels;
  }
  // two policies, every other colour; each line joins its two settings
  EXPECT_EQ(First(series, "2").colour, kLineColours[0]);
  EXPECT_EQ(First(series, "5").colour, kLineColours[2]);
  for (const char* line : {"2", "5"}) {
    ASSERT_EQ(First(series, line).lines.size(), 1u) << line;
    EXPECT_EQ(First(series, line).lines[0].size(), 2u) << line;
  }
  // one point on the front: one circle (the key draws its own apart)
  EXPECT_EQ(First(series, "7").markers, 1);
  EXPECT_EQ(First(series, "7").colour, "rgb(0,0,0)");

  // without a front: no circles, no legend entry for them
  const std::string none = AsSvg("tradeoff_none.svg", [&](const std::string& path) {
    PlotTradeoff(SomeTradeoff(false), path, "trade-off");
  });
  EXPECT_EQ(Count(Texts(none), "Pareto front"), 0u);
  const std::vector<Series> without = SeriesOf(none);
  EXPECT_EQ(Ids(without).size(), 7u);  // the 7th plots nothing (NaN)
  EXPECT_EQ(First(without, "7").markers, 0);
  EXPECT_TRUE(TextsOf(without, "7").empty());
}

TEST(PlotTest, StoppingTableShowsEveryPayloadInBothPanels) {
  std::vector<StopMeasurement> rows;
  for (Payload p : kPayloads) {
    for (double share : {1.0 / 3, 2.0 / 3, 1.0}) {
      StopMeasurement r;
      r.payload = p;
      r.speed_share = share;
      r.worst_distance = share * (1 + PayloadIndex(p));
      r.stop_time_s = 0.3 + share;
      rows.push_back(r);
    }
  }
  const std::string svg =
      AsSvg("stopping.svg", [&](const std::string& path) { PlotStopping(rows, path, "stops"); });
  EXPECT_EQ(SvgSize(svg), (std::array<int, 2>{1100, 500}));
  const std::vector<std::string> texts = Texts(svg);
  EXPECT_EQ(Count(texts, "stops"), 1u);
  EXPECT_EQ(Count(texts, "speed (% of the axis limit)"), 2u);
  EXPECT_EQ(Count(texts, "worst point stopping distance (m)"), 1u);
  EXPECT_EQ(Count(texts, "stopping time (s)"), 1u);
  const std::vector<Series> series = SeriesOf(svg);
  EXPECT_EQ(Ids(series).size(), 8u);  // four payloads in two panels
  for (char panel : {'a', 'b'}) {
    for (int k = 0; k < kNumPayloads; ++k) {
      const std::string id = std::to_string(k + 1) + panel;
      EXPECT_EQ(TextsOf(series, id), std::vector<std::string>{PayloadName(kPayloads[k])}) << id;
      EXPECT_EQ(First(series, id).colour, kLineColours[k]) << id;
      EXPECT_EQ(First(series, id).markers, 3 + 1) << id;  // three speeds and the key's
    }
  }
}

TEST(PlotTest, TheFormatIsTheCallingThreadsAndEndsWithItsScope) {
  const std::vector<LearningRun> runs = {{"a", Metrics("f.csv")}};
  {
    ScopedPlotFormat svg(PlotFormat::kSvg);
    {
      ScopedPlotFormat png(PlotFormat::kPng);
      PlotLearningCurves(runs, Temp("inner.png"), "t");
    }
    PlotLearningCurves(runs, Temp("outer.svg"), "t");
  }
  PlotLearningCurves(runs, Temp("after.png"), "t");
  EXPECT_TRUE(IsPng(Temp("inner.png"), 1200, 800));
  EXPECT_EQ(Slurp(Temp("outer.svg")).rfind("<?xml", 0), 0u);
  EXPECT_TRUE(IsPng(Temp("after.png"), 1200, 800));
}

TEST(PlotTest, MissingOutputFolderIsNamed) {
  try {
    PlotLearningCurves({{"a", Metrics("c.csv")}}, "/nonexistent/dir/x.png", "t");
    ADD_FAILURE() << "accepted";
  } catch (const PlotError& e) {
    EXPECT_NE(std::string(e.what()).find("folder /nonexistent/dir does not exist"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace hrc
