// The seed's Figure 1f as a test: along a line through two point lights of different power, the
// valid radius of each metric (cache/radius.h) against the numerically optimal one
// (cache/radius_study.h: sigma_t = 0.3, I = 10 at x = -2 and 3 at x = 2.5, x in [-5, 5.5],
// eps = 0.05 = the rc integrator's default tolerance, 32 light samples = its default).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>
#include "reference/radius_study.h"
#include "device/device.h"

using namespace vrc;

namespace {

std::shared_ptr<Device> radius_device() {
  static std::shared_ptr<Device> d = Device::create("");
  return d;
}

const RadiusStudy& kernel_study() {
  static RadiusStudy s = run_radius_study(RadiusStudyConfig{}, radius_device());
  return s;
}

struct MetricStats {
  double within = 0;  // fraction of positions with metric / optimal in [0.5, 2]
  double max_ratio = 0, min_ratio = 1e30;
  double x_max = 0;   // where the largest ratio is
};

MetricStats stats(const RadiusStudy& s, double RadiusStudyRow::*metric) {
  MetricStats st;
  int in = 0;
  for (const RadiusStudyRow& r : s.rows) {
    double q = r.*metric / r.optimal;
    in += q >= 0.5 && q <= 2.0;
    if (q > st.max_ratio) st.max_ratio = q, st.x_max = r.x;
    st.min_ratio = std::min(st.min_ratio, q);
  }
  st.within = double(in) / s.rows.size();
  return st;
}

}  // namespace

TEST(Radius1D, StudyCoversTheLineTheLightsAndTheSaddle) {
  const RadiusStudyConfig c;
  const RadiusStudy& s = kernel_study();
  ASSERT_GE(s.rows.size(), 200u);
  ASSERT_EQ(s.saddles.size(), 1u);
  // The saddle is where dL/dx = 0 (up to the float rounding of its position).
  const double xs = s.saddles[0];
  EXPECT_GT(xs, -2.0);
  EXPECT_LT(xs, 2.5);
  const double dL = radius_study_exact_derivative(c, xs);
  const double L = radius_study_exact(c, xs);
  EXPECT_LT(std::fabs(dL), 1e-5 * L);
  int saddle_rows = 0;
  double nearest[2] = {1e30, 1e30};
  for (const RadiusStudyRow& r : s.rows) {
    saddle_rows += r.saddle;
    if (r.saddle) {
      EXPECT_EQ(r.x, xs);
    }
    for (int k = 0; k < 2; ++k) {
      double d = std::fabs(r.x - c.lights[k].x);
      EXPECT_GE(d, c.light_exclusion);
      nearest[k] = std::min(nearest[k], d);
    }
  }
  EXPECT_EQ(saddle_rows, 1);
  EXPECT_LT(nearest[0], 0.1);
  EXPECT_LT(nearest[1], 0.1);
  // The record is the closed form: with point lights chosen in proportion to their contribution every
  // sample returns the total, so the kernel's value is exact up to float rounding.
  for (const RadiusStudyRow& r : s.rows) {
    double exact = radius_study_exact(c, r.x);
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(r.record.value[ch], exact, 1e-5 * exact) << "x = " << r.x;
  }
}

TEST(Radius1D, OptimalRadiusIsTheFirstCrossingOfTheTolerance) {
  const RadiusStudyConfig c;
  const RadiusStudy& s = kernel_study();
  const double cap = c.x_max - c.x_min;
  for (size_t i = 0; i < s.rows.size(); i += 7) {
    const RadiusStudyRow& r = s.rows[i];
    ASSERT_GT(r.optimal, 0.0);
    EXPECT_LE(radius_study_error(c, r.record, r.optimal), c.eps) << "x = " << r.x;
    if (r.optimal < cap) {
      EXPECT_GT(radius_study_error(c, r.record, 1.01 * r.optimal), c.eps) << "x = " << r.x;
    }
  }
  // An interval reaching a light is never valid.
  EXPECT_TRUE(std::isinf(radius_study_error(c, s.rows.front().record, cap)));
}

TEST(Radius1D, MetricsTrackTheOptimalRadius) {
  const RadiusStudy& s = kernel_study();
  for (const RadiusStudyRow& r : s.rows) {
    for (double R : {r.optimal, r.metric1, r.metric2}) {
      EXPECT_TRUE(std::isfinite(R)) << "x = " << r.x << (r.saddle ? " (saddle)" : "");
      EXPECT_GT(R, 0.0) << "x = " << r.x << (r.saddle ? " (saddle)" : "");
    }
  }
  const char* names[] = {"first", "second"};
  double RadiusStudyRow::*members[] = {&RadiusStudyRow::metric1, &RadiusStudyRow::metric2};
  for (int m = 0; m < 2; ++m) {
    MetricStats st = stats(s, members[m]);
    std::ostringstream line;
    line << "metric " << names[m] << ": within [0.5, 2] of optimal at " << 100 * st.within << "% of "
         << s.rows.size() << " positions, ratio min " << st.min_ratio << " max " << st.max_ratio << " (at x = "
         << st.x_max << ")";
    std::cout << line.str() << std::endl;
    RecordProperty(std::string(names[m]) + "_within", std::to_string(st.within));
    RecordProperty(std::string(names[m]) + "_max_ratio", std::to_string(st.max_ratio));
    EXPECT_GE(st.within, 0.9) << line.str();
    EXPECT_LE(st.max_ratio, 3.0) << line.str();
  }
}

TEST(Radius1D, KernelAgreesWithTheFP64Reference) {
  RadiusStudyConfig c;
  c.positions = 41;
  c.fp64 = true;
  RadiusStudy ref = run_radius_study(c, radius_device());
  c.fp64 = false;
  RadiusStudy dev = run_radius_study(c, radius_device());
  ASSERT_EQ(ref.rows.size(), dev.rows.size());
  for (size_t i = 0; i < ref.rows.size(); ++i) {
    EXPECT_EQ(ref.rows[i].x, dev.rows[i].x);
    EXPECT_NEAR(dev.rows[i].metric1, ref.rows[i].metric1, 1e-3 * ref.rows[i].metric1) << "x = " << ref.rows[i].x;
    EXPECT_NEAR(dev.rows[i].metric2, ref.rows[i].metric2, 1e-3 * ref.rows[i].metric2) << "x = " << ref.rows[i].x;
    EXPECT_NEAR(dev.rows[i].optimal, ref.rows[i].optimal, 1e-2 * ref.rows[i].optimal) << "x = " << ref.rows[i].x;
  }
}
