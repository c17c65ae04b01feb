// ROS 1 messages decoded by the definition a bag carries (the connection header's
// message_definition), not by compiled-in types: the authors' custom messages
// (cloth_segmentation_msgs/ClothMesh, mpc_vision/SOMstate, cartesian_msgs/CartesianCommand)
// are read by field name whatever their exact layout was, as python3-rosbag does.
#ifndef CLOTHMPC_ROSBAG_IO_MESSAGE_DECODER_H_
#define CLOTHMPC_ROSBAG_IO_MESSAGE_DECODER_H_

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace clothmpc::rosbag_io {

/// The layout of one message type and the types it nests.
class MessageLayout {
 public:
  /// Parses `definition` (gendeps --cat format: the type's fields, then "====" lines and
  /// "MSG: pkg/Type" sections for every nested type). @throws InputError naming the type and
  /// the line when a field cannot be parsed or a nested type is missing.
  static MessageLayout Parse(const std::string& type, const std::string& definition);

  /// Decodes one serialised message into JSON: numbers as numbers, time and duration as
  /// {"secs", "nsecs"}, strings, arrays, nested messages as objects (field names as in the
  /// definition). uint8/int8 arrays are kept as arrays of numbers.
  /// @throws InputError when the bytes end early or remain.
  nlohmann::json Decode(const uint8_t* data, size_t size) const;

  const std::string& type() const { return type_; }

 private:
  struct Field {
    std::string type;  // primitive or resolved "pkg/Type"
    std::string name;
    bool is_array = false;
    int fixed_length = -1;  // -1: variable-length array
  };
  nlohmann::json DecodeType(const std::string& type, const uint8_t*& p, const uint8_t* end) const;
  nlohmann::json DecodeField(const Field& f, const uint8_t*& p, const uint8_t* end) const;

  std::string type_;
  std::map<std::string, std::vector<Field>> types_;
};

/// Helpers on decoded messages.
/// Seconds of a {"secs", "nsecs"} JSON time as integer nanoseconds.
int64_t TimeNs(const nlohmann::json& t);
/// The array `key` of `m` as doubles (empty when absent or not an array).
std::vector<double> Numbers(const nlohmann::json& m, const char* key);

}  // namespace clothmpc::rosbag_io

#endif  // CLOTHMPC_ROSBAG_IO_MESSAGE_DECODER_H_
