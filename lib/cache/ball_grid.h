// A spatial index of balls (record centre, radius) for "which balls may contain x" queries, made for
// the radiance cache's lookups: one hash probe per radius class instead of a tree walk.
//
// A ball of radius r, grown by the index's reach s, is filed at the level L whose cells are the
// smallest at least as wide as its grown diameter (cell size c0 2^L >= 2 s r), in every cell of that
// level it overlaps — at most 2 per axis, 8 in all. A query at x looks at the one cell containing x
// on each level in use, so every ball that may hold x within s r is seen exactly once; the caller
// checks the distance. Inserting never moves earlier entries; queries only read (many threads may
// query at once between inserts).
#pragma once
#include <cstdint>
#include <unordered_map>
#include <vector>
#include "math/vec3.h"

namespace vrc {

class BallGrid {
 public:
  // reach: balls are found within reach x their radius; lo, extent: the region the positions are
  // expected in (any position works; outside it cells merely collide more).
  BallGrid(float reach, const vec3& lo, float extent);
  void insert(uint32_t id, const vec3& center, float radius);
  // Calls f(id) for every ball filed in a cell containing x; f returns false to stop.
  template <class F>
  void query(const vec3& x, F&& f) const {
    for (int level = 0; level < kLevels; ++level) {
      if (!(used_ & (uint64_t(1) << level))) continue;
      auto it = cells_.find(key(level, cell(x, level)));
      if (it == cells_.end()) continue;
      for (uint32_t id : it->second)
        if (!f(id)) return;
    }
  }

 private:
  static constexpr int kLevels = 48;
  struct Cell {
    int64_t x, y, z;
  };
  Cell cell(const vec3& p, int level) const;
  static uint64_t key(int level, const Cell& c);
  float reach_;
  vec3 lo_;
  float c0_;  // cell size of level 0
  uint64_t used_ = 0;
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells_;
};

}  // namespace vrc
