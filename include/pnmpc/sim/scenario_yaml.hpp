// Strict YAML reader for scenarios (docs/scenarios.md): every wrong or missing field, wrong type,
// unknown key or out-of-range value throws ScenarioError naming the field and the YAML line.
// Optional fields have the defaults documented there; nothing is silently ignored.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "pnmpc/model/presets.hpp"
#include "pnmpc/sim/scenario.hpp"

namespace pnmpc::sim {

/// A scenario that cannot be used. what() reads "FILE:LINE: FIELD: problem".
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(const std::string& msg, std::string field, int line)
      : std::runtime_error(msg), field_(std::move(field)), line_(line) {}
  const std::string& field() const noexcept { return field_; }
  int line() const noexcept { return line_; }  ///< 1-based, 0 when unknown

 private:
  std::string field_;
  int line_;
};

namespace detail {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// A YAML node with its dotted field path and the file name, for error messages.
class Field {
 public:
  Field(YAML::Node node, std::string path, const std::string* file, int fallback_line)
      : node_(std::move(node)),
        path_(std::move(path)),
        file_(file),
        fallback_line_(fallback_line) {}

  const YAML::Node& node() const noexcept { return node_; }
  const std::string& path() const noexcept { return path_; }
  const std::string* file() const noexcept { return file_; }
  int line() const {
    if (!node_.IsDefined()) return fallback_line_;  // a missing key: the line of its parent
    const YAML::Mark m = node_.Mark();
    return m.line >= 0 ? m.line + 1 : fallback_line_;
  }

  [[noreturn]] void fail(const std::string& problem) const {
    std::ostringstream os;
    os << *file_ << ":" << line() << ": " << path_ << ": " << problem;
    throw ScenarioError(os.str(), path_, line());
  }

  bool isMap() const { return node_.IsDefined() && node_.IsMap(); }

  /// Child of a map; `missing` fields get the line of the map itself.
  Field child(const std::string& key) const {
    const YAML::Node c = node_[key];
    return Field(c, path_.empty() ? key : path_ + "." + key, file_, line());
  }
  Field element(std::size_t i) const {
    return Field(node_[i], path_ + "[" + std::to_string(i) + "]", file_, line());
  }
  std::size_t size() const { return node_.size(); }

  void requireMap() const {
    if (!node_.IsDefined() || node_.IsNull()) fail("missing (a mapping is required)");
    if (!node_.IsMap()) fail("must be a mapping (key: value pairs)");
  }
  void requireSequence(std::size_t min_size, std::size_t max_size) const {
    if (!node_.IsDefined() || node_.IsNull()) fail("missing (a list is required)");
    if (!node_.IsSequence()) fail("must be a list");
    if (node_.size() < min_size || node_.size() > max_size)
      fail("must have between " + std::to_string(min_size) + " and " + std::to_string(max_size) +
           " entries, got " + std::to_string(node_.size()));
  }

  double number(double lo, double hi, bool lo_open = false) const {
    if (!node_.IsDefined() || node_.IsNull()) fail("missing (a number is required)");
    if (!node_.IsScalar()) fail("must be a number, got a " + kind());
    double v;
    try {
      v = node_.as<double>();
    } catch (const YAML::Exception&) {
      fail("must be a number, got '" + node_.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail("must be finite, got '" + node_.Scalar() + "'");
    if ((lo_open ? !(v > lo) : !(v >= lo)) || !(v <= hi)) {
      std::ostringstream os;
      os << "must be in " << (lo_open ? "(" : "[") << lo << ", " << hi << "], got " << v;
      fail(os.str());
    }
    return v;
  }
  int integer(int lo, int hi) const {
    if (!node_.IsDefined() || node_.IsNull()) fail("missing (an integer is required)");
    if (!node_.IsScalar()) fail("must be an integer, got a " + kind());
    long long v;
    try {
      v = node_.as<long long>();
    } catch (const YAML::Exception&) {
      fail("must be an integer, got '" + node_.Scalar() + "'");
    }
    if (v < lo || v > hi)
      fail("must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
           std::to_string(v));
    return static_cast<int>(v);
  }
  bool boolean() const {
    if (!node_.IsDefined() || node_.IsNull()) fail("missing (true or false is required)");
    if (!node_.IsScalar()) fail("must be true or false, got a " + kind());
    try {
      return node_.as<bool>();
    } catch (const YAML::Exception&) {
      fail("must be true or false, got '" + node_.Scalar() + "'");
    }
  }
  std::string string() const {
    if (!node_.IsDefined() || node_.IsNull()) fail("missing (a string is required)");
    if (!node_.IsScalar()) fail("must be a string, got a " + kind());
    return node_.Scalar();
  }
  std::string choice(const std::vector<std::string>& options) const {
    const std::string s = string();
    for (const std::string& o : options)
      if (s == o) return s;
    std::string all;
    for (const std::string& o : options) all += (all.empty() ? "" : ", ") + o;
    fail("must be one of {" + all + "}, got '" + s + "'");
  }
  template <int N>
  Eigen::Matrix<double, N, 1> vector(double lo = -kInf, double hi = kInf) const {
    if (!node_.IsDefined() || node_.IsNull())
      fail("missing (a list of " + std::to_string(N) + " numbers is required)");
    if (!node_.IsSequence() || node_.size() != static_cast<std::size_t>(N))
      fail("must be a list of " + std::to_string(N) + " numbers");
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v(i) = element(i).number(lo, hi);
    return v;
  }

 private:
  std::string kind() const {
    if (node_.IsSequence()) return "list";
    if (node_.IsMap()) return "mapping";
    return "scalar";
  }

  YAML::Node node_;
  std::string path_;
  const std::string* file_;
  int fallback_line_;
};

/// Reads a mapping: every key must be read or declared optional-and-absent; finish() rejects
/// the rest as unknown.
class MapReader {
 public:
  explicit MapReader(const Field& f) : f_(f) { f_.requireMap(); }

  bool has(const std::string& key) const {
    const YAML::Node c = f_.node()[key];
    return c.IsDefined() && !c.IsNull();
  }
  Field operator[](const std::string& key) {
    used_.insert(key);
    return f_.child(key);
  }
  double number(const std::string& key, double lo, double hi, bool lo_open = false) {
    return (*this)[key].number(lo, hi, lo_open);
  }
  double number(const std::string& key, double lo, double hi, double def, bool lo_open) {
    used_.insert(key);
    return has(key) ? f_.child(key).number(lo, hi, lo_open) : def;
  }
  int integer(const std::string& key, int lo, int hi, int def) {
    used_.insert(key);
    return has(key) ? f_.child(key).integer(lo, hi) : def;
  }
  bool boolean(const std::string& key, bool def) {
    used_.insert(key);
    return has(key) ? f_.child(key).boolean() : def;
  }
  /// Marks an optional key as known (it may be absent).
  void allow(const std::string& key) { used_.insert(key); }
  const Field& field() const noexcept { return f_; }

  void finish(const std::vector<std::string>& also_allowed = {}) const {
    for (const auto& kv : f_.node()) {
      // A flow mapping can have a list or a mapping as a key ({[1, 2]: x}); found by
      // tests/fuzz/fuzz_scenario, where as<std::string>() threw yaml-cpp's own exception.
      if (!kv.first.IsScalar()) {
        Field(kv.first, f_.path().empty() ? "(key)" : f_.path() + ".(key)", f_.file(), f_.line())
            .fail("a key must be a name, got a " +
                  std::string(kv.first.IsSequence() ? "list" : "mapping"));
      }
      const std::string k = kv.first.Scalar();
      bool ok = used_.count(k) > 0;
      for (const std::string& a : also_allowed) ok = ok || a == k;
      if (!ok) {
        std::string known;
        for (const std::string& u : used_) known += (known.empty() ? "" : ", ") + u;
        Field(kv.first, f_.path().empty() ? k : f_.path() + "." + k, f_.file(), f_.line())
            .fail("unknown key (known here: " + known + ")");
      }
    }
  }

 private:
  Field f_;
  std::set<std::string> used_;
};

}  // namespace detail

}  // namespace pnmpc::sim

#include "pnmpc/sim/detail/scenario_yaml_impl.hpp"
