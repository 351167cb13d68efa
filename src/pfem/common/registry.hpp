// A list of named models built once (material models, friction laws): each registry's .cpp
// defines build() from the list its CMakeLists.txt generates, so a new model is a new file and
// one name in CMake.
#pragma once
#include <string>
#include <vector>

namespace pfem {

template <class Model>
class Registry {
 public:
  static const std::vector<Model>& all() {
    static const std::vector<Model> models = build();
    return models;
  }
  // The model of that name, or null.
  static const Model* find(const std::string& name) {
    for (const Model& m : all())
      if (m.name == name) return &m;
    return nullptr;
  }
  static std::vector<std::string> names() {
    std::vector<std::string> out;
    for (const Model& m : all()) out.push_back(m.name);
    return out;
  }

 private:
  static std::vector<Model> build();
};

}  // namespace pfem
