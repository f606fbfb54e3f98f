#pragma once
// One table of names per enum, beside the enum: to_string, parsing and the problem
// schema's list of choices all read it, so a name is written down once.
//
//   template <> struct EnumNames<Coupling> {
//     static constexpr std::pair<Coupling, const char*> list[] = {{Coupling::underactuated, "underactuated"}, ...};
//   };

#include <string>
#include <utility>
#include <vector>

namespace ftstune {

template <class E>
struct EnumNames;  // specialised beside each enum

template <class E>
const char* to_string(E e) {
  for (const auto& [value, name] : EnumNames<E>::list)
    if (value == e) return name;
  return "?";
}

/// Parses a name of E; false when it is not one.
template <class E>
bool from_string(const std::string& s, E& e) {
  for (const auto& [value, name] : EnumNames<E>::list)
    if (s == name) {
      e = value;
      return true;
    }
  return false;
}

template <class E>
std::vector<std::string> enum_choices() {
  std::vector<std::string> out;
  for (const auto& entry : EnumNames<E>::list) out.push_back(entry.second);
  return out;
}

}  // namespace ftstune
