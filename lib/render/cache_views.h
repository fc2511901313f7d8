// rc's debug views (RenderStats::images, vrc-render --debug-views): where its records are and how
// many cover each pixel.
#pragma once
#include <vector>
#include "cache/record_cache.h"

namespace vrc {

class DeviceScene;

// Every record's centre (red) and valid radius (green circle) projected into the image.
std::vector<float> record_view(const DeviceScene& scene, const std::vector<const RecordCache*>& caches);

// Mean number of records covering the march points of each pixel, as a blue-to-red ramp scaled to
// the largest pixel value (the scale is in the stats: cache.heatmap_max).
std::vector<float> heat_view(const std::vector<double>& per_pixel, double max_value);

}  // namespace vrc
