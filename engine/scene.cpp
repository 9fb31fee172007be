#include "engine/scene.h"

#include "acoustics/medium.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <regex>
#include <set>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/keys.h"
#include "engine/scene_yaml.h"
#include "engine/sweep.h"

#ifndef UPSIM_SOURCE_DIR
#define UPSIM_SOURCE_DIR "."
#endif

namespace upsim::engine {

using internal::Child;
using internal::FlowText;
using internal::NodeLine;
using internal::NumberParse;
using internal::ParseInteger;
using internal::ParseNumber;

namespace {

std::string Fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string Join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

// Whole numbers of the file into int fields, clamped (a count of 1e15 stays huge, not negative).
int ToInt(long long v) {
  return static_cast<int>(std::clamp<long long>(v, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
}

bool Admits(const KeySpec& k, const std::string& type) {
  return k.when.empty() || type.empty() || std::find(k.when.begin(), k.when.end(), type) != k.when.end();
}

std::string RangeRule(const KeyRange& r) {
  if (r.min == r.max && !r.min_open && !r.max_open) return "must be " + Fmt(r.min);
  return "must be in " + r.Text();
}

// ---------------------------------------------------------------------------------------------
// The table-driven walk: structure, types, finiteness, ranges, choices; records every key's spot.

class Walker {
 public:
  Walker(const SceneDocument& doc, Diagnostics* diags, SceneSource* source)
      : doc_(doc), diags_(diags), source_(source) {}

  void Error(const std::string& path, int line, const std::string& value, const std::string& rule) {
    diags_->Error(doc_.path, line, path, value, rule);
    bad_.insert(path);
  }
  bool Bad(const std::string& path) const { return bad_.count(path) > 0; }
  const std::set<std::string>& bad() const { return bad_; }

  // Walks a block of fixed keys at `pattern` (the root when pattern is empty).
  void WalkMap(const YAML::Node& node, const std::string& pattern, const std::string& path, int line,
               int override_line) {
    // The discriminating type of this block (for keys that apply to some types only).
    std::string type;
    const KeySpec* type_spec = FindKey(Join2(pattern, "type"));
    if (type_spec && type_spec->type == KeyType::kEnum) {
      const YAML::Node t = Child(node, "type");
      if (t.IsDefined() && t.IsScalar() &&
          std::find(type_spec->choices.begin(), type_spec->choices.end(), t.Scalar()) != type_spec->choices.end()) {
        type = t.Scalar();
      } else if (!t.IsDefined() && !type_spec->default_yaml.empty()) {
        type = type_spec->default_yaml;
      }
    }
    const std::vector<const KeySpec*> all = ChildKeys(pattern);
    std::vector<std::string> admitted;
    for (const KeySpec* k : all) {
      if (Admits(*k, type)) admitted.push_back(LastName(k->path));
    }
    std::set<std::string> seen;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const int key_line = Line(it->first, line, override_line);
      if (!it->first.IsScalar()) {
        Error(path, key_line, FlowText(it->first), "keys must be plain names");
        continue;
      }
      const std::string key = it->first.Scalar();
      const std::string child_path = Join2(path, key);
      const std::string child_pattern = Join2(pattern, key);
      int child_override = override_line;
      int child_line = key_line;
      auto ov = doc_.override_lines.find(child_path);
      if (ov != doc_.override_lines.end()) {
        child_override = ov->second;
        child_line = ov->second;
      }
      if (!seen.insert(key).second) {
        Error(child_path, child_line, FlowText(it->second), "duplicate key (it appears twice in this block)");
        continue;
      }
      const KeySpec* spec = FindKey(child_pattern);
      if (!spec) {
        const std::string near = ClosestWord(key, admitted);
        Error(child_path, child_line, FlowText(it->second),
              near.empty() ? "unknown key (valid keys here: " + Join(admitted, ", ") + ")"
                           : "unknown key (did you mean " + near + "?)");
        continue;
      }
      if (!Admits(*spec, type)) {
        Error(child_path, child_line, FlowText(it->second),
              "applies to type " + Join(spec->when, ", ") + " only, not " + type + " (keys of type " + type +
                  ": " + Join(admitted, ", ") + ")");
        continue;
      }
      WalkValue(*spec, it->second, child_path, child_line, child_override);
    }
    for (const KeySpec* k : all) {
      const std::string name = LastName(k->path);
      if (!k->required || seen.count(name)) continue;
      if (!k->when.empty() && (type.empty() || !Admits(*k, type))) continue;
      std::string rule = "missing required key";
      if (!k->when.empty()) rule += " (for type " + type + ")";
      if (!path.empty()) rule += " in " + path;
      Error(Join2(path, name), line, "", rule);
    }
  }

  void WalkValue(const KeySpec& spec, const YAML::Node& v, const std::string& path, int line, int override_line) {
    source_->spots[path] = SourceSpot{line, FlowText(v)};
    const std::string written = FlowText(v);
    auto expect = [&](const std::string& what) { Error(path, line, written, "wrong type: expected " + what); };
    switch (spec.type) {
      case KeyType::kNumber:
      case KeyType::kInteger: {
        if (!v.IsScalar()) return expect(spec.type == KeyType::kNumber ? "a number" : "a whole number");
        CheckNumber(spec, v.Scalar(), path, line, written, "");
        return;
      }
      case KeyType::kBool: {
        bool b = false;
        if (!v.IsScalar() || !YAML::convert<bool>::decode(v, b)) return expect("true or false");
        return;
      }
      case KeyType::kString:
        if (!v.IsScalar()) return expect("text");
        if (v.Scalar().empty()) Error(path, line, "\"\"", "must not be empty");
        return;
      case KeyType::kEnum: {
        if (!v.IsScalar()) return expect("one of " + Join(spec.choices, " | "));
        if (std::find(spec.choices.begin(), spec.choices.end(), v.Scalar()) == spec.choices.end()) {
          const std::string near = ClosestWord(v.Scalar(), spec.choices);
          Error(path, line, written,
                "not one of " + Join(spec.choices, " | ") + (near.empty() ? "" : " (did you mean " + near + "?)"));
        }
        return;
      }
      case KeyType::kVec3: {
        if (!v.IsSequence() || v.size() != 3) return expect("[x, y, z] (three numbers)");
        CheckElements(spec, v, path, line, written, KeyType::kNumber);
        return;
      }
      case KeyType::kVec3List: {
        if (!v.IsSequence() || v.size() == 0) return expect("a list of [x, y, z] (at least one)");
        for (size_t i = 0; i < v.size(); ++i) {
          if (!v[i].IsSequence() || v[i].size() != 3) {
            return expect("a list of [x, y, z]; entry " + std::to_string(i) + " is " + FlowText(v[i]));
          }
          if (!CheckElements(spec, v[i], path, line, written, KeyType::kNumber)) return;
        }
        return;
      }
      case KeyType::kNumberList:
      case KeyType::kIntegerList: {
        const bool integer = spec.type == KeyType::kIntegerList;
        if (!v.IsSequence() || v.size() == 0)
          return expect(integer ? "a list of whole numbers (at least one)" : "a list of numbers (at least one)");
        CheckElements(spec, v, path, line, written, integer ? KeyType::kInteger : KeyType::kNumber);
        return;
      }
      case KeyType::kNumberOrSix: {
        if (v.IsScalar()) {
          CheckNumber(spec, v.Scalar(), path, line, written, "");
          return;
        }
        if (!v.IsSequence() || v.size() != 6)
          return expect("one number, or six numbers [x0, x1, y0, y1, z0, z1]");
        CheckElements(spec, v, path, line, written, KeyType::kNumber);
        return;
      }
      case KeyType::kMap:
        if (!v.IsMap()) return expect("a block of keys");
        WalkMap(v, spec.path, path, line, override_line);
        return;
      case KeyType::kNamedMap: {
        if (!v.IsMap()) return expect("a block of named entries");
        static const std::regex kName("[A-Za-z0-9_-]+");
        std::set<std::string> seen;
        for (auto it = v.begin(); it != v.end(); ++it) {
          const int entry_line = Line(it->first, line, override_line);
          const std::string name = it->first.IsScalar() ? it->first.Scalar() : FlowText(it->first);
          const std::string entry_path = path + "." + name;
          if (!it->first.IsScalar() || !std::regex_match(name, kName)) {
            Error(entry_path, entry_line, "", "a name may hold letters, digits, _ and - only");
            continue;
          }
          if (!seen.insert(name).second) {
            Error(entry_path, entry_line, "", "duplicate name (it appears twice in " + path + ")");
            continue;
          }
          const KeySpec* entry = FindKey(spec.path + ".*");
          if (entry) WalkValue(*entry, it->second, entry_path, entry_line, override_line);
        }
        return;
      }
      case KeyType::kList: {
        if (!v.IsSequence()) return expect("a list of blocks (- {key: value, ...})");
        const KeySpec* elem = FindKey(spec.path + "[]");
        for (size_t i = 0; i < v.size(); ++i) {
          const std::string elem_path = path + "[" + std::to_string(i) + "]";
          int elem_line = Line(v[i], line, override_line);
          int elem_override = override_line;
          auto ov = doc_.override_lines.find(elem_path);
          if (ov != doc_.override_lines.end()) elem_line = elem_override = ov->second;
          if (!v[i].IsMap()) {
            Error(elem_path, elem_line, FlowText(v[i]), "wrong type: expected a block of keys");
            continue;
          }
          source_->spots[elem_path] = SourceSpot{elem_line, FlowText(v[i])};
          if (elem) {
            WalkMap(v[i], spec.path + "[]", elem_path, elem_line, elem_override);
          } else {
            WalkMap(v[i], spec.path + "[]", elem_path, elem_line, elem_override);
          }
        }
        return;
      }
      case KeyType::kAny:
        return;
    }
  }

 private:
  static std::string Join2(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }
  static std::string LastName(const std::string& pattern) {
    const size_t dot = pattern.rfind('.');
    return dot == std::string::npos ? pattern : pattern.substr(dot + 1);
  }
  // A node's line: its own mark, else the sweep entry that generated it, else the parent's line.
  static int Line(const YAML::Node& n, int parent_line, int override_line) {
    return NodeLine(n, override_line > 0 ? override_line : parent_line);
  }

  bool CheckNumber(const KeySpec& spec, const std::string& text, const std::string& path, int line,
                   const std::string& written, const std::string& element) {
    const bool integer = spec.type == KeyType::kInteger || spec.type == KeyType::kIntegerList;
    double v = 0;
    NumberParse p;
    if (integer) {
      long long iv = 0;
      p = ParseInteger(text, &iv);
      v = static_cast<double>(iv);
    } else {
      p = ParseNumber(text, &v);
    }
    if (p == NumberParse::kNotFinite) {
      Error(path, line, written, element + "not a finite number (NaN and infinity are refused)");
      return false;
    }
    if (p == NumberParse::kNotNumber) {
      Error(path, line, written, "wrong type: " + element + "expected " + (integer ? "a whole number" : "a number"));
      return false;
    }
    if (!spec.range.Contains(v)) {
      Error(path, line, written, element + RangeRule(spec.range));
      return false;
    }
    return true;
  }

  bool CheckElements(const KeySpec& spec, const YAML::Node& seq, const std::string& path, int line,
                     const std::string& written, KeyType element_type) {
    KeySpec s = spec;
    s.type = element_type;
    for (size_t i = 0; i < seq.size(); ++i) {
      if (!seq[i].IsScalar()) {
        Error(path, line, written, "wrong type: element " + std::to_string(i) + " is not a number");
        return false;
      }
      if (!CheckNumber(s, seq[i].Scalar(), path, line, written, seq.size() > 1 ? "each element " : "")) return false;
    }
    return true;
  }

  const SceneDocument& doc_;
  Diagnostics* diags_;
  SceneSource* source_;
  std::set<std::string> bad_;
};

// ---------------------------------------------------------------------------------------------
// Typed reads of walked values, with the table's defaults. Values that failed the walk read as
// their default (their error is already reported).

const KeySpec& Spec(const std::string& pattern) {
  const KeySpec* k = FindKey(pattern);
  if (!k) throw UpsimError("scene: key pattern not in the table: " + pattern);
  return *k;
}

double DefaultNumber(const std::string& pattern) {
  double v = 0;
  const KeySpec& k = Spec(pattern);
  if (!k.default_yaml.empty()) ParseNumber(k.default_yaml, &v);
  return v;
}

std::string Join2(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

struct Reader {
  const Walker& walker;

  bool Has(const YAML::Node& m, const std::string& key) const { return Child(m, key).IsDefined(); }
  bool Good(const YAML::Node& m, const std::string& path, const std::string& key) const {
    return Has(m, key) && !walker.Bad(Join2(path, key));
  }
  double Num(const YAML::Node& m, const std::string& pattern, const std::string& path, const std::string& key) const {
    double v = 0;
    const YAML::Node n = Child(m, key);
    if (n.IsDefined() && n.IsScalar() && !walker.Bad(Join2(path, key)) &&
        ParseNumber(n.Scalar(), &v) == NumberParse::kOk)
      return v;
    return DefaultNumber(Join2(pattern, key));
  }
  std::optional<double> OptNum(const YAML::Node& m, const std::string& path, const std::string& key) const {
    double v = 0;
    const YAML::Node n = Child(m, key);
    if (n.IsDefined() && n.IsScalar() && !walker.Bad(Join2(path, key)) &&
        ParseNumber(n.Scalar(), &v) == NumberParse::kOk)
      return v;
    return std::nullopt;
  }
  long long Int(const YAML::Node& m, const std::string& pattern, const std::string& path, const std::string& key) const {
    long long v = 0;
    const YAML::Node n = Child(m, key);
    if (n.IsDefined() && n.IsScalar() && !walker.Bad(Join2(path, key)) &&
        ParseInteger(n.Scalar(), &v) == NumberParse::kOk)
      return v;
    const KeySpec& k = Spec(Join2(pattern, key));
    if (!k.default_yaml.empty()) ParseInteger(k.default_yaml, &v);
    return v;
  }
  std::string Str(const YAML::Node& m, const std::string& pattern, const std::string& path, const std::string& key) const {
    const YAML::Node n = Child(m, key);
    if (n.IsDefined() && n.IsScalar() && !walker.Bad(Join2(path, key))) return n.Scalar();
    return Spec(Join2(pattern, key)).default_yaml;
  }
  bool Bool(const YAML::Node& m, const std::string& pattern, const std::string& path, const std::string& key) const {
    bool b = false;
    const YAML::Node n = Child(m, key);
    if (n.IsDefined() && n.IsScalar() && !walker.Bad(Join2(path, key)) && YAML::convert<bool>::decode(n, b)) return b;
    const std::string d = Spec(Join2(pattern, key)).default_yaml;
    return d == "true";
  }
  // Index of the enum value among the choices (the default when absent or bad).
  int Enum(const YAML::Node& m, const std::string& pattern, const std::string& path, const std::string& key) const {
    const KeySpec& k = Spec(Join2(pattern, key));
    std::string s = Str(m, pattern, path, key);
    auto it = std::find(k.choices.begin(), k.choices.end(), s);
    if (it == k.choices.end()) it = std::find(k.choices.begin(), k.choices.end(), k.default_yaml);
    return it == k.choices.end() ? 0 : static_cast<int>(it - k.choices.begin());
  }
  std::optional<Vec3> Vec(const YAML::Node& m, const std::string& path, const std::string& key) const {
    const YAML::Node n = Child(m, key);
    if (!n.IsDefined() || walker.Bad(Join2(path, key)) || !n.IsSequence() || n.size() != 3) return std::nullopt;
    return ToVec3(n);
  }
  static std::optional<Vec3> ToVec3(const YAML::Node& n) {
    Vec3 v;
    for (int i = 0; i < 3; ++i) {
      double x = 0;
      if (!n[i].IsScalar() || ParseNumber(n[i].Scalar(), &x) != NumberParse::kOk) return std::nullopt;
      v[i] = x;
    }
    return v;
  }
  std::vector<Vec3> VecList(const YAML::Node& m, const std::string& path, const std::string& key) const {
    std::vector<Vec3> out;
    const YAML::Node n = Child(m, key);
    if (!n.IsDefined() || walker.Bad(Join2(path, key)) || !n.IsSequence()) return out;
    for (const YAML::Node& e : n) {
      if (auto v = ToVec3(e)) out.push_back(*v);
    }
    return out;
  }
  std::vector<long long> IntList(const YAML::Node& m, const std::string& path, const std::string& key) const {
    std::vector<long long> out;
    const YAML::Node n = Child(m, key);
    if (!n.IsDefined() || walker.Bad(Join2(path, key)) || !n.IsSequence()) return out;
    for (const YAML::Node& e : n) {
      long long x = 0;
      if (e.IsScalar() && ParseInteger(e.Scalar(), &x) == NumberParse::kOk) out.push_back(x);
    }
    return out;
  }
};

// ---------------------------------------------------------------------------------------------
// Transducer files.

std::map<std::string, TransducerInfo> ScanTransducers(const std::string& data_dir) {
  std::map<std::string, TransducerInfo> out;
  out["ideal"] = TransducerInfo{"ideal", "", 0, 0};
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path dir = fs::path(data_dir) / "transducers";
  if (!fs::is_directory(dir, ec)) return out;
  // data/transducers/*.txt lines are `key value` (acoustics/transducer.h); `key: value` and
  // `key = value` are read too. Comment lines (#) are skipped.
  static const std::regex kLine(R"(^\s*([A-Za-z_][A-Za-z_0-9]*)\s*(?:[:=]\s*|\s+)([-+0-9.eE]+)\s*(#.*)?$)");
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file(ec) || e.path().extension() != ".txt") continue;
    TransducerInfo info;
    info.name = e.path().stem().string();
    info.path = e.path().string();
    double center = 0, bandwidth = 0, upper = 0;
    std::ifstream in(e.path());
    std::string line;
    std::smatch m;
    for (int n = 0; n < 2000 && std::getline(in, line); ++n) {
      if (!std::regex_match(line, m, kLine)) continue;
      double v = 0;
      if (ParseNumber(m[2].str(), &v) != NumberParse::kOk || v <= 0) continue;
      const std::string key = m[1].str();
      if (key == "center_frequency_hz" || key == "centre_frequency_hz") center = v;
      else if (key == "bandwidth_hz" || key == "bandwidth_3db_hz") bandwidth = v;
      else if (key == "upper_frequency_hz" || key == "high_hz" || key == "f_high_hz" || key == "max_frequency_hz")
        upper = v;
    }
    info.center_frequency_hz = center;
    info.upper_frequency_hz = upper > 0 ? upper : (center > 0 ? center + bandwidth / 2 : 0);
    out[info.name] = info;
  }
  return out;
}

// Numeric lines of a text file (samples waveform); -1 when it cannot be read.
long long CountSamples(const std::string& path) {
  std::ifstream in(path);
  if (!in) return -1;
  long long n = 0;
  std::string line;
  while (std::getline(in, line)) {
    double v = 0;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    if (ParseNumber(line, &v) == NumberParse::kOk) ++n;
  }
  return n;
}

bool IsHdf5Name(const std::string& file) {
  const std::string ext = std::filesystem::path(file).extension().string();
  return ext == ".h5" || ext == ".hdf5" || ext == ".he5";
}

const char* WaveformTypeName(WaveformType t) {
  switch (t) {
    case WaveformType::kChirp: return "chirp";
    case WaveformType::kFmcw: return "fmcw";
    case WaveformType::kToneBurst: return "tone_burst";
    case WaveformType::kOrthogonalChirp: return "orthogonal_chirp";
    case WaveformType::kFhss: return "fhss";
    case WaveformType::kSamples: return "samples";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------------
// The parse: fill the structs, then every cross-key rule.

class Parser {
 public:
  Parser(const SceneDocument& doc, Scene* scene, Diagnostics* diags, const ParseOptions& options)
      : doc_(doc), scene_(scene), diags_(diags), walker_(doc, diags, &scene->source), r_{walker_} {
    data_dir_ = options.data_dir.empty() ? std::string(UPSIM_SOURCE_DIR) + "/data" : options.data_dir;
  }

  void Run() {
    const YAML::Node& root = doc_.root;
    scene_->source.file = doc_.path;
    const int root_line = NodeLine(root, 1);
    scene_->source.spots[""] = SourceSpot{root_line, ""};
    if (!root.IsMap()) {
      diags_->Error(doc_.path, root_line, "", "", "a scene is a block of keys (upsim: 1, room: ..., ...)");
      return;
    }
    walker_.WalkMap(root, "", "", root_line, 0);
    ReadTop(root);
    ReadMedium(Child(root, "medium"));
    ReadRoom(Child(root, "room"));
    ReadPropagation(Child(root, "propagation"));
    scene_->transducers = ScanTransducers(data_dir_);
    ReadWaveforms(Child(root, "waveforms"));
    ReadTransducers(root);
    ReadReflectors(Child(root, "reflectors"));
    ReadAccess(Child(root, "access"));
    ReadNoise(Child(root, "noise"));
    ReadMultipath(Child(root, "multipath"));
    ReadPositioning(Child(root, "positioning"));
    ReadLimits(Child(root, "limits"));
    ReadSweep(Child(root, "sweep"));
    CheckIds();
    CheckSampleRate();
    ResolveDuration();
    ReadEstimators(Child(root, "estimators"));
    CheckPositioning();
    CheckBudget();
  }

 private:
  void Error(const std::string& path, const std::string& rule) {
    scene_->ReportError(path, rule, diags_);
  }
  bool Bad(const std::string& path) const { return walker_.Bad(path); }
  // True when neither the path nor any ancestor failed the walk.
  bool Clean(const std::string& path) const {
    for (const std::string& b : walker_.bad()) {
      if (path == b || (path.size() > b.size() && path.compare(0, b.size(), b) == 0 &&
                        (path[b.size()] == '.' || path[b.size()] == '[')))
        return false;
    }
    return true;
  }

  void ReadTop(const YAML::Node& root) {
    Scene& s = *scene_;
    s.schema_version = ToInt(r_.Int(root, "", "", "upsim"));
    s.name = r_.Str(root, "", "", "name");
    if (s.name.empty()) s.name = std::filesystem::path(doc_.path).stem().string();
    s.sample_rate_hz = r_.Num(root, "", "", "sample_rate_hz");
    if (auto d = r_.OptNum(root, "", "duration_s")) {
      s.duration_s = *d;
      s.duration_auto = false;
    } else {
      s.duration_auto = true;
    }
    s.trials = r_.Int(root, "", "", "trials");
    s.seed = static_cast<std::uint64_t>(r_.Int(root, "", "", "seed"));
  }

  void ReadMedium(const YAML::Node& m) {
    MediumSpec& md = scene_->medium;
    const std::string p = "medium";
    md.temperature_c = r_.Num(m, p, p, "temperature_c");
    md.relative_humidity_pct = r_.Num(m, p, p, "relative_humidity_pct");
    md.pressure_kpa = r_.Num(m, p, p, "pressure_kpa");
    md.speed_of_sound_m_s = r_.OptNum(m, p, "speed_of_sound_m_s");
    md.air_absorption = static_cast<AirAbsorption>(r_.Enum(m, p, p, "air_absorption"));
    md.resolved_speed_of_sound_m_s = md.speed_of_sound_m_s
                                         ? *md.speed_of_sound_m_s
                                         : acoustics::SpeedOfSoundCramer(md.temperature_c, md.relative_humidity_pct, md.pressure_kpa);
  }

  void ReadRoom(const YAML::Node& m) {
    RoomSpec& room = scene_->room;
    if (auto v = r_.Vec(m, "room", "size_m")) {
      room.size_m = *v;
      room_ok_ = true;
    }
    room.reflection.fill(DefaultNumber("room.reflection"));
    const YAML::Node refl = Child(m, "reflection");
    if (refl.IsDefined() && !Bad("room.reflection")) {
      if (refl.IsScalar()) {
        double b = 0;
        if (ParseNumber(refl.Scalar(), &b) == NumberParse::kOk) room.reflection.fill(b);
      } else if (refl.IsSequence() && refl.size() == 6) {
        for (int w = 0; w < 6; ++w) ParseNumber(refl[w].Scalar(), &room.reflection[w]);
      }
    }
  }

  void ReadPropagation(const YAML::Node& m) {
    PropagationSpec& p = scene_->propagation;
    p.model = static_cast<PropagationModel>(r_.Enum(m, "propagation", "propagation", "model"));
    p.max_order = ToInt(r_.Int(m, "propagation", "propagation", "max_order"));
  }

  // Inside the room and at least kMinWallDistanceM from every wall.
  void CheckInside(const Vec3& p, const std::string& path, const std::string& what) {
    if (!room_ok_) return;
    const Box box = scene_->room.box();
    const std::string size = "size_m = " + FormatVec3(scene_->room.size_m);
    if (!box.Contains(p)) {
      Error(path, what + "outside the room (" + size + ")");
      return;
    }
    if (box.DistanceToNearestWall(p) < kMinWallDistanceM) {
      int wall = 0;
      double best = 1e300;
      for (int a = 0; a < 3; ++a) {
        if (p[a] < best) best = p[a], wall = 2 * a;
        if (scene_->room.size_m[a] - p[a] < best) best = scene_->room.size_m[a] - p[a], wall = 2 * a + 1;
      }
      Error(path, what + "on wall " + std::string(kWallNames[wall]) + " (" + size +
                      "): keep it at least 1 mm inside every wall");
    }
  }

  // position_m or placement of a transmitter or receiver.
  PlacementSpec ReadPlacement(const YAML::Node& e, const std::string& pattern, const std::string& path,
                              Vec3* nominal) {
    PlacementSpec pl;
    const bool has_pos = r_.Has(e, "position_m");
    const bool has_pl = r_.Has(e, "placement");
    if (has_pos && has_pl) {
      Error(path + ".placement", "give either position_m or placement, not both");
    } else if (!has_pos && !has_pl) {
      Error(path + ".position_m", "missing required key in " + path + " (position_m, or placement:)");
    }
    if (has_pos && !has_pl) {
      if (auto v = r_.Vec(e, path, "position_m")) {
        pl.positions_m = {*v};
        CheckInside(*v, path + ".position_m", "");
      }
    } else if (has_pl && Clean(path + ".placement")) {
      const YAML::Node m = Child(e, "placement");
      const std::string pp = pattern + ".placement", p = path + ".placement";
      pl.type = static_cast<PlacementType>(r_.Enum(m, pp, p, "type"));
      switch (pl.type) {
        case PlacementType::kFixed:
          if (auto v = r_.Vec(m, p, "position_m")) {
            pl.positions_m = {*v};
            CheckInside(*v, p + ".position_m", "");
          }
          break;
        case PlacementType::kList:
        case PlacementType::kTrajectory: {
          pl.positions_m = r_.VecList(m, p, "positions_m");
          for (size_t i = 0; i < pl.positions_m.size(); ++i) {
            CheckInside(pl.positions_m[i], p + ".positions_m",
                        "entry " + std::to_string(i) + " " + FormatVec3(pl.positions_m[i]) + " is ");
          }
          break;
        }
        case PlacementType::kGrid:
        case PlacementType::kRandom: {
          auto lo = r_.Vec(m, p, "min_m");
          auto hi = r_.Vec(m, p, "max_m");
          if (lo && hi) {
            pl.min_m = *lo;
            pl.max_m = *hi;
            bool ordered = true;
            for (int a = 0; a < 3; ++a) ordered = ordered && (*lo)[a] <= (*hi)[a];
            if (!ordered) Error(p + ".max_m", "below min_m = " + FormatVec3(*lo) + " on some axis");
            CheckInside(*lo, p + ".min_m", "");
            CheckInside(*hi, p + ".max_m", "");
          }
          if (pl.type == PlacementType::kGrid && Clean(p + ".counts")) {
            const std::vector<long long> c = r_.IntList(m, p, "counts");
            if (c.size() != 3) {
              if (r_.Has(m, "counts")) Error(p + ".counts", "expected three counts [nx, ny, nz]");
            } else if (c[0] * c[1] * c[2] > 1000000) {
              Error(p + ".counts", "more than 1000000 grid points");
            } else if (lo && hi) {
              for (int a = 0; a < 3; ++a) pl.counts[a] = static_cast<int>(c[a]);
              for (int k = 0; k < pl.counts[2]; ++k)
                for (int j = 0; j < pl.counts[1]; ++j)
                  for (int i = 0; i < pl.counts[0]; ++i) {
                    Vec3 q;
                    const int idx[3] = {i, j, k};
                    for (int a = 0; a < 3; ++a) {
                      q[a] = pl.counts[a] == 1 ? pl.min_m[a]
                                               : pl.min_m[a] + (pl.max_m[a] - pl.min_m[a]) * idx[a] / (pl.counts[a] - 1);
                    }
                    pl.positions_m.push_back(q);
                  }
            }
          }
          break;
        }
      }
    }
    if (pl.type == PlacementType::kRandom) {
      *nominal = 0.5 * (pl.min_m + pl.max_m);
    } else if (!pl.positions_m.empty()) {
      *nominal = pl.positions_m.front();
    }
    return pl;
  }

  void CheckFacing(const YAML::Node& e, const std::string& path, std::optional<Vec3>* facing) {
    *facing = r_.Vec(e, path, "facing");
    if (*facing && facing->value().norm() == 0) {
      Error(path + ".facing", "a direction must not be the zero vector");
      facing->reset();
    }
  }

  void CheckTransducerName(const std::string& name, const std::string& path) {
    if (Bad(path)) return;
    if (scene_->transducers.count(name)) return;
    std::vector<std::string> known;
    for (const auto& [n, info] : scene_->transducers) known.push_back(n);
    const std::string near = ClosestWord(name, known);
    Error(path, "unknown transducer (known: " + Join(known, ", ") + ", from " + data_dir_ +
                    "/transducers/<name>.txt)" + (near.empty() ? "" : "; did you mean " + near + "?"));
  }

  void ReadTransducers(const YAML::Node& root) {
    const YAML::Node tx = Child(root, "transmitters");
    if (tx.IsSequence() && !Bad("transmitters")) {
      if (tx.size() == 0) Error("transmitters", "needs at least one transmitter");
      for (size_t i = 0; i < tx.size(); ++i) {
        const std::string path = "transmitters[" + std::to_string(i) + "]";
        const YAML::Node e = tx[i];
        if (!e.IsMap()) {  // reported by the walk; a placeholder keeps indices aligned
          scene_->transmitters.emplace_back();
          tx_nodes_.push_back(e);
          continue;
        }
        const std::string pat = "transmitters[]";
        TransmitterSpec t;
        t.id = r_.Str(e, pat, path, "id");
        t.placement = ReadPlacement(e, pat, path, &t.position_m);
        t.transducer = r_.Str(e, pat, path, "transducer");
        CheckTransducerName(t.transducer, path + ".transducer");
        CheckFacing(e, path, &t.facing);
        t.source_level_db = r_.OptNum(e, path, "source_level_db");
        t.waveform = r_.Str(e, pat, path, "waveform");
        t.start_s = r_.Num(e, pat, path, "start_s");
        scene_->transmitters.push_back(t);
        tx_nodes_.push_back(e);
      }
    }
    const YAML::Node rx = Child(root, "receivers");
    if (rx.IsSequence() && !Bad("receivers")) {
      if (rx.size() == 0) Error("receivers", "needs at least one receiver");
      for (size_t i = 0; i < rx.size(); ++i) {
        const std::string path = "receivers[" + std::to_string(i) + "]";
        const YAML::Node e = rx[i];
        if (!e.IsMap()) {  // reported by the walk; a placeholder keeps indices aligned
          scene_->receivers.emplace_back();
          continue;
        }
        const std::string pat = "receivers[]";
        ReceiverSpec r;
        r.id = r_.Str(e, pat, path, "id");
        r.placement = ReadPlacement(e, pat, path, &r.position_m);
        r.transducer = r_.Str(e, pat, path, "transducer");
        CheckTransducerName(r.transducer, path + ".transducer");
        CheckFacing(e, path, &r.facing);
        r.sensitivity_db = r_.OptNum(e, path, "sensitivity_db");
        const YAML::Node ft = Child(e, "feedthrough");
        if (ft.IsMap()) {
          r.feedthrough.enabled = true;
          r.feedthrough.gain = r_.Num(ft, pat + ".feedthrough", path + ".feedthrough", "gain");
          r.feedthrough.delay_s = r_.Num(ft, pat + ".feedthrough", path + ".feedthrough", "delay_s");
        }
        scene_->receivers.push_back(r);
      }
    }
    // Fixed transmitter-receiver pairs must not coincide.
    for (size_t i = 0; i < scene_->transmitters.size(); ++i) {
      const TransmitterSpec& t = scene_->transmitters[i];
      if (t.placement.type != PlacementType::kFixed || t.placement.positions_m.empty()) continue;
      for (size_t j = 0; j < scene_->receivers.size(); ++j) {
        const ReceiverSpec& r = scene_->receivers[j];
        if (r.placement.type != PlacementType::kFixed || r.placement.positions_m.empty()) continue;
        const double d = (t.position_m - r.position_m).norm();
        if (d < kMinTransducerSeparationM) {
          Error(ReceiverPositionPath(j), "only " + Fmt(d * 1000) + " mm from transmitters[" + std::to_string(i) +
                                             "] (" + t.id + "): a transmitter and a receiver must be at least 1 mm apart");
        }
      }
    }
  }

  std::string ReceiverPositionPath(size_t j) const {
    const std::string p = "receivers[" + std::to_string(j) + "]";
    return scene_->source.spots.count(p + ".position_m") ? p + ".position_m" : p + ".placement";
  }

  void ReadReflectors(const YAML::Node& list) {
    if (!list.IsSequence()) return;
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string path = "reflectors[" + std::to_string(i) + "]", pat = "reflectors[]";
      const YAML::Node e = list[i];
      if (!e.IsMap()) continue;
      ReflectorSpec rf;
      rf.id = r_.Str(e, pat, path, "id");
      rf.type = static_cast<ReflectorType>(r_.Enum(e, pat, path, "type"));
      if (auto p = r_.Vec(e, path, "position_m")) {
        rf.position_m = *p;
        CheckInside(*p, path + ".position_m", "");
      }
      if (rf.type == ReflectorType::kPlane) {
        if (auto n = r_.Vec(e, path, "normal")) {
          if (n->norm() == 0) Error(path + ".normal", "a direction must not be the zero vector");
          else rf.normal = n->normalized();
        }
      }
      rf.reflection = r_.Num(e, pat, path, "reflection");
      scene_->reflectors.push_back(rf);
    }
  }

  void ReadWaveforms(const YAML::Node& map) {
    if (!map.IsMap()) return;
    const std::string pat = "waveforms.*";
    const double fs_hz = scene_->sample_rate_hz;
    for (auto it = map.begin(); it != map.end(); ++it) {
      if (!it->first.IsScalar()) continue;
      const std::string name = it->first.Scalar();
      const std::string path = "waveforms." + name;
      const YAML::Node e = it->second;
      if (!e.IsMap() || scene_->waveforms.count(name) || !Clean(path)) continue;
      WaveformSpec w;
      w.name = name;
      w.type = static_cast<WaveformType>(r_.Enum(e, pat, path, "type"));
      const bool typed = r_.Good(e, path, "type");
      w.amplitude = r_.Num(e, pat, path, "amplitude");
      w.taper = static_cast<Taper>(r_.Enum(e, pat, path, "taper"));
      w.taper_ratio = r_.Num(e, pat, path, "taper_ratio");
      switch (w.type) {
        case WaveformType::kChirp:
        case WaveformType::kFmcw:
        case WaveformType::kOrthogonalChirp:
          w.f_start_hz = r_.Num(e, pat, path, "f_start_hz");
          w.f_stop_hz = r_.Num(e, pat, path, "f_stop_hz");
          w.duration_s = r_.Num(e, pat, path, "duration_s");
          w.top_frequency_hz = std::max(w.f_start_hz, w.f_stop_hz);
          w.emission_duration_s = w.duration_s;
          top_key_[name] = path + (w.f_stop_hz >= w.f_start_hz ? ".f_stop_hz" : ".f_start_hz");
          if (w.type == WaveformType::kChirp) {
            w.law = static_cast<SweepLaw>(r_.Enum(e, pat, path, "law"));
          } else if (w.type == WaveformType::kFmcw) {
            w.law = static_cast<SweepLaw>(r_.Enum(e, pat, path, "law"));
            w.n_periods = ToInt(r_.Int(e, pat, path, "n_periods"));
            w.emission_duration_s = w.n_periods * w.duration_s;
          } else {
            w.n_members = ToInt(r_.Int(e, pat, path, "n_members"));
            w.member = ToInt(r_.Int(e, pat, path, "member"));
            if (r_.Good(e, path, "member") && r_.Good(e, path, "n_members") && w.member >= w.n_members) {
              Error(path + ".member", "must be below n_members = " + std::to_string(w.n_members) +
                                          " (members are 0 .. " + std::to_string(w.n_members - 1) + ")");
            }
            // Member i is the base spectrum shifted by i bins of 1 / (M T).
            if (w.n_members > 0 && w.duration_s > 0)
              w.top_frequency_hz += (w.n_members - 1) / (w.n_members * w.duration_s);
            w.emission_duration_s = w.n_members * w.duration_s;
          }
          break;
        case WaveformType::kToneBurst:
          w.frequency_hz = r_.Num(e, pat, path, "frequency_hz");
          w.n_cycles = ToInt(r_.Int(e, pat, path, "n_cycles"));
          w.top_frequency_hz = w.frequency_hz;
          w.emission_duration_s = w.frequency_hz > 0 ? w.n_cycles / w.frequency_hz : 0;
          top_key_[name] = path + ".frequency_hz";
          break;
        case WaveformType::kFhss: {
          w.f_low_hz = r_.Num(e, pat, path, "f_low_hz");
          w.slot_spacing_hz = r_.Num(e, pat, path, "slot_spacing_hz");
          w.n_slots = ToInt(r_.Int(e, pat, path, "n_slots"));
          w.n_hops = ToInt(r_.Int(e, pat, path, "n_hops"));
          w.hop_duration_s = r_.Num(e, pat, path, "hop_duration_s");
          w.user = ToInt(r_.Int(e, pat, path, "user"));
          for (long long s : r_.IntList(e, path, "pattern")) w.pattern.push_back(static_cast<int>(s));
          if (!w.pattern.empty() && r_.Good(e, path, "n_slots")) {
            for (size_t h = 0; h < w.pattern.size(); ++h) {
              if (w.pattern[h] >= w.n_slots) {
                Error(path + ".pattern", "hop " + std::to_string(h) + " names slot " + std::to_string(w.pattern[h]) +
                                             ", but n_slots = " + std::to_string(w.n_slots) + " (slots are 0 .. " +
                                             std::to_string(w.n_slots - 1) + ")");
                break;
              }
            }
          }
          if (!w.pattern.empty() && r_.Good(e, path, "n_hops") && static_cast<int>(w.pattern.size()) != w.n_hops) {
            Error(path + ".pattern", "has " + std::to_string(w.pattern.size()) + " hops, but n_hops = " +
                                         std::to_string(w.n_hops));
          }
          if (w.pattern.empty() && r_.Good(e, path, "user") && r_.Good(e, path, "n_slots") && w.user >= w.n_slots) {
            Error(path + ".user", "must be below n_slots = " + std::to_string(w.n_slots) +
                                      ": only n_slots users can hop without ever sharing a slot in a hop");
          }
          w.top_frequency_hz = w.f_low_hz + static_cast<double>(w.n_slots) * w.slot_spacing_hz;
          w.emission_duration_s = w.n_hops * w.hop_duration_s;
          top_key_[name] = path + ".n_slots";
          break;
        }
        case WaveformType::kSamples: {
          w.file = r_.Str(e, pat, path, "file");
          w.dataset = r_.Str(e, pat, path, "dataset");
          w.max_frequency_hz = r_.OptNum(e, path, "max_frequency_hz");
          if (w.max_frequency_hz) {
            w.top_frequency_hz = *w.max_frequency_hz;
            top_key_[name] = path + ".max_frequency_hz";
          }
          if (!w.file.empty() && r_.Good(e, path, "file")) {
            namespace fs = std::filesystem;
            std::error_code ec;
            const fs::path beside = fs::path(doc_.path).parent_path() / w.file;
            const fs::path in_data = fs::path(data_dir_) / w.file;
            if (fs::path(w.file).is_absolute() && fs::is_regular_file(w.file, ec)) w.resolved_file = w.file;
            else if (fs::is_regular_file(beside, ec)) w.resolved_file = beside.string();
            else if (fs::is_regular_file(in_data, ec)) w.resolved_file = in_data.string();
            if (w.resolved_file.empty()) {
              Error(path + ".file", "no such file beside the scene (" + beside.string() + ") or in the data folder (" +
                                        in_data.string() + ")");
            } else if (IsHdf5Name(w.file)) {
              if (w.dataset.empty()) Error(path + ".file", "an HDF5 file needs `dataset:` (the path of the samples in it)");
            } else {
              const long long n = CountSamples(w.resolved_file);
              if (n <= 0) Error(path + ".file", "holds no samples (one number per line)");
              else if (fs_hz > 0) w.emission_duration_s = n / fs_hz;
            }
          }
          break;
        }
      }
      (void)typed;
      scene_->waveforms[name] = w;
      scene_->waveform_order.push_back(name);
    }
  }

  void ReadAccess(const YAML::Node& m) {
    Scene& s = *scene_;
    AccessSpec& a = s.access;
    const size_t n_tx = s.transmitters.size();
    if (m.IsMap() && Clean("access")) {
      a.enabled = true;
      a.scheme = static_cast<AccessScheme>(r_.Enum(m, "access", "access", "scheme"));
      a.waveform = r_.Str(m, "access", "access", "waveform");
      if (r_.Good(m, "access", "waveform")) CheckWaveformRef(a.waveform, "access.waveform");
      for (size_t i = 0; i < n_tx; ++i) {
        const std::string path = "transmitters[" + std::to_string(i) + "]";
        for (const char* key : {"waveform", "start_s"}) {
          if (r_.Has(tx_nodes_[i], key)) {
            Error(path + "." + key, std::string("set by access: (scheme ") + SchemeName(a.scheme) +
                                        "); remove it from the transmitter");
          }
        }
      }
      auto base_it = s.waveforms.find(a.waveform);
      const WaveformSpec* base = base_it == s.waveforms.end() ? nullptr : &base_it->second;
      if (base && r_.Good(m, "access", "scheme")) {
        const WaveformType t = base->type;
        auto refuse = [&](const std::string& need) {
          Error("access.scheme", std::string("needs ") + need + " base waveform, but access.waveform = " + a.waveform +
                                     " is a " + WaveformTypeName(t));
        };
        switch (a.scheme) {
          case AccessScheme::kOrthogonalChirp:
            if (t != WaveformType::kChirp) refuse("a chirp");
            break;
          case AccessScheme::kFdm:
            if (t != WaveformType::kChirp && t != WaveformType::kFmcw) refuse("a chirp (or fmcw)");
            break;
          case AccessScheme::kFhss:
            if (t != WaveformType::kFhss) refuse("an fhss");
            else if (!base->pattern.empty())
              Error("access.scheme", "fhss access derives one pattern per transmitter from its index; remove "
                                     "waveforms." + a.waveform + ".pattern");
            else if (static_cast<int>(n_tx) > base->n_slots)
              Error("access.scheme", "fhss access gives each of the " + std::to_string(n_tx) +
                                         " transmitters its own pattern, but waveforms." + a.waveform + " has only " +
                                         std::to_string(base->n_slots) + " slots (at most n_slots users never collide)");
            break;
          default:
            break;
        }
      }
      const double base_len = base ? base->emission_duration_s : 0;
      const double c = s.medium.resolved_speed_of_sound_m_s;
      if (auto slot = r_.OptNum(m, "access", "slot_s")) {
        a.slot_s = *slot;
        if (a.scheme == AccessScheme::kTdm && base && base_len > 0 && a.slot_s < base_len) {
          Error("access.slot_s", "shorter than the base emission (" + Fmt(base_len) + " s): TDM slots would overlap");
        }
      } else {
        a.slot_s = base_len + (room_ok_ && c > 0 ? s.room.size_m.norm() / c : 0) + 0.001;
      }
      for (size_t i = 0; i < n_tx; ++i) {
        TransmitterSpec& t = s.transmitters[i];
        t.waveform = a.waveform;
        t.access_index = static_cast<int>(i);
        t.start_s = a.scheme == AccessScheme::kTdm ? static_cast<double>(i) * a.slot_s : 0.0;
      }
    } else if (!m.IsDefined()) {
      for (size_t i = 0; i < n_tx; ++i) {
        const std::string path = "transmitters[" + std::to_string(i) + "]";
        if (!Clean(path)) continue;
        if (!r_.Has(tx_nodes_[i], "waveform")) {
          Error(path + ".waveform", "missing required key in " + path +
                                        " (name a waveform under waveforms:, or add an access: block)");
        } else if (r_.Good(tx_nodes_[i], path, "waveform")) {
          CheckWaveformRef(s.transmitters[i].waveform, path + ".waveform");
        }
      }
    }
  }

  static const char* SchemeName(AccessScheme s) {
    static const char* names[] = {"simultaneous", "tdm", "fdm", "orthogonal_chirp", "fhss"};
    return names[static_cast<int>(s)];
  }

  void CheckWaveformRef(const std::string& name, const std::string& path) {
    if (scene_->waveforms.count(name)) return;
    if (Clean("waveforms") && scene_->source.spots.count("waveforms." + name)) return;  // exists, but broken
    std::vector<std::string> names = scene_->waveform_order;
    const std::string near = ClosestWord(name, names);
    Error(path, "no waveform of that name under waveforms: (" +
                    (names.empty() ? std::string("none defined") : "defined: " + Join(names, ", ")) + ")" +
                    (near.empty() ? "" : "; did you mean " + near + "?"));
  }

  // The waveform a transmitter emits, or nullptr.
  const WaveformSpec* EmissionOf(const TransmitterSpec& t) const {
    auto it = scene_->waveforms.find(t.waveform);
    return it == scene_->waveforms.end() ? nullptr : &it->second;
  }
  // Emission type and length of transmitter t, after access.
  WaveformType EmissionType(const TransmitterSpec& t) const {
    const WaveformSpec* w = EmissionOf(t);
    if (!w) return WaveformType::kSamples;
    if (scene_->access.enabled && scene_->access.scheme == AccessScheme::kOrthogonalChirp)
      return WaveformType::kOrthogonalChirp;
    return w->type;
  }
  double EmissionLength(const TransmitterSpec& t) const {
    const WaveformSpec* w = EmissionOf(t);
    if (!w) return 0;
    if (scene_->access.enabled && scene_->access.scheme == AccessScheme::kOrthogonalChirp)
      return static_cast<double>(scene_->transmitters.size()) * w->duration_s;
    return w->emission_duration_s;
  }

  void ReadNoise(const YAML::Node& m) {
    NoiseSpec& n = scene_->noise;
    if (!m.IsMap() || !Clean("noise")) return;
    const bool snr = r_.Has(m, "snr_db"), sd = r_.Has(m, "std");
    n.jitter_s = r_.Num(m, "noise", "noise", "jitter_s");
    n.reference = static_cast<SnrReference>(r_.Enum(m, "noise", "noise", "reference"));
    if (snr && sd) {
      Error("noise.std", "give either snr_db or std, not both");
    } else if (snr) {
      n.mode = NoiseMode::kSnr;
      n.snr_db = r_.Num(m, "noise", "noise", "snr_db");
    } else if (sd) {
      n.mode = NoiseMode::kStd;
      n.std = r_.Num(m, "noise", "noise", "std");
    } else if (!r_.Has(m, "jitter_s")) {
      Error("noise", "give snr_db or std (or remove noise: for noise-free records)");
    }
  }

  void ReadMultipath(const YAML::Node& m) {
    MultipathSpec& mp = scene_->multipath;
    if (!m.IsMap() || !Clean("multipath")) return;
    mp.enabled = true;
    mp.count = ToInt(r_.Int(m, "multipath", "multipath", "count"));
    mp.reflection = r_.Num(m, "multipath", "multipath", "reflection");
    mp.min_separation_s = r_.Num(m, "multipath", "multipath", "min_separation_s");
    mp.max_excess_delay_s = r_.Num(m, "multipath", "multipath", "max_excess_delay_s");
    if (r_.Good(m, "multipath", "count") && r_.Good(m, "multipath", "max_excess_delay_s") &&
        mp.count * mp.min_separation_s > mp.max_excess_delay_s) {
      Error("multipath.count", std::to_string(mp.count) + " echoes " + Fmt(mp.min_separation_s) +
                                   " s apart do not fit within max_excess_delay_s = " + Fmt(mp.max_excess_delay_s) + " s");
    }
  }

  void ReadPositioning(const YAML::Node& m) {
    PositioningSpec& p = scene_->positioning;
    const std::string k = "positioning";
    p.architecture = static_cast<Architecture>(r_.Enum(m, k, k, "architecture"));
    p.method = static_cast<PositioningMethod>(r_.Enum(m, k, k, "method"));
    p.loss = static_cast<Loss>(r_.Enum(m, k, k, "loss"));
    p.loss_scale_m = r_.Num(m, k, k, "loss_scale_m");
    p.mirror = static_cast<Mirror>(r_.Enum(m, k, k, "mirror"));
  }

  void ReadLimits(const YAML::Node& m) {
    LimitsSpec& l = scene_->limits;
    l.max_images = r_.Int(m, "limits", "limits", "max_images");
    l.max_record_samples = r_.Int(m, "limits", "limits", "max_record_samples");
    l.max_memory_mb = r_.Num(m, "limits", "limits", "max_memory_mb");
  }

  void ReadSweep(const YAML::Node& m) {
    SweepSpec& sw = scene_->sweep;
    if (!m.IsMap()) return;
    const YAML::Node grid = Child(m, "grid"), zip = Child(m, "zip");
    const YAML::Node& keys = grid.IsDefined() ? grid : zip;
    sw.mode = grid.IsDefined() ? SweepMode::kGrid : (zip.IsDefined() ? SweepMode::kZip : SweepMode::kNone);
    if (keys.IsMap()) {
      for (auto it = keys.begin(); it != keys.end(); ++it) {
        if (it->first.IsScalar()) sw.keys.push_back(it->first.Scalar());
      }
    }
  }

  void CheckIds() {
    std::map<std::string, std::string> first;
    auto check = [&](const std::string& id, const std::string& path) {
      if (id.empty() || Bad(path)) return;
      auto [it, inserted] = first.emplace(id, path);
      if (!inserted) Error(path, "duplicate id (also " + it->second + ")");
    };
    for (size_t i = 0; i < scene_->transmitters.size(); ++i)
      check(scene_->transmitters[i].id, "transmitters[" + std::to_string(i) + "].id");
    for (size_t i = 0; i < scene_->receivers.size(); ++i)
      check(scene_->receivers[i].id, "receivers[" + std::to_string(i) + "].id");
    for (size_t i = 0; i < scene_->reflectors.size(); ++i)
      check(scene_->reflectors[i].id, "reflectors[" + std::to_string(i) + "].id");
  }

  void CheckSampleRate() {
    const Scene& s = *scene_;
    if (Bad("sample_rate_hz") || s.sample_rate_hz <= 0) return;
    double top = 0;
    std::string culprit;
    for (const std::string& name : s.waveform_order) {
      const WaveformSpec& w = s.waveforms.at(name);
      double f = w.top_frequency_hz;
      std::string why = top_key_.count(name) ? top_key_.at(name) : "waveforms." + name;
      if (s.access.enabled && s.access.waveform == name && s.access.scheme == AccessScheme::kOrthogonalChirp &&
          w.duration_s > 0) {
        const double m = static_cast<double>(s.transmitters.size());
        f += (m - 1) / (m * w.duration_s);
        why += ", shifted by the orthogonal set of access:";
      }
      if (f > top) top = f, culprit = why;
    }
    // A transducer's band model needs its centre (resonance) below Nyquist: a resonance above it
    // cannot be represented. Its band edges do not count: a linear band model adds no frequency to
    // the emission, and a wideband receiver (Saad's 10-70 kHz MEMS at fs = 117.5 kHz) must pass.
    auto transducer = [&](const std::string& name, const std::string& path) {
      auto it = s.transducers.find(name);
      if (it == s.transducers.end() || it->second.center_frequency_hz <= 0) return;
      if (it->second.center_frequency_hz > top) {
        top = it->second.center_frequency_hz;
        culprit = path + " = " + name + ", its centre frequency (" + it->second.path + ")";
      }
    };
    for (size_t i = 0; i < s.transmitters.size(); ++i)
      transducer(s.transmitters[i].transducer, "transmitters[" + std::to_string(i) + "].transducer");
    for (size_t i = 0; i < s.receivers.size(); ++i)
      transducer(s.receivers[i].transducer, "receivers[" + std::to_string(i) + "].transducer");
    if (top > 0 && s.sample_rate_hz < 2 * top) {
      Error("sample_rate_hz", "below twice the highest frequency the scene needs (" + Fmt(top) + " Hz, " + culprit +
                                  "): use at least " + Fmt(2 * top) + " Hz");
    }
  }

  void ResolveDuration() {
    Scene& s = *scene_;
    const double c = s.medium.resolved_speed_of_sound_m_s;
    double end = 0;
    std::string unknown;
    for (size_t i = 0; i < s.transmitters.size(); ++i) {
      const TransmitterSpec& t = s.transmitters[i];
      const WaveformSpec* w = EmissionOf(t);
      const double len = EmissionLength(t);
      if (w && len <= 0 && w->type == WaveformType::kSamples) unknown = "waveforms." + w->name;
      end = std::max(end, t.start_s + len);
    }
    double path_m = room_ok_ ? s.room.size_m.norm() : 0;
    if (!s.reflectors.empty()) path_m *= 2;
    double late = c > 0 ? path_m / c : 0;
    if (s.multipath.enabled) late += s.multipath.max_excess_delay_s;
    double feed = 0;
    for (const ReceiverSpec& r : s.receivers) {
      if (r.feedthrough.enabled) feed = std::max(feed, r.feedthrough.delay_s);
    }
    const double auto_duration = end + std::max(late, feed) + 5 * s.noise.jitter_s + kDefaultDurationMarginS;
    if (s.duration_auto) {
      s.duration_s = auto_duration;
      if (!unknown.empty()) {
        Error("duration_s", "missing required key: the length of " + unknown +
                                " (HDF5 samples) is not known before reading it, so give duration_s");
      }
    }
  }

  void ReadEstimators(const YAML::Node& list) {
    Scene& s = *scene_;
    if (!list.IsSequence()) return;
    if (list.size() == 0) Error("estimators", "an empty list: give at least one estimator (or leave the key out)");
    std::map<std::string, std::string> names;
    const double record_samples = s.duration_s * s.sample_rate_hz;
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string path = "estimators[" + std::to_string(i) + "]", pat = "estimators[]";
      const YAML::Node e = list[i];
      if (!e.IsMap()) continue;
      EstimatorSpec es;
      es.name = r_.Str(e, pat, path, "name");
      if (!es.name.empty() && r_.Good(e, path, "name")) {
        auto [it, inserted] = names.emplace(es.name, path + ".name");
        if (!inserted) Error(path + ".name", "duplicate estimator name (also " + it->second + ")");
      }
      es.type = static_cast<EstimatorType>(r_.Enum(e, pat, path, "type"));
      const bool typed = r_.Good(e, path, "type");
      es.blanking_s = r_.Num(e, pat, path, "blanking_s");
      es.max_tof_s = r_.OptNum(e, path, "max_tof_s");
      if (es.max_tof_s && r_.Good(e, path, "max_tof_s") && *es.max_tof_s <= es.blanking_s)
        Error(path + ".max_tof_s", "must be above blanking_s = " + Fmt(es.blanking_s) + " s");
      switch (es.type) {
        case EstimatorType::kThreshold:
          es.level = r_.Num(e, pat, path, "level");
          es.level_mode = static_cast<ThresholdMode>(r_.Enum(e, pat, path, "level_mode"));
          es.noise_window_s = r_.Num(e, pat, path, "noise_window_s");
          if (r_.Good(e, path, "noise_window_s") && s.duration_s > 0 && es.noise_window_s >= s.duration_s)
            Error(path + ".noise_window_s", "not shorter than the record (duration_s = " + Fmt(s.duration_s) + " s)");
          es.detector = static_cast<Detector>(r_.Enum(e, pat, path, "detector"));
          if (es.level_mode == ThresholdMode::kPeakFraction && es.level > 1 && r_.Good(e, path, "level"))
            Error(path + ".level", "a fraction of the maximum must be in (0, 1] (level_mode: peak_fraction)");
          break;
        case EstimatorType::kXcorr:
          es.refine = static_cast<Refine>(r_.Enum(e, pat, path, "refine"));
          es.earliest_peak = r_.OptNum(e, path, "earliest_peak");
          es.reference = static_cast<CorrelationReference>(r_.Enum(e, pat, path, "reference"));
          es.envelope = r_.Bool(e, pat, path, "envelope");
          es.band_loss = r_.Num(e, pat, path, "band_loss");
          break;
        case EstimatorType::kPhaseMvs:
          es.earliest_peak = r_.OptNum(e, path, "earliest_peak");
          es.reference = static_cast<CorrelationReference>(r_.Enum(e, pat, path, "reference"));
          es.window_samples = ToInt(r_.Int(e, pat, path, "window_samples"));
          es.band_loss = r_.Num(e, pat, path, "band_loss");
          if (r_.Good(e, path, "window_samples") && record_samples > 0 && es.window_samples > record_samples) {
            Error(path + ".window_samples", "larger than the record (" + Fmt(std::ceil(record_samples)) +
                                                " samples = duration_s x sample_rate_hz)");
          }
          break;
        case EstimatorType::kFmcw:
          es.refine = static_cast<Refine>(r_.Enum(e, pat, path, "refine"));
          es.lowpass_factor = r_.Num(e, pat, path, "lowpass_factor");
          es.zero_pad = ToInt(r_.Int(e, pat, path, "zero_pad"));
          es.reference_shift_s = r_.Num(e, pat, path, "reference_shift_s");
          break;
        case EstimatorType::kTemplateXcorr:
          es.refine = static_cast<Refine>(r_.Enum(e, pat, path, "refine"));
          es.reference = static_cast<CorrelationReference>(r_.Enum(e, pat, path, "reference"));
          es.template_distance_m = r_.Num(e, pat, path, "template_distance_m");
          break;
      }
      if (r_.Good(e, path, "blanking_s") && es.blanking_s >= s.duration_s && s.duration_s > 0) {
        Error(path + ".blanking_s", "not shorter than the record (duration_s = " + Fmt(s.duration_s) + " s)");
      }
      if (typed) CheckEstimatorFits(es, path, e);
      s.estimators.push_back(es);
    }
  }

  void CheckEstimatorFits(const EstimatorSpec& es, const std::string& path, const YAML::Node& e) {
    const Scene& s = *scene_;
    for (size_t i = 0; i < s.transmitters.size(); ++i) {
      const TransmitterSpec& t = s.transmitters[i];
      const WaveformSpec* w = EmissionOf(t);
      if (!w) continue;
      const WaveformType type = EmissionType(t);
      const std::string who = "transmitters[" + std::to_string(i) + "] (" + t.id + ") emits waveforms." + w->name +
                              ", a " + WaveformTypeName(type);
      if (es.type == EstimatorType::kPhaseMvs && type != WaveformType::kFhss) {
        Error(path + ".type", "phase_mvs needs frequency-hopping emissions (waveform type fhss), but " + who);
        return;
      }
      if (es.type == EstimatorType::kFmcw) {
        if (type != WaveformType::kFmcw) {
          Error(path + ".type", "fmcw needs periodic emissions (waveform type fmcw), but " + who);
          return;
        }
        if (r_.Good(e, path, "reference_shift_s") && es.reference_shift_s >= w->duration_s) {
          Error(path + ".reference_shift_s", "must be shorter than one period (waveforms." + w->name +
                                                 ".duration_s = " + Fmt(w->duration_s) + " s)");
          return;
        }
      }
    }
  }

  void CheckPositioning() {
    const Scene& s = *scene_;
    const PositioningSpec& p = s.positioning;
    const bool tdoa = p.method == PositioningMethod::kTdoa;
    const size_t need = tdoa ? 4 : 3;
    if (p.architecture == Architecture::kPassive && !s.transmitters.empty() && s.transmitters.size() < need &&
        Clean("transmitters")) {
      Error("positioning.architecture", "passive positioning needs at least " + std::to_string(need) +
                                            " transmitters (the anchors" + (tdoa ? ", with tdoa" : "") +
                                            "), the scene has " + std::to_string(s.transmitters.size()));
    }
    if (p.architecture == Architecture::kActive && !s.receivers.empty() && s.receivers.size() < need &&
        Clean("receivers")) {
      Error("positioning.architecture", "active positioning needs at least " + std::to_string(need) +
                                            " receivers (the anchors" + (tdoa ? ", with tdoa" : "") +
                                            "), the scene has " + std::to_string(s.receivers.size()));
    }
  }

  void CheckBudget() {
    Scene& s = *scene_;
    SceneBudget& b = s.budget;
    const double c = s.medium.resolved_speed_of_sound_m_s;
    const double T = s.duration_s;
    const size_t pairs = s.transmitters.size() * s.receivers.size();
    if (!room_ok_ || T <= 0 || c <= 0 || pairs == 0) return;
    const double V = s.room.box().Volume();
    double per_pair = 1;
    bool order_limited = false;
    if (s.propagation.model == PropagationModel::kImageSource) {
      const double by_time = (4.0 * kPi / 3.0) * std::pow(c * T, 3) / V;
      per_pair = by_time;
      if (s.propagation.max_order >= 0) {
        const double N = s.propagation.max_order;
        const double by_order = (2 * N + 1) * (2 * N * N + 2 * N + 3) / 3;
        if (by_order < by_time) {
          per_pair = by_order;
          order_limited = true;
        }
      }
      per_pair = std::max(1.0, per_pair);
    }
    b.images_per_pair = per_pair;
    b.total_images = per_pair * static_cast<double>(pairs);
    const double samples = std::ceil(T * s.sample_rate_hz);
    b.record_samples = static_cast<std::int64_t>(std::min(samples, 9e18));
    b.memory_mb = (64.0 * b.total_images +
                   8.0 * samples * static_cast<double>(s.receivers.size()) * (static_cast<double>(s.transmitters.size()) + 2)) /
                  1e6;
    const std::string pairs_text = std::to_string(pairs) + " transmitter-receiver pair" + (pairs > 1 ? "s" : "");
    if (b.total_images > static_cast<double>(s.limits.max_images)) {
      const std::string how = order_limited ? "(2N+1)(2N^2+2N+3)/3 for max_order N" : "(4 pi / 3) (c duration_s)^3 / V";
      Error(order_limited ? "propagation.max_order" : "duration_s",
            "the image-source model would need about " + Fmt(b.total_images) + " images (" + Fmt(per_pair) +
                " per pair by " + how + ", x " + pairs_text + "), above limits.max_images = " +
                std::to_string(s.limits.max_images) + ": shorten duration_s, set propagation.max_order, or raise "
                "limits.max_images");
    }
    if (samples > static_cast<double>(s.limits.max_record_samples)) {
      Error("duration_s", "a record of " + Fmt(samples) + " samples (duration_s x sample_rate_hz) exceeds "
                          "limits.max_record_samples = " + std::to_string(s.limits.max_record_samples) +
                          ": shorten duration_s, lower sample_rate_hz, or raise limits.max_record_samples");
    }
    if (b.memory_mb > s.limits.max_memory_mb) {
      Error("limits.max_memory_mb", "the scene needs about " + Fmt(b.memory_mb) + " MB (64 B x " +
                                        Fmt(b.total_images) + " images + 8 B x " + Fmt(samples) + " samples x " +
                                        std::to_string(s.receivers.size()) + " receivers x (" +
                                        std::to_string(s.transmitters.size()) + " transmitters + 2)), above "
                                        "limits.max_memory_mb = " + Fmt(s.limits.max_memory_mb) +
                                        ": raise limits.max_memory_mb, or shorten duration_s");
    }
  }

  const SceneDocument& doc_;
  Scene* scene_;
  Diagnostics* diags_;
  Walker walker_;
  Reader r_;
  std::string data_dir_;
  bool room_ok_ = false;
  std::vector<YAML::Node> tx_nodes_;
  std::map<std::string, std::string> top_key_;  // waveform name -> key path of its top frequency
};

}  // namespace

// ---------------------------------------------------------------------------------------------

SourceSpot SceneSource::Find(const std::string& key_path) const {
  auto it = spots.find(key_path);
  if (it != spots.end()) return it->second;
  std::string p = key_path;
  while (!p.empty()) {
    const size_t cut = p.find_last_of(".[");
    p = cut == std::string::npos ? std::string() : p.substr(0, cut);
    auto a = spots.find(p);
    if (a != spots.end()) return SourceSpot{a->second.line, ""};
  }
  return SourceSpot{0, ""};
}

void Scene::ReportError(const std::string& key_path, const std::string& rule, Diagnostics* diags) const {
  const SourceSpot spot = source.Find(key_path);
  diags->Error(source.file, spot.line, key_path, spot.value, rule);
}

int Scene::TransmitterIndex(const std::string& id) const {
  for (size_t i = 0; i < transmitters.size(); ++i)
    if (transmitters[i].id == id) return static_cast<int>(i);
  return -1;
}

int Scene::ReceiverIndex(const std::string& id) const {
  for (size_t i = 0; i < receivers.size(); ++i)
    if (receivers[i].id == id) return static_cast<int>(i);
  return -1;
}


bool ReadSceneText(const std::string& path, const std::string& text, SceneDocument* doc, Diagnostics* diags) {
  doc->path = path;
  doc->text = text;
  doc->override_lines.clear();
  try {
    doc->root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    const int line = e.mark.is_null() ? 0 : e.mark.line + 1;
    diags->Error(path, line, "", "", "not valid YAML: " + e.msg);
    return false;
  }
  if (!doc->root.IsDefined() || doc->root.IsNull()) {
    diags->Error(path, 0, "", "", "empty scene file (nothing but blanks and comments); start from scenes/default.yaml");
    return false;
  }
  if (!doc->root.IsMap()) {
    diags->Error(path, NodeLine(doc->root, 1), "", "",
                 "not a scene: the file must be a block of keys (upsim: 1, room: ..., ...)");
    return false;
  }
  return true;
}

bool ReadSceneDocument(const std::string& path, SceneDocument* doc, Diagnostics* diags) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    diags->Error(path, 0, "", "", "no such file");
    return false;
  }
  if (std::filesystem::is_directory(path, ec)) {
    diags->Error(path, 0, "", "", "is a directory, not a scene file");
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    diags->Error(path, 0, "", "", "cannot be read");
    return false;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return ReadSceneText(path, ss.str(), doc, diags);
}

bool ParseScene(const SceneDocument& doc, Scene* scene, Diagnostics* diags, const ParseOptions& options) {
  *scene = Scene();
  const size_t before = diags->errors().size();
  try {
    Parser parser(doc, scene, diags, options);
    parser.Run();
  } catch (const YAML::Exception& e) {
    diags->Error(doc.path, e.mark.is_null() ? 0 : e.mark.line + 1, "", "", std::string("internal error: ") + e.what());
  } catch (const std::exception& e) {
    diags->Error(doc.path, 0, "", "", std::string("internal error: ") + e.what());
  }
  return diags->errors().size() == before;
}

int ValidateSceneFile(const std::string& path, const std::string& data_dir, std::ostream& out) {
  Diagnostics diags;
  try {
    SceneDocument doc;
    if (!ReadSceneDocument(path, &doc, &diags)) {
      out << diags.Format();
      return 2;
    }
    ParseOptions options;
    options.data_dir = data_dir;
    const std::vector<SweepPoint> points = ExpandSweep(doc, &diags);
    Scene first;
    if (points.size() <= 1) {
      SceneDocument point_doc;
      if (points.size() == 1 && !points[0].overrides.empty()) {
        if (!ApplySweepPoint(doc, points[0], &point_doc)) point_doc = doc;
      } else {
        point_doc = doc;
      }
      ParseScene(point_doc, &first, &diags, options);
    } else {
      for (size_t k = 0; k < points.size(); ++k) {
        SceneDocument point_doc;
        Diagnostics point_diags;
        Scene scene;
        if (!ApplySweepPoint(doc, points[k], &point_doc)) {
          diags.Error(path, 0, "sweep", "", "sweep point " + std::to_string(k) + " (" + points[k].Label() +
                                                ") cannot be applied");
          continue;
        }
        ParseScene(point_doc, &scene, &point_diags, options);
        if (k == 0) first = scene;
        // Errors at a swept key say which point they belong to.
        Diagnostics annotated;
        for (Diagnostic d : point_diags.errors()) {
          for (const auto& [key, value] : points[k].overrides) {
            if (d.key_path == key || d.key_path.rfind(key + ".", 0) == 0 || d.key_path.rfind(key + "[", 0) == 0) {
              d.rule += " (sweep point " + std::to_string(k) + ": " + points[k].Label() + ")";
              break;
            }
          }
          annotated.Error(d);
        }
        diags.Merge(annotated);
      }
    }
    if (!diags.ok()) {
      diags.SortByLine();
      out << diags.Format();
      return 2;
    }
    const size_t n_points = std::max<size_t>(points.size(), 1);
    out << path << ": OK: scene '" << first.name << "', " << first.transmitters.size() << " transmitter"
        << (first.transmitters.size() == 1 ? "" : "s") << ", " << first.receivers.size() << " receiver"
        << (first.receivers.size() == 1 ? "" : "s") << ", " << first.waveforms.size() << " waveform"
        << (first.waveforms.size() == 1 ? "" : "s") << ", " << first.estimators.size() << " estimator"
        << (first.estimators.size() == 1 ? "" : "s") << ", " << n_points << " sweep point"
        << (n_points == 1 ? "" : "s") << " x " << first.trials << " trials, fs " << Fmt(first.sample_rate_hz)
        << " Hz, duration " << Fmt(first.duration_s) << " s" << (first.duration_auto ? " (default)" : "") << "\n";
    return 0;
  } catch (const YAML::Exception& e) {
    diags.Error(path, e.mark.is_null() ? 0 : e.mark.line + 1, "", "", std::string("error: ") + e.msg);
  } catch (const std::exception& e) {
    diags.Error(path, 0, "", "", std::string("error: ") + e.what());
  } catch (...) {
    diags.Error(path, 0, "", "", "unknown error");
  }
  out << diags.Format();
  return 2;
}

}  // namespace upsim::engine
