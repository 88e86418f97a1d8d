#include "reports/plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <future>
#include <iostream>
#include <map>
#include <sstream>

#include "reports/by_occlusion.h"
#include "reports/scoring.h"

namespace cylpose::reports {
namespace fs = std::filesystem;
namespace {

// A gnuplot single-quoted string: no escapes inside, '' stands for one quote.
std::string Quoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

std::string Temp(const fs::path& dir, const std::string& file) {
  return (dir / (file + ".tmp")).string();
}

struct Point {
  double x, y;
};

// The methods in order of first appearance.
std::vector<std::string> Methods(const std::vector<ErrorRow>& rows) {
  std::vector<std::string> out;
  for (const ErrorRow& r : rows) {
    if (std::find(out.begin(), out.end(), r.method) == out.end()) out.push_back(r.method);
  }
  return out;
}

double SignedError(const ErrorRow& r, int j) {
  return WrapDeg(r.truth_deg[j] - r.estimate.q_deg[j]);
}

bool Measured(const ErrorRow& r, int j) {
  return r.estimate.status[j] != JointStatus::kUnmeasurable;
}

// Writes `points` as the datablock $name and returns the clause that plots it.
std::string Series(const std::string& name, const std::vector<Point>& points,
                   const std::string& style, const std::string& title, std::ostream& out) {
  out << "$" << name << " << EOD\n";
  for (const Point& p : points) out << p.x << " " << p.y << "\n";
  out << "EOD\n";
  return "$" + name + " using 1:2 with " + style + " title " + Quoted(title);
}

// "plot a, b, ..."; `empty` when there is nothing to plot.
std::string PlotCommand(const std::vector<std::string>& series, const std::string& empty) {
  if (series.empty()) return empty;
  std::string command = "plot ";
  for (size_t i = 0; i < series.size(); ++i) command += (i ? ", " : "") + series[i];
  return command;
}

}  // namespace

std::string PlotScript(const fs::path& dir, const std::vector<ErrorRow>& rows,
                       std::vector<Plot>* plots, int part, int parts) {
  plots->clear();
  const std::vector<std::string> methods = Methods(rows);
  // One error scale for every plot: 1.5 times the 99th percentile of |error| (at least 0.2
  // degrees), so that a few gross failures do not flatten the rest; what falls outside is counted
  // in the caption.
  std::vector<double> abs_errors;
  for (const ErrorRow& r : rows) {
    for (int j = 0; j < 3; ++j) {
      if (Measured(r, j)) abs_errors.push_back(std::abs(SignedError(r, j)));
    }
  }
  double limit = 0.2;
  if (!abs_errors.empty()) {
    std::sort(abs_errors.begin(), abs_errors.end());
    limit = std::max(limit, 1.5 * abs_errors[(abs_errors.size() - 1) * 99 / 100]);
  }
  const auto beyond = [&](const std::vector<Point>& points) {
    return std::count_if(points.begin(), points.end(),
                         [&](const Point& p) { return std::abs(p.y) > limit; });
  };
  char text[512];
  std::ostringstream s;
  s.precision(9);
  // noenhanced: names print as written (enhanced text reads model_fit's _ as a subscript).
  s << "set terminal pngcairo noenhanced size 900,540 font ',11'\n"
    << "set grid\nset key outside right top\n";
  // The plots are numbered in order; this part draws every parts-th from `part`. A plot it does
  // not draw keeps its settings (what follows it may inherit them), not its output and plot.
  int plot = -1;
  bool drawn = false;
  const auto output = [&](const std::string& file) {
    ++plot;
    drawn = parts <= 1 || plot % parts == part;
    if (drawn) s << "set output " << Quoted(Temp(dir, file)) << "\n";
  };
  const auto draw = [&](const std::vector<std::string>& series, const std::string& empty) {
    return drawn ? PlotCommand(series, empty) + "\n" : std::string();
  };

  for (int j = 0; j < 3; ++j) {
    bool swept = false;
    for (const ErrorRow& r : rows) swept = swept || r.swept_joint == j + 1;
    long outside = 0;
    std::vector<std::string> series;
    for (size_t m = 0; m < methods.size(); ++m) {
      std::vector<Point> points;
      for (const ErrorRow& r : rows) {
        if (r.method != methods[m] || !Measured(r, j)) continue;
        if (swept && r.swept_joint != j + 1) continue;
        points.push_back({r.truth_deg[j], SignedError(r, j)});
      }
      std::sort(points.begin(), points.end(),
                [](const Point& a, const Point& b) { return a.x < b.x; });
      outside += beyond(points);
      const std::string block = "e" + std::to_string(m) + "_q" + std::to_string(j + 1);
      series.push_back(Series(
          block, points, swept ? "linespoints pt 7 ps 0.7" : "points pt 7 ps 0.7", methods[m], s));
    }
    const std::string file = "error_vs_q" + std::to_string(j + 1) + ".png";
    output(file);
    s << "set title " << Quoted("q" + std::to_string(j + 1) + " error against its true angle")
      << "\n"
      << "set xlabel " << Quoted("true q" + std::to_string(j + 1) + " (deg)") << "\n"
      << "set ylabel 'truth - estimate (deg)'\nunset logscale\nset xrange [*:*]\n"
      << "set yrange [" << -limit << ":" << limit << "]\n"
      << draw(series, "plot 0 notitle");
    std::snprintf(text, sizeof text,
                  "q%d error against true q%d (%s); %ld points beyond +-%.3g deg not shown", j + 1,
                  j + 1, swept ? "frames of its sweep" : "all frames", outside, limit);
    plots->push_back({file, text});
  }

  // Histogram of the signed error pooled over q1-q3: 40 bins over [-limit, limit].
  {
    const int bins = 40;
    const double width = 2 * limit / bins;
    std::vector<std::string> series;
    long outside = 0;
    for (size_t m = 0; m < methods.size(); ++m) {
      std::vector<double> count(bins, 0);
      for (const ErrorRow& r : rows) {
        if (r.method != methods[m]) continue;
        for (int j = 0; j < 3; ++j) {
          if (!Measured(r, j)) continue;
          const double e = SignedError(r, j);
          const int b = static_cast<int>(std::floor((e + limit) / width));
          if (b < 0 || b >= bins) {
            ++outside;
          } else {
            ++count[b];
          }
        }
      }
      std::vector<Point> points;
      for (int b = 0; b < bins; ++b) points.push_back({-limit + (b + 0.5) * width, count[b]});
      const std::string block = "h" + std::to_string(m);
      series.push_back(Series(block, points, "histeps lw 2", methods[m], s));
    }
    output("error_histogram.png");
    s << "set title 'Signed error, q1-q3 pooled'\nset xlabel 'truth - estimate (deg)'\n"
      << "set ylabel 'joint estimates per bin'\nunset logscale\nset xrange [" << -limit << ":"
      << limit << "]\nset yrange [0:*]\n"
      << draw(series, "plot 0 notitle");
    std::snprintf(text, sizeof text,
                  "Signed error of q1-q3 pooled, %d bins of %.3g deg; %ld estimates beyond +-%.3g "
                  "deg not shown",
                  bins, width, outside, limit);
    plots->push_back({"error_histogram.png", text});
  }

  // |q1 error| against link 2's visible points (the paper's Fig 9), the threshold at 500.
  {
    std::vector<std::string> series;
    long outside = 0;
    for (size_t m = 0; m < methods.size(); ++m) {
      std::vector<Point> points;
      for (const ErrorRow& r : rows) {
        if (r.method != methods[m] || !Measured(r, 0)) continue;
        points.push_back({std::max(1.0, static_cast<double>(r.link2_visible_points)),
                          std::abs(SignedError(r, 0))});
      }
      outside += beyond(points);
      const std::string block = "p" + std::to_string(m);
      series.push_back(Series(block, points, "points pt 7 ps 0.7", methods[m], s));
    }
    output("error_vs_link2_points.png");
    s << "set title 'q1 error against the points link 2 shows'\n"
      << "set xlabel 'link 2 visible points, both cameras (log; 0 drawn at 1)'\n"
      << "set ylabel '|truth - estimate| of q1 (deg)'\nset logscale x\nset xrange [*:*]\n"
      << "set yrange [0:" << limit << "]\n"
      << "set arrow 1 from 500, graph 0 to 500, graph 1 nohead dt 2 lw 2\n"
      << "set label 1 'compensation below 500' at 500, graph 0.95 offset 1,0\n"
      << draw(series, "plot 1 notitle") << "unset arrow 1\nunset label 1\n";
    std::snprintf(text, sizeof text,
                  "|q1 error| against link 2's visible points (truth); the dashed line is the "
                  "500-point threshold; %ld points beyond %.3g deg not shown",
                  outside, limit);
    plots->push_back({"error_vs_link2_points.png", text});
  }
  // Per link, each method's q1-q3 MAE and share answered against the link's visible fraction.
  const std::map<std::string, std::vector<LinkOcclusion>> occlusion = ByOcclusion(rows);
  for (int link = 1; link <= 8; ++link) {
    std::vector<std::string> series;
    for (size_t m = 0; m < methods.size(); ++m) {
      const auto it = occlusion.find(methods[m]);
      if (it == occlusion.end()) continue;
      for (const LinkOcclusion& l : it->second) {
        if (l.link != link) continue;
        std::vector<Point> mae, share;
        for (const OcclusionBin& b : l.bins) {
          const double x = 100 * (b.lo + b.hi) / 2;
          if (std::isfinite(b.all.mae_deg)) mae.push_back({x, b.all.mae_deg});
          const int asked = b.all.scored() + b.all.unmeasurable;
          if (asked > 0) share.push_back({x, 100.0 * b.all.scored() / asked});
        }
        const std::string block = "o" + std::to_string(link) + "_" + std::to_string(m);
        series.push_back(Series(block + "m", mae,
                                "linespoints pt 7 ps 0.9 lc " + std::to_string(m + 1),
                                methods[m] + " MAE", s));
        series.push_back(Series(block + "s", share,
                                "linespoints dt 2 pt 6 lc " + std::to_string(m + 1) + " axes x1y2",
                                methods[m] + " answered", s));
      }
    }
    if (series.empty()) continue;
    const std::string file = "error_vs_link" + std::to_string(link) + "_visibility.png";
    output(file);
    s << "set title "
      << Quoted("q1-q3 against link " + std::to_string(link) + "'s visible fraction") << "\n"
      << "set xlabel "
      << Quoted("link " + std::to_string(link) + " visible fraction, both cameras (%, bins of 10)")
      << "\nset ylabel 'MAE of q1-q3 (deg, log)'\nset y2label 'q1-q3 answered (%)'\n"
      << "set logscale y\nunset logscale x\nset xrange [0:100]\nset yrange [*:*]\n"
      << "set y2range [0:105]\nset y2tics\nset ytics nomirror\n"
      << draw(series, "plot 1 notitle")
      << "unset y2tics\nunset y2label\nset ytics mirror\nunset logscale y\n";
    std::snprintf(text, sizeof text,
                  "Each method's MAE of q1-q3 (solid, left) and share of q1-q3 it answered "
                  "(dashed, right) against link %d's visible fraction (BOP's visib_fract, both "
                  "cameras), in bins of 0.1; summary.json's by_occlusion has every joint",
                  link);
    plots->push_back({file, text});
  }
  s << "unset output\n";
  return s.str();
}

std::vector<Plot> DrawPlots(const fs::path& dir, const std::vector<ErrorRow>& rows, int processes) {
  // Each part's script (every script lists every plot); parts that would draw none dropped.
  const int asked = std::max(1, processes);
  std::vector<Plot> plots;
  std::vector<std::string> texts;
  for (int part = 0; part < asked; ++part)
    texts.push_back(PlotScript(dir, rows, &plots, part, asked));
  const int parts = std::max(1, std::min(asked, static_cast<int>(plots.size())));
  const auto shell_quoted = [](const std::string& text) {  // '...' with ' as '\''
    std::string out = "'";
    for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
  };
  // Each part's script and log, then the parts' gnuplots at once.
  std::vector<fs::path> scripts, logs;
  for (int part = 0; part < parts; ++part) {
    const std::string suffix = parts == 1 ? "" : "." + std::to_string(part);
    scripts.push_back(dir / ("plots" + suffix + ".gp.tmp"));
    logs.push_back(dir / ("plots" + suffix + ".log.tmp"));
    std::ofstream file(scripts.back(), std::ios::trunc);
    file << texts[part];
    if (!file) throw std::runtime_error(scripts.back().string() + ": cannot write");
  }
  std::vector<std::future<int>> runs;
  for (int part = 0; part < parts; ++part) {
    const std::string command = "gnuplot " + shell_quoted(scripts[part].string()) + " > " +
                                shell_quoted(logs[part].string()) + " 2>&1";
    runs.push_back(std::async(parts == 1 ? std::launch::deferred : std::launch::async,
                              [command] { return std::system(command.c_str()); }));
  }
  std::string failure;  // the first failed part's first line
  for (int part = 0; part < parts; ++part) {
    if (runs[part].get() != 0 && failure.empty()) {
      std::ifstream log(logs[part]);
      std::getline(log, failure);
      if (failure.empty()) failure = "gnuplot failed";
    }
  }
  std::error_code ignored;
  for (int part = 0; part < parts; ++part) {
    fs::remove(scripts[part], ignored);
    fs::remove(logs[part], ignored);
  }
  if (!failure.empty()) {
    std::cerr << "cylpose: plots not drawn: " << failure << "\n";
    for (const Plot& p : plots) fs::remove(Temp(dir, p.file), ignored);
    return {};
  }
  for (const Plot& p : plots) fs::rename(Temp(dir, p.file), dir / p.file);
  return plots;
}

}  // namespace cylpose::reports
