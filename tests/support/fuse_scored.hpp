// A dataset fused in memory and scored against a truth: what the end-to-end reader tests
// (ULog, ROS 2 bag, phone export) compare with the dataset fused directly.
#pragma once

#include <vector>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"

namespace imunav::test {

inline analysis::ErrorStats fuse_and_score(const Dataset& ds, const Config& c, const std::vector<TruthSample>& truth,
                                           engine::FuseSummary* summary = nullptr) {
  std::vector<TrajectoryRow> rows;
  const engine::FuseSummary s = engine::fuse(ds, c, [&](const TrajectoryRow& r) { rows.push_back(r); });
  if (summary) *summary = s;
  return analysis::evaluate(rows, truth);
}

}  // namespace imunav::test
