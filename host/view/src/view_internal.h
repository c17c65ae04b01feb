// Helpers shared by the view's sources (not installed).
#ifndef CLOTHMPC_VIEW_VIEW_INTERNAL_H_
#define CLOTHMPC_VIEW_VIEW_INTERNAL_H_

#include <filesystem>

#include <nlohmann/json.hpp>

namespace clothmpc::view {

/// Parses a JSON file. @throws InputError naming it.
nlohmann::json ReadJsonFile(const std::filesystem::path& file);

/// The pinhole camera of a sensor entry (sensor/rgbd_sim's keys), or null when it has none.
nlohmann::json CameraOf(const nlohmann::json& sensor_entry);

}  // namespace clothmpc::view

#endif  // CLOTHMPC_VIEW_VIEW_INTERNAL_H_
