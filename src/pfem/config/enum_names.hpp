// Option enums that carry their case-file names. One list of (value, "name") pairs declares the
// enum, its name table and to_string, so the two can never disagree:
//   #define PFEM_TIME_SCHEMES(X) X(QuasiStatic, "quasi_static") X(Newmark, "newmark")
//   PFEM_OPTION_ENUM(TimeScheme, PFEM_TIME_SCHEMES)
// The parser reads names through enum_table() (io/json_reader.hpp Node::enum_or); messages and
// summaries print them with to_string().
#pragma once
#include <cstddef>
#include <string>
#include <vector>

namespace pfem {

template <class E>
struct EnumName {
  E value;
  const char* name;
};

template <class E, std::size_t N>
const char* name_of(E value, const EnumName<E> (&table)[N]) {
  for (const auto& entry : table)
    if (entry.value == value) return entry.name;
  return "?";
}

template <class E, std::size_t N>
std::vector<std::string> names_of(const EnumName<E> (&table)[N]) {
  std::vector<std::string> out;
  for (const auto& entry : table) out.emplace_back(entry.name);
  return out;
}

#define PFEM_ENUM_VALUE(value, name) value,
#define PFEM_ENUM_ENTRY(value, name) {E::value, name},
#define PFEM_OPTION_ENUM(Enum, LIST)                                                     \
  enum class Enum { LIST(PFEM_ENUM_VALUE) };                                             \
  struct Enum##Names {                                                                   \
    using E = Enum;                                                                      \
    static constexpr EnumName<Enum> table[] = {LIST(PFEM_ENUM_ENTRY)};                   \
  };                                                                                     \
  constexpr const auto& enum_table(Enum) { return Enum##Names::table; }                  \
  inline const char* to_string(Enum value) { return name_of(value, Enum##Names::table); }

}  // namespace pfem
