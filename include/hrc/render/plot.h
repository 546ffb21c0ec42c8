// PNG plots drawn by gnuplot (pngcairo): learning curves, episode timelines and SSM trade-offs.
#ifndef HRC_RENDER_PLOT_H_
#define HRC_RENDER_PLOT_H_

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/render/timeline.h"
#include "hrc/twin/stopping.h"

namespace hrc {

// A failure to draw a plot (gnuplot missing or failing, a bad input file).
class PlotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Returns whether gnuplot is installed (the plots need it).
bool GnuplotAvailable();

// The image format the plots draw: PNG (pngcairo, the default), or SVG: the same plot, same
// size, as text: its titles, axis labels, tic labels and legend entries are <text> elements and
// each series is a group <g id="gnuplot_plot_N..."> holding its legend entry and its <path>
// (stroke colour, points), which tests read to check what a plot shows.
enum class PlotFormat { kPng, kSvg };

// Sets the format of the plots the calling thread draws while it lives, whatever the output
// file is named; the previous format again after.
class ScopedPlotFormat {
 public:
  explicit ScopedPlotFormat(PlotFormat format);
  ~ScopedPlotFormat();
  ScopedPlotFormat(const ScopedPlotFormat&) = delete;
  ScopedPlotFormat& operator=(const ScopedPlotFormat&) = delete;

 private:
  PlotFormat previous_;
};

// Runs the gnuplot `script` (which must set its own terminal and output) and checks that
// `png` was written. Throws PlotError with gnuplot's message.
void RunGnuplot(const std::string& script, const std::string& png);

// One training run's metrics.csv and the label its curves get.
struct LearningRun {
  std::string label;
  std::string metrics_csv;
};

// Draws the learning curves of `runs` (mean episode reward, length, halts and cycle time
// against timesteps, one line per run) into `png`. Throws PlotError naming the file and the
// missing column if a metrics.csv lacks one.
void PlotLearningCurves(const std::vector<LearningRun>& runs, const std::string& png,
                        const std::string& title);

// Draws an episode timeline into `png`: robot action per time, human task per time (walking
// lighter), and below them the speed override and the separation against S_p and the slowing
// distance, with halts marked.
void PlotTimeline(const Timeline& timeline, const std::string& png, const std::string& title);

// One point of an SSM trade-off: a policy evaluated at one parameter setting.
struct TradeoffPoint {
  std::string policy;
  std::string label;  // the setting, e.g. "v_human=1.2"
  double cycle_time_min = 0, cycle_time_ci = 0;
  double halts = 0, halts_ci = 0;
  bool pareto = false;  // on its policy's Pareto front of (cycle time, halts)
};

// Draws cycle time against halts per episode with 95% CI bars, one line per policy, each point
// labelled with its setting and Pareto-front points circled.
void PlotTradeoff(const std::vector<TradeoffPoint>& points, const std::string& png,
                  const std::string& title);

// One goal-inference accuracy curve: per bin of seconds before the human reaches its target
// (bin midpoints), the top-1 accuracy and the mean posterior of the true zone.
struct IntentCurve {
  std::string label;
  std::vector<double> seconds, top1, posterior;
};

// Draws top-1 accuracy (solid) and mean posterior of the true zone (dashed) against seconds
// before arrival, one colour per curve, into `png`.
void PlotIntentAccuracy(const std::vector<IntentCurve>& curves, const std::string& png,
                        const std::string& title);

// One goal filter's calibration: (stated, observed) pairs per non-empty bin of the zone
// posterior's reliability, and (mean predicted, mean observed) seconds per bin of the
// predictions of arrival and of leaving.
struct CalibrationCurve {
  std::string label;
  std::vector<std::array<double, 2>> reliability, arrival, departure;
};

// Draws three panels into `png`: the reliability diagram (observed frequency against stated
// probability) and the predicted against observed seconds to arrival and to leaving, each with
// the diagonal of a calibrated filter; one colour per curve.
void PlotCalibration(const std::vector<CalibrationCurve>& curves, const std::string& png,
                     const std::string& title);

// Draws the stopping table `rows` into `png`: per payload, the worst point's stopping distance
// and the stopping time against the speed share (the largest over axes and extensions), in two
// panels.
void PlotStopping(const std::vector<StopMeasurement>& rows, const std::string& png,
                  const std::string& title);

}  // namespace hrc

#endif  // HRC_RENDER_PLOT_H_
