// vrc-bench-radius-1d: the seed's Figure 1f as numbers (cache/radius_study.h). Writes the CSV
// `x,optimal,metric1,metric2` and prints the setup (lights, saddles) and per-metric summaries as
// '#'-lines on stdout, which bench/radius-1d reads to plot.
//
//   vrc-bench-radius-1d [--out radius_1d.csv] [--samples N] [--positions N] [--sigma-t S] [--eps E] [--fp64]
//                       [--device SPEC]
// Defaults are those of RadiusStudyConfig (the test's setup).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include "reference/radius_study.h"
#include "device/device.h"

int main(int argc, char** argv) {
  using namespace vrc;
  RadiusStudyConfig c;
  std::string out = "radius_1d.csv", device_spec;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto next = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(1);
      }
      return argv[++i];
    };
    if (a == "--out") out = next();
    else if (a == "--samples") c.samples = std::atoi(next());
    else if (a == "--positions") c.positions = std::atoi(next());
    else if (a == "--device") device_spec = next();
    else if (a == "--sigma-t") c.sigma_t = std::atof(next());
    else if (a == "--eps") c.eps = float(std::atof(next()));
    else if (a == "--fp64") c.fp64 = true;
    else {
      std::fprintf(stderr, "usage: %s [--out FILE] [--samples N] [--positions N] [--sigma-t S] [--eps E] [--fp64] [--device SPEC]\n", argv[0]);
      return 1;
    }
  }
  try {
    RadiusStudy s = run_radius_study(c, Device::create(device_spec));
    FILE* f = std::fopen(out.c_str(), "w");
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", out.c_str());
      return 1;
    }
    std::fprintf(f, "x,optimal,metric1,metric2\n");
    for (const RadiusStudyRow& r : s.rows)
      std::fprintf(f, "%.9g,%.9g,%.9g,%.9g\n", r.x, r.optimal, r.metric1, r.metric2);
    std::fclose(f);
    std::printf("# sigma_t %g eps %g samples %d %s\n", c.sigma_t, double(c.eps), c.samples,
                c.fp64 ? "fp64" : "kernel");
    for (const RadiusStudyLight& l : c.lights) std::printf("# light %.9g %g\n", l.x, l.intensity);
    for (double x : s.saddles) std::printf("# saddle %.9g\n", x);
    const char* names[] = {"metric1", "metric2"};
    for (int m = 0; m < 2; ++m) {
      int within = 0;
      double max_ratio = 0, min_ratio = 1e30, at_saddle = 0;
      for (const RadiusStudyRow& r : s.rows) {
        double q = (m == 0 ? r.metric1 : r.metric2) / r.optimal;
        within += q >= 0.5 && q <= 2.0;
        max_ratio = std::max(max_ratio, q);
        min_ratio = std::min(min_ratio, q);
        if (r.saddle) at_saddle = q;
      }
      std::printf("# %s within[0.5,2] %.4f ratio_min %.4f ratio_max %.4f ratio_at_saddle %.4f\n", names[m],
                  double(within) / s.rows.size(), min_ratio, max_ratio, at_saddle);
    }
    std::printf("# wrote %s (%zu rows)\n", out.c_str(), s.rows.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vrc-bench-radius-1d: %s\n", e.what());
    return 1;
  }
  return 0;
}
