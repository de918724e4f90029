#include "identify/common/json_reader.hpp"

#include <algorithm>
#include <cmath>

namespace identify {

std::optional<nlohmann::json> ParseJson(const std::string& text, const std::string& file, Diagnostics* diagnostics) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann reports a byte offset; turn it into the line a person can look at.
    const size_t offset = std::min<size_t>(e.byte, text.size());
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(offset), '\n'));
    std::string what = e.what();
    const auto pos = what.find("syntax error");
    diagnostics->Error(file, line, "", "not valid JSON: " + (pos == std::string::npos ? what : what.substr(pos)));
    return std::nullopt;
  } catch (const nlohmann::json::out_of_range& e) {
    // A number beyond the range of a double ("1e400") is bad input, not an internal error. The
    // message quotes the number but gives no offset: its first occurrence gives the line.
    const std::string what = e.what();
    const size_t open = what.find('\''), close = what.rfind('\'');
    const std::string number = open != std::string::npos && close > open ? what.substr(open + 1, close - open - 1) : "";
    const size_t at = number.empty() ? std::string::npos : text.find(number);
    const int line = at == std::string::npos
                         ? 0
                         : 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
    diagnostics->Error(file, line, "",
                       number.empty() ? "not valid JSON: " + what
                                      : "not valid JSON: the number " + number +
                                            " is beyond the range of a double (magnitude up to 1.8e308)");
    return std::nullopt;
  } catch (const nlohmann::json::exception& e) {
    diagnostics->Error(file, 0, "", std::string("not valid JSON: ") + e.what());
    return std::nullopt;
  }
}

JsonObject::JsonObject(const nlohmann::json& value, std::string path, std::string file, Diagnostics* diagnostics)
    : path_(std::move(path)), file_(std::move(file)), diagnostics_(diagnostics) {
  if (value.is_object()) {
    object_ = &value;
  } else {
    diagnostics_->Error(file_, 0, path_.empty() ? "(top level)" : path_,
                        std::string("expected a JSON object {...}, found ") + value.type_name());
  }
}

bool JsonObject::Has(const std::string& key) const { return object_ && object_->contains(key); }

std::string JsonObject::PathOf(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

const nlohmann::json* JsonObject::Get(const std::string& key, bool required) {
  known_.insert(key);
  if (!object_) return nullptr;
  auto it = object_->find(key);
  if (it == object_->end()) {
    if (required) {
      missing_[key] = diagnostics_->items().size();
      Error(key, "missing; this field is required");
    }
    return nullptr;
  }
  return &*it;
}

std::optional<double> JsonToFinite(const nlohmann::json& value, const std::string& path, const std::string& file,
                                   Diagnostics* diagnostics, const char* what) {
  if (!value.is_number()) {
    diagnostics->Error(file, 0, path,
                       std::string("expected ") + what + ", found " +
                           (value.is_string() ? "the string " + value.dump() : std::string(value.type_name())));
    return std::nullopt;
  }
  const double v = value.get<double>();
  if (!std::isfinite(v)) {
    diagnostics->Error(file, 0, path, std::string("expected ") + what + ", found a non-finite number");
    return std::nullopt;
  }
  return v;
}

std::optional<double> JsonObject::GetNumber(const std::string& key, bool required, const char* what) {
  const auto* v = Get(key, required);
  if (!v) return std::nullopt;
  return JsonToFinite(*v, PathOf(key), file_, diagnostics_, what);
}

std::optional<int> JsonObject::GetInt(const std::string& key, bool required) {
  const auto* v = Get(key, required);
  if (!v) return std::nullopt;
  if (!v->is_number_integer()) {
    Error(key, std::string("expected an integer, found ") + v->type_name());
    return std::nullopt;
  }
  const auto x = v->get<long long>();
  if (x < -1000000000LL || x > 1000000000LL) {
    Error(key, "integer out of range");
    return std::nullopt;
  }
  return static_cast<int>(x);
}

std::optional<std::string> JsonObject::GetString(const std::string& key, bool required) {
  const auto* v = Get(key, required);
  if (!v) return std::nullopt;
  if (!v->is_string()) {
    Error(key, std::string("expected a string, found ") + v->type_name());
    return std::nullopt;
  }
  return v->get<std::string>();
}

std::optional<bool> JsonObject::GetBool(const std::string& key, bool required) {
  const auto* v = Get(key, required);
  if (!v) return std::nullopt;
  if (!v->is_boolean()) {
    Error(key, std::string("expected true or false, found ") + v->type_name());
    return std::nullopt;
  }
  return v->get<bool>();
}

std::optional<Eigen::Vector3d> JsonObject::GetVector3(const std::string& key, bool required, const char* what) {
  const auto* v = Get(key, required);
  if (!v) return std::nullopt;
  if (!v->is_array() || v->size() != 3) {
    Error(key, std::string("expected three numbers ") + what + ", found " +
                   (v->is_array() ? std::to_string(v->size()) + " elements" : std::string(v->type_name())));
    return std::nullopt;
  }
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    auto x = JsonToFinite((*v)[i], PathOf(key) + "[" + std::to_string(i) + "]", file_, diagnostics_);
    if (!x) return std::nullopt;
    out[i] = *x;
  }
  return out;
}

void JsonObject::Error(const std::string& key, const std::string& message) {
  diagnostics_->Error(file_, 0, key.empty() ? path_ : PathOf(key), message);
}

void JsonObject::Warning(const std::string& key, const std::string& message) {
  diagnostics_->Warning(file_, 0, key.empty() ? path_ : PathOf(key), message);
}

int EditDistance(const std::string& a, const std::string& b) {
  std::vector<int> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = static_cast<int>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

void JsonObject::Finish(const std::set<std::string>& also_allowed) {
  if (!object_) return;
  for (auto it = object_->begin(); it != object_->end(); ++it) {
    const std::string& key = it.key();
    if (known_.count(key) || also_allowed.count(key)) continue;
    if (!key.empty() && key[0] == '_') continue;  // "_comment" and the like are for people
    std::string best;
    int best_d = 1 << 30;
    for (const auto& k : known_) {
      const int d = EditDistance(key, k);
      if (d < best_d) best_d = d, best = k;
    }
    std::string msg = "unknown key";
    if (!best.empty() && best_d <= std::max<int>(2, static_cast<int>(key.size()) / 3)) {
      msg += "; did you mean '" + best + "'?";
      // The key it misspells was reported missing first: say there what was found instead, so
      // that the first error (the one --json shows) points at the typo.
      if (auto m = missing_.find(best); m != missing_.end() && m->second < diagnostics_->items().size())
        diagnostics_->mutable_item(m->second).message += " (found '" + key + "': a misspelling?)";
    } else if (!known_.empty()) {
      msg += "; expected one of:";
      for (const auto& k : known_) msg += " " + k;
    }
    diagnostics_->Error(file_, 0, PathOf(key), msg);
  }
}

nlohmann::json JsonMatrix(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

}  // namespace identify
