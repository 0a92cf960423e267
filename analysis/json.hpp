#pragma once
// Minimal JSON emitter (no dependencies): objects, arrays, numbers, strings, booleans.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace lfdem::analysis {

class JsonWriter {
 public:
  std::string str() const { return s_; }
  JsonWriter& begin_object() { value_prefix(); s_ += '{'; first_.push_back(true); return *this; }
  JsonWriter& end_object() { s_ += '}'; first_.pop_back(); return *this; }
  JsonWriter& begin_array() { value_prefix(); s_ += '['; first_.push_back(true); return *this; }
  JsonWriter& end_array() { s_ += ']'; first_.pop_back(); return *this; }
  JsonWriter& key(const std::string& k) {
    comma();
    string_literal(k);
    s_ += ':';
    after_key_ = true;
    return *this;
  }
  JsonWriter& value(long long v) { value_prefix(); s_ += std::to_string(v); return *this; }
  JsonWriter& value(int v) { return value((long long)v); }
  JsonWriter& value(bool v) { value_prefix(); s_ += v ? "true" : "false"; return *this; }
  JsonWriter& value(double v) {
    value_prefix();
    if (!std::isfinite(v)) { s_ += "null"; return *this; }
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    s_ += buf;
    return *this;
  }
  JsonWriter& value(const std::string& v) { value_prefix(); string_literal(v); return *this; }
  JsonWriter& value(const char* v) { return value(std::string(v)); }
  template <class T>
  JsonWriter& array(const std::vector<T>& v) {
    begin_array();
    for (const auto& x : v) value(x);
    return end_array();
  }

 private:
  void comma() {
    if (!first_.empty()) {
      if (!first_.back()) s_ += ',';
      first_.back() = false;
    }
  }
  void value_prefix() {
    if (after_key_) { after_key_ = false; return; }
    comma();
  }
  void string_literal(const std::string& k) {
    s_ += '"';
    for (char c : k) {
      switch (c) {
        case '"': s_ += "\\\""; break;
        case '\\': s_ += "\\\\"; break;
        case '\n': s_ += "\\n"; break;
        case '\t': s_ += "\\t"; break;
        case '\r': s_ += "\\r"; break;
        default:
          if ((unsigned char)c < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", (unsigned)(unsigned char)c);
            s_ += buf;
          } else {
            s_ += c;
          }
      }
    }
    s_ += '"';
  }
  std::string s_;
  std::vector<bool> first_;
  bool after_key_ = false;
};

}  // namespace lfdem::analysis
