#include "render/memory_budget.h"

#include <algorithm>

#include <cstdio>
#include <unistd.h>
#include "core/error.h"
#include "device/device.h"
#include "render/integrators.h"
#include "render/options.h"

namespace vrc {
namespace {

// Bytes per pixel of the path tracer: the device accumulator (float4), its host copy (float4), the
// image (RGB float) and the renderer's copy of it.
constexpr double kPtDeviceBytesPerPixel = 16;
constexpr double kPtHostBytesPerPixel = 16 + 12 + 12;
// Bytes per march point of the radiance cache on the host: the point itself (48), its query, its
// looked-up value and coverage.
constexpr double kRcBytesPerMarchPoint = 48 + 16 + 12 + 8;
// Photon mapping (pm): a photon record on the device (64) and on the host (52), filed in up to 8
// grid cells (4 each); a path leaves a few records (~4 in the test scenes' media; bounded by
// nothing in a dense, bright one, so this is an estimate, not a guarantee), traced 2^18 at a time.
constexpr double kPmHostBytesPerRecord = 52 + 8 * 4, kPmDeviceBytesPerRecord = 64, kPmRecordsPerPath = 4;
constexpr double kPmPathsPerLaunch = 1 << 18;

double physical_memory() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? double(pages) * double(page) : 0.0;
}

std::string gigabytes(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g GB", bytes / 1e9);
  return buf;
}

// rc and pm march camera rays: at least march_points per ray through a medium, spp rays a pixel
// (gather rays add more). Options the map lacks take the table's defaults (render/options.h).
void add_march_points(double pixels, int spp, int march_points, MemoryEstimate& e) {
  e.host_bytes += pixels * double(spp) * double(march_points) * kRcBytesPerMarchPoint;
}

}  // namespace

void rc_memory(double pixels, const OptionMap& options, MemoryEstimate& e) {
  const RcOptions opt = RcOptions::from(options);
  add_march_points(pixels, opt.spp, opt.march_points, e);
}

void pm_memory(double pixels, const OptionMap& options, MemoryEstimate& e) {
  const PmOptions opt = PmOptions::from(options);
  add_march_points(pixels, opt.spp, opt.march_points, e);
  const double paths = double(opt.photons), launch = std::min(paths, kPmPathsPerLaunch);
  e.host_bytes += paths * kPmRecordsPerPath * kPmHostBytesPerRecord;
  const double photons_buffer = launch * kPmRecordsPerPath * kPmDeviceBytesPerRecord;
  e.device_bytes += photons_buffer + launch * 8;  // the records and the per-path counts and offsets
  e.largest_buffer = std::max(e.largest_buffer, photons_buffer);
}

MemoryEstimate estimate_render_memory(const std::string& name, int width, int height,
                                      const OptionMap& options) {
  const double pixels = double(width) * double(height);
  MemoryEstimate e;
  // Every integrator runs the path tracer's launch (rc and pm for their surface term).
  e.device_bytes = e.largest_buffer = pixels * kPtDeviceBytesPerPixel;
  e.host_bytes = pixels * kPtHostBytesPerPixel;
  const IntegratorEntry& entry = integrator_entry(name);
  if (entry.memory) entry.memory(pixels, options, e);
  return e;
}

void check_memory_budget(const Device& device, const std::string& name, int width, int height,
                         const OptionMap& options) {
  MemoryEstimate e = estimate_render_memory(name, width, height, options);
  // A CPU device's buffers are host memory too.
  if (device.type() == "cpu") e.host_bytes += e.device_bytes;
  const std::string what = name + ": a " + std::to_string(width) + "x" + std::to_string(height) + " render needs ";
  const std::string fix = std::string("; render ") + integrator_entry(name).fewer;
  const double host_limit = 0.5 * physical_memory();
  if (host_limit > 0 && e.host_bytes > host_limit)
    fail(VRC_ERROR_OUT_OF_MEMORY, what + "at least " + gigabytes(e.host_bytes) + " of host memory, more than half of the " +
                                      gigabytes(2 * host_limit) + " this machine has" + fix);
  const double device_limit = 0.75 * double(device.global_memory());
  if (device_limit > 0 && e.device_bytes > device_limit)
    fail(VRC_ERROR_OUT_OF_MEMORY, what + gigabytes(e.device_bytes) + " of device memory, more than 3/4 of the device's " +
                                      gigabytes(double(device.global_memory())) + fix);
  const double alloc_limit = double(device.max_allocation());
  if (alloc_limit > 0 && e.largest_buffer > alloc_limit)
    fail(VRC_ERROR_OUT_OF_MEMORY, what + "a device buffer of " + gigabytes(e.largest_buffer) +
                                      ", more than the device's largest allocation of " + gigabytes(alloc_limit) + fix);
}

}  // namespace vrc
