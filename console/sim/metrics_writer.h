#pragma once
// metrics.json: its keys are a contract (add keys, never rename them).
#include <expected>
#include <string>

#include <nlohmann/json.hpp>

#include "console/sim/rig_sim.h"

namespace pd::sim {

nlohmann::json metrics_json(const SimOptions& options, const SimResult& result);
// Written to a temporary name, then renamed: a crash never leaves half a file.
std::expected<void, std::string> write_metrics(const std::string& path, const nlohmann::json& metrics);

}  // namespace pd::sim
