#include "clothmpc/rosbag_io/message_decoder.h"

#include <cstring>
#include <set>
#include <sstream>

#include "clothmpc/common/error.h"

namespace clothmpc::rosbag_io {
namespace {

const std::map<std::string, int>& PrimitiveSizes() {
  static const std::map<std::string, int> s = {
      {"bool", 1},    {"int8", 1},    {"uint8", 1},  {"byte", 1},    {"char", 1},
      {"int16", 2},   {"uint16", 2},  {"int32", 4},  {"uint32", 4},  {"int64", 8},
      {"uint64", 8},  {"float32", 4}, {"float64", 8}, {"time", 8},   {"duration", 8},
      {"string", -1}};
  return s;
}

bool IsPrimitive(const std::string& t) { return PrimitiveSizes().count(t) != 0; }

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

std::string Package(const std::string& type) {
  const size_t slash = type.find('/');
  return slash == std::string::npos ? "" : type.substr(0, slash);
}

template <class T>
T Read(const uint8_t*& p, const uint8_t* end, const std::string& type) {
  if (end - p < static_cast<std::ptrdiff_t>(sizeof(T))) {
    throw InputError(type + ": the message ends inside a field (truncated or another definition)");
  }
  T v;
  std::memcpy(&v, p, sizeof(T));  // ROS 1 serialisation is little-endian, as this host
  p += sizeof(T);
  return v;
}

}  // namespace

MessageLayout MessageLayout::Parse(const std::string& type, const std::string& definition) {
  MessageLayout layout;
  layout.type_ = type;
  // Split into sections: the first is `type`, each later one starts with "MSG: pkg/Type".
  std::vector<std::pair<std::string, std::vector<std::string>>> sections;
  sections.push_back({type, {}});
  std::istringstream in(definition);
  for (std::string line; std::getline(in, line);) {
    const std::string t = Trim(line);
    if (!t.empty() && t.find_first_not_of('=') == std::string::npos) {
      sections.push_back({"", {}});
      continue;
    }
    if (t.rfind("MSG:", 0) == 0 && sections.back().first.empty()) {
      sections.back().first = Trim(t.substr(4));
      continue;
    }
    sections.back().second.push_back(t);
  }
  std::set<std::string> known;
  for (const auto& s : sections) known.insert(s.first);
  auto resolve = [&](const std::string& raw, const std::string& owner) -> std::string {
    if (IsPrimitive(raw)) return raw;
    if (raw == "Header") return "std_msgs/Header";
    if (raw.find('/') != std::string::npos) return raw;
    const std::string same = Package(owner) + "/" + raw;
    if (known.count(same)) return same;
    for (const std::string& k : known) {
      if (k.size() > raw.size() && k.compare(k.size() - raw.size() - 1, std::string::npos, "/" + raw) == 0) return k;
    }
    return same;
  };
  for (const auto& [name, lines] : sections) {
    if (name.empty()) throw InputError(type + ": message definition has a section without \"MSG: pkg/Type\"");
    std::vector<Field>& fields = layout.types_[name];
    for (size_t i = 0; i < lines.size(); ++i) {
      std::string l = lines[i];
      const size_t hash = l.find('#');
      if (hash != std::string::npos) l = Trim(l.substr(0, hash));
      if (l.empty()) continue;
      std::istringstream words(l);
      std::string ftype, fname;
      words >> ftype >> fname;
      if (ftype.empty() || fname.empty()) {
        throw InputError(type + ": message definition of " + name + ": cannot read \"" + lines[i] + "\"");
      }
      if (l.find('=') != std::string::npos && fname.find('=') != std::string::npos) continue;  // constant
      if (l.find('=') != std::string::npos) {
        std::string rest;
        words >> rest;
        if (rest.rfind("=", 0) == 0) continue;  // "int32 X = 1"
      }
      Field f;
      f.name = fname;
      const size_t bracket = ftype.find('[');
      if (bracket != std::string::npos) {
        f.is_array = true;
        const std::string n = ftype.substr(bracket + 1, ftype.size() - bracket - 2);
        f.fixed_length = n.empty() ? -1 : std::stoi(n);
        ftype = ftype.substr(0, bracket);
      }
      f.type = resolve(ftype, name);
      fields.push_back(f);
    }
  }
  for (const auto& [name, fields] : layout.types_) {
    for (const Field& f : fields) {
      if (!IsPrimitive(f.type) && layout.types_.count(f.type) == 0) {
        throw InputError(type + ": message definition of " + name + " uses " + f.type +
                         ", which the definition does not contain");
      }
    }
  }
  return layout;
}

nlohmann::json MessageLayout::Decode(const uint8_t* data, size_t size) const {
  const uint8_t* p = data;
  const uint8_t* end = data + size;
  nlohmann::json out = DecodeType(type_, p, end);
  if (p != end) {
    throw InputError(type_ + ": " + std::to_string(end - p) + " bytes left after the message (another definition?)");
  }
  return out;
}

nlohmann::json MessageLayout::DecodeType(const std::string& type, const uint8_t*& p,
                                         const uint8_t* end) const {
  nlohmann::json out = nlohmann::json::object();
  for (const Field& f : types_.at(type)) out[f.name] = DecodeField(f, p, end);
  return out;
}

nlohmann::json MessageLayout::DecodeField(const Field& f, const uint8_t*& p, const uint8_t* end) const {
  auto one = [&](const std::string& t) -> nlohmann::json {
    if (t == "bool") return Read<uint8_t>(p, end, type_) != 0;
    if (t == "int8" || t == "byte") return Read<int8_t>(p, end, type_);
    if (t == "uint8" || t == "char") return Read<uint8_t>(p, end, type_);
    if (t == "int16") return Read<int16_t>(p, end, type_);
    if (t == "uint16") return Read<uint16_t>(p, end, type_);
    if (t == "int32") return Read<int32_t>(p, end, type_);
    if (t == "uint32") return Read<uint32_t>(p, end, type_);
    if (t == "int64") return Read<int64_t>(p, end, type_);
    if (t == "uint64") return Read<uint64_t>(p, end, type_);
    if (t == "float32") return static_cast<double>(Read<float>(p, end, type_));
    if (t == "float64") return Read<double>(p, end, type_);
    if (t == "time") {
      const uint32_t s = Read<uint32_t>(p, end, type_);
      const uint32_t ns = Read<uint32_t>(p, end, type_);
      return {{"secs", s}, {"nsecs", ns}};
    }
    if (t == "duration") {
      const int32_t s = Read<int32_t>(p, end, type_);
      const int32_t ns = Read<int32_t>(p, end, type_);
      return {{"secs", s}, {"nsecs", ns}};
    }
    if (t == "string") {
      const uint32_t n = Read<uint32_t>(p, end, type_);
      if (static_cast<size_t>(end - p) < n) throw InputError(type_ + ": the message ends inside a string");
      std::string s(reinterpret_cast<const char*>(p), n);
      p += n;
      return s;
    }
    return DecodeType(t, p, end);
  };
  if (!f.is_array) return one(f.type);
  uint32_t n = f.fixed_length >= 0 ? static_cast<uint32_t>(f.fixed_length) : Read<uint32_t>(p, end, type_);
  const auto prim = PrimitiveSizes().find(f.type);
  if (prim != PrimitiveSizes().end() && prim->second > 0 &&
      static_cast<size_t>(end - p) < static_cast<size_t>(n) * prim->second) {
    throw InputError(type_ + ": the message ends inside the array " + f.name);
  }
  nlohmann::json a = nlohmann::json::array();
  a.get_ref<nlohmann::json::array_t&>().reserve(n);
  for (uint32_t i = 0; i < n; ++i) a.push_back(one(f.type));
  return a;
}

int64_t TimeNs(const nlohmann::json& t) {
  return static_cast<int64_t>(t.at("secs").get<int64_t>()) * 1000000000LL + t.at("nsecs").get<int64_t>();
}

std::vector<double> Numbers(const nlohmann::json& m, const char* key) {
  std::vector<double> v;
  if (!m.contains(key) || !m[key].is_array()) return v;
  v.reserve(m[key].size());
  for (const auto& x : m[key]) v.push_back(x.is_number() ? x.get<double>() : std::numeric_limits<double>::quiet_NaN());
  return v;
}

}  // namespace clothmpc::rosbag_io
